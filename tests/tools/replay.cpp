// `toonface replay` end to end (headless EGL): a short real clip in, an mp4 with one frame per input
// frame, a weights CSV and a report out; bad input gives a clear one-line error.
#include "run_command.h"
#include "test_data.h"
#include "video_frames.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include <nlohmann/json.hpp>

#include <sys/wait.h>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>

namespace {

using toonface::test::CommandResult;

CommandResult run(const std::string& args, const std::string& prefix = "EGL_PLATFORM=surfaceless") {
  return toonface::test::run_shell(prefix + " " + std::string(TOONFACE_BIN) + " " + args);
}

using toonface::test::count_video_frames;

// The first \p frames frames of cap13 as PNGs in \p dir (the image source replays them at 25 fps).
void write_frames(const std::string& dir, int frames) {
  cv::VideoCapture video(toonface::test::data_file("video/cap13_edit2.webm"));
  cv::Mat frame;
  for (int i = 0; i < frames && video.read(frame); ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "/f%03d.png", i);
    cv::imwrite(dir + name, frame);
  }
}

/// A small tmpfs mounted for one test (needs root; unmounted at the end).
class SmallDisk {
 public:
  SmallDisk(const std::string& dir, int megabytes) : dir_(dir) {
    std::filesystem::create_directories(dir);
    const std::string cmd =
        "mount -t tmpfs -o size=" + std::to_string(megabytes) + "m tmpfs " + dir + " 2>/dev/null";
    mounted_ = std::system(cmd.c_str()) == 0;
  }
  ~SmallDisk() {
    if (mounted_) std::system(("umount " + dir_).c_str());
  }
  bool mounted() const { return mounted_; }

 private:
  std::string dir_;
  bool mounted_ = false;
};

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
  EXPECT_EQ(count_video_frames(dir + "/out.mp4"), 24);
  nlohmann::json report = nlohmann::json::parse(std::ifstream(dir + "/out.json"));
  EXPECT_EQ(report["frames"], 24);
  EXPECT_GE(report["frames_tracked"].get<int>(), 20);  // the face is in view throughout
  for (const char* stage : {"decode", "track", "solve", "render", "encode"})
    EXPECT_TRUE(report["stages"][stage].contains("ms_median")) << stage;
  EXPECT_EQ(report["renderer_gl"], "none (CPU back end)");
  EXPECT_EQ(report["input_size"], nlohmann::json({frame.cols, frame.rows}));  // 400x300 fits: not shrunk
  EXPECT_EQ(report["native_size"], report["input_size"]);
  std::ifstream csv(dir + "/out.csv");
  int lines = 0;
  for (std::string line; std::getline(csv, line);) ++lines;
  EXPECT_EQ(lines, 25);  // header + one row per frame

  // The GL back end says what draws (here Mesa's llvmpipe; a real GPU's name where there is one).
  const CommandResult gl = run("replay " + dir + " --headless --report " + dir + "/gl.json --avatar cartoon",
                               "EGL_PLATFORM=surfaceless TOONFACE_RENDER_BACKEND=gl");
  ASSERT_EQ(gl.code, 0) << gl.output;
  const std::string renderer =
      nlohmann::json::parse(std::ifstream(dir + "/gl.json"))["renderer_gl"].get<std::string>();
  EXPECT_NE(renderer.find("OpenGL"), std::string::npos) << renderer;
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

TEST(Replay, ZeroFrameVideo) {
  const std::string dir = toonface::test::scratch_dir("replay_zero");
  {
    cv::VideoWriter writer(dir + "/zero.avi", cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'),
                           25.0, cv::Size(64, 48));
    ASSERT_TRUE(writer.isOpened());
  }  // closed without a frame
  const CommandResult r =
      run("replay " + dir + "/zero.avi --headless --avatar cartoon --record " + dir + "/out.mp4");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("toonface: error:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("no frames"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir + "/out.mp4"));  // nothing recorded, no empty file left
}

TEST(Replay, FullDiskDuringRecordingKeepsWhatWasWritten) {
  TOONFACE_REQUIRE_DATA("video/cap13_edit2.webm");
  const std::string dir = toonface::test::scratch_dir("replay_full_disk");
  // 40 MB with 7.9 MB taken: the recorder's 32 MB reserve is crossed after about 100 frames.
  SmallDisk disk(dir + "/disk", 40);
  if (!disk.mounted()) GTEST_SKIP() << "cannot mount a small tmpfs here (needs root)";
  {
    std::ofstream filler(dir + "/disk/filler", std::ios::binary);
    const std::string block(1 << 20, 'x');
    for (int i = 0; i < 7; ++i) filler << block;
    filler << std::string(900 << 10, 'x');  // leaves about 100 frames of room above the reserve
  }
  const std::string out = dir + "/disk/out.mp4";
  const CommandResult r = run("replay " + toonface::test::data_file("video/cap13_edit2.webm") +
                              " --headless --avatar cartoon --side-by-side --record " + out);
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("disk is full"), std::string::npos) << r.output;
  // "recording 'PATH' stopped after N frames": the file holds exactly those N frames and plays.
  const size_t at = r.output.find("stopped after ");
  ASSERT_NE(at, std::string::npos) << r.output;
  const int written = std::atoi(r.output.c_str() + at + std::strlen("stopped after "));
  EXPECT_GT(written, 0);
  EXPECT_LT(written, 752);
  EXPECT_EQ(count_video_frames(out), written);
}

TEST(Replay, ShowsAWindowUnderXvfb) {
  TOONFACE_REQUIRE_DATA("video/cap13_edit2.webm");
  if (!std::filesystem::exists("/usr/bin/xvfb-run")) GTEST_SKIP() << "xvfb-run is not installed";
  const std::string dir = toonface::test::scratch_dir("replay_window");
  write_frames(dir, 8);
  const CommandResult r =
      run("replay " + dir + " --side-by-side --avatar cartoon --report " + dir + "/r.json",
          "xvfb-run -a -s '-screen 0 1280x720x24'");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find(", window"), std::string::npos) << r.output;
  nlohmann::json report = nlohmann::json::parse(std::ifstream(dir + "/r.json"));
  EXPECT_EQ(report["frames"], 8);
}

TEST(Replay, BlinkFractionsInTheWrongOrder) {
  // The closed fraction must lie below the open one: a one-line error before anything is recorded.
  const std::string dir = toonface::test::scratch_dir("replay_blink_flags");
  for (int i = 0; i < 3; ++i)
    cv::imwrite(dir + "/f00" + std::to_string(i) + ".png", cv::Mat(48, 64, CV_8UC3, cv::Scalar(90, 90, 90)));
  const CommandResult r = run("replay " + dir + " --headless --avatar cartoon --blink-open-fraction 0.5 " +
                              "--blink-closed-fraction 0.6 --record " + dir + "/out.mp4");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("toonface: error: blink options"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir + "/out.mp4"));
}
