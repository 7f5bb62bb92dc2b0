// `toonface replay` end to end (headless EGL): a short real clip in, an mp4 with one frame per input
// frame, a weights CSV and a report out; bad input gives a clear one-line error.
#include "test_data.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include <nlohmann/json.hpp>

#include <sys/wait.h>
#include <cstdio>
#include <cstdlib>
#include <fstream>

namespace {

struct CommandResult {
  int code;
  std::string output;
};

CommandResult run(const std::string& args) {
  std::string cmd = "EGL_PLATFORM=surfaceless " + std::string(TOONFACE_BIN) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[512];
  while (p && std::fgets(buf, sizeof buf, p)) out += buf;
  int status = p ? pclose(p) : -1;
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

int count_frames(const std::string& path) {
  cv::VideoCapture video(path);
  int n = 0;
  cv::Mat frame;
  while (video.read(frame) && !frame.empty()) ++n;
  return n;
}

}  // namespace

TEST(Replay, ShortClipOneFramePerInputFrame) {
  TOONFACE_REQUIRE_DATA("video/cap13_edit2.webm");
  const std::string dir = toonface::test::scratch_dir("replay_clip");
  // The first 24 frames of the clip as a PNG sequence (the image source replays it at 25 fps).
  cv::VideoCapture video(toonface::test::data_file("video/cap13_edit2.webm"));
  cv::Mat frame;
  for (int i = 0; i < 24 && video.read(frame); ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "/f%03d.png", i);
    cv::imwrite(dir + name, frame);
  }
  const CommandResult r =
      run("replay " + dir + " --headless --side-by-side --record " + dir + "/out.mp4 --weights " + dir +
          "/out.csv --report " + dir + "/out.json --avatar cartoon");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("avatar builtin-cartoon"), std::string::npos) << r.output;
  EXPECT_EQ(count_frames(dir + "/out.mp4"), 24);
  nlohmann::json report = nlohmann::json::parse(std::ifstream(dir + "/out.json"));
  EXPECT_EQ(report["frames"], 24);
  EXPECT_GE(report["frames_tracked"].get<int>(), 20);  // the face is in view throughout
  for (const char* stage : {"decode", "track", "solve", "render", "encode"})
    EXPECT_TRUE(report["stages"][stage].contains("ms_median")) << stage;
  std::ifstream csv(dir + "/out.csv");
  int lines = 0;
  for (std::string line; std::getline(csv, line);) ++lines;
  EXPECT_EQ(lines, 25);  // header + one row per frame
}

TEST(Replay, MissingVideo) {
  const CommandResult r = run("replay /nonexistent/clip.webm --headless");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("toonface: error:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("/nonexistent/clip.webm"), std::string::npos) << r.output;
}

TEST(Replay, CorruptVideo) {
  const std::string dir = toonface::test::scratch_dir("replay_corrupt");
  std::ofstream(dir + "/bad.webm") << "this is not a video";
  const CommandResult r = run("replay " + dir + "/bad.webm --headless");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("toonface: error:"), std::string::npos) << r.output;
}

TEST(Replay, UnwritableRecording) {
  TOONFACE_REQUIRE_DATA("video/cap13_edit2.webm");
  const CommandResult r = run("replay " + toonface::test::data_file("video/cap13_edit2.webm") +
                              " --headless --avatar cartoon --record /nonexistent/dir/out.mp4");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("cannot record to"), std::string::npos) << r.output;
}
