// `toonface play` end to end (headless EGL): a weights take in, one rendered frame per row out, the
// avatar moving with the weights; broken takes are clear errors. And Ctrl-C during `replay` and
// `play`: the command stops cleanly and what was recorded stays playable.
#include "run_command.h"
#include "test_data.h"
#include "video_frames.h"

#include <avatar/arkit.h>
#include <tracking/weights_csv.h>

#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace {

using toonface::test::CommandResult;

CommandResult run(const std::string& args) {
  return toonface::test::run_toonface(args, "EGL_PLATFORM=surfaceless");
}

using toonface::test::read_video_frames;

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

// Starts `toonface ARGS` in the background, waits until the shell test \p started holds (the command
// is past its setup: a SIGINT before its handler is installed would be ignored, as sh starts background
// jobs with SIGINT ignored), lets it run one more second, sends SIGINT and waits: the output holds the
// command's exit status as "rc=N".
CommandResult run_and_interrupt(const std::string& args, const std::string& started) {
  const std::string script = "EGL_PLATFORM=surfaceless " + std::string(TOONFACE_BIN) + " " + args +
                             " >/dev/null 2>&1 & pid=$!; "
                             "for i in $(seq 1 600); do " +
                             started +
                             " && break; sleep 0.1; done; sleep 1; kill -INT $pid; wait $pid; echo rc=$?";
  return toonface::test::run_shell("sh -c '" + script + "'");
}

TEST(Play, OneFramePerRowAndTheAvatarFollowsTheWeights) {
  const std::string dir = toonface::test::scratch_dir("play_take");
  const int rows = 12;
  {
    toonface::LiveLinkCsvWriter take(dir + "/take.csv", 24.0);
    for (int f = 0; f < rows; ++f) {
      toonface::ArkitWeights w{};
      if (f >= rows / 2) w[static_cast<size_t>(toonface::arkit_index("jawOpen"))] = 1.0;  // mouth opens
      take.write(f, w, 0, 0, 0);
    }
  }
  const CommandResult r = run("play " + dir + "/take.csv --avatar cartoon --fps 24 --record " + dir +
                              "/out.mp4 --report " + dir + "/r.json");
  ASSERT_EQ(r.code, 0) << r.output;
  const nlohmann::json report = read_json(dir + "/r.json");
  EXPECT_EQ(report["frames"], rows);
  EXPECT_EQ(report["frames_recorded"], rows);
  EXPECT_EQ(report["arkit_columns"], toonface::kArkitCount);
  const std::vector<cv::Mat> frames = read_video_frames(dir + "/out.mp4");
  ASSERT_EQ(frames.size(), static_cast<size_t>(rows));
  EXPECT_NEAR(cv::VideoCapture(dir + "/out.mp4").get(cv::CAP_PROP_FPS), 24.0, 0.01);
  // Same weights, same picture (up to the codec); other weights, another picture.
  const double same = cv::norm(frames[1], frames[2], cv::NORM_L1) / static_cast<double>(frames[1].total());
  const double moved =
      cv::norm(frames[1], frames[rows - 2], cv::NORM_L1) / static_cast<double>(frames[1].total());
  EXPECT_LT(same, 1.0);
  EXPECT_GT(moved, 4.0 * same + 0.5) << "jawOpen 1 should change the rendered avatar";
  std::filesystem::remove_all(dir);
}

TEST(Play, BrokenTakesAreClearErrors) {
  const std::string dir = toonface::test::scratch_dir("play_bad");
  CommandResult r = run("play " + dir + "/missing.csv --avatar cartoon");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("toonface: error: cannot read weights CSV '" + dir + "/missing.csv'"),
            std::string::npos)
      << r.output;
  std::ofstream(dir + "/bad.csv")
      << "Timecode,BlendShapeCount,JawOpen\n00:00:00:00.000,1,0.5\n00:00:00:01.000,1\n";
  r = run("play " + dir + "/bad.csv --avatar cartoon --record " + dir + "/out.mp4");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("line 3: 2 fields, the header has 3"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir + "/out.mp4")) << "nothing is recorded from a broken take";
  std::ofstream(dir + "/video.csv") << "not,a,take\n";
  r = run("play " + dir + "/video.csv --avatar cartoon");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("not a Live Link Face CSV"), std::string::npos) << r.output;
  r = run("play " + dir + "/bad.csv --fps 0");
  EXPECT_NE(r.code, 0) << r.output;
  std::filesystem::remove_all(dir);
}

TEST(CtrlC, ReplayStopsCleanlyAndTheRecordingStaysPlayable) {
  TOONFACE_REQUIRE_DATA("video/cap12_edit.webm");
  const std::string dir = toonface::test::scratch_dir("ctrl_c_replay");
  // cap12 has 1316 frames (about 20 s here): the interrupt comes early.
  const CommandResult r =
      run_and_interrupt("replay " + toonface::test::data_file("video/cap12_edit.webm") +
                            " --headless --avatar cartoon --record " + dir + "/out.mp4 --weights " + dir +
                            "/w.csv --report " + dir + "/r.json",
                        "[ $(wc -l <" + dir + "/w.csv) -gt 25 ]");  // 25 frames done
  EXPECT_NE(r.output.find("rc=0"), std::string::npos) << r.output;
  const nlohmann::json report = read_json(dir + "/r.json");
  EXPECT_TRUE(report["interrupted"].get<bool>());
  const int recorded = report["frames_recorded"];
  EXPECT_GT(recorded, 0);
  EXPECT_LT(recorded, 1316);
  EXPECT_EQ(static_cast<int>(read_video_frames(dir + "/out.mp4").size()), recorded);
  EXPECT_EQ(static_cast<int>(toonface::read_live_link_csv(dir + "/w.csv").weights.size()),
            report["frames"].get<int>());
  std::filesystem::remove_all(dir);
}

TEST(CtrlC, PlayStopsCleanlyAndTheRecordingStaysPlayable) {
  const std::string dir = toonface::test::scratch_dir("ctrl_c_play");
  const int rows = 20000;  // long enough to be interrupted
  {
    toonface::LiveLinkCsvWriter take(dir + "/take.csv", 30.0);
    toonface::ArkitWeights w{};
    for (int f = 0; f < rows; ++f) take.write(f, w, 0, 0, 0);
  }
  const CommandResult r = run_and_interrupt(
      "play " + dir + "/take.csv --avatar cartoon --record " + dir + "/out.mp4 --report " + dir + "/r.json",
      "[ -s " + dir + "/out.mp4 ]");  // the encoder writes once frames come, in the loop
  EXPECT_NE(r.output.find("rc=0"), std::string::npos) << r.output;
  const nlohmann::json report = read_json(dir + "/r.json");
  EXPECT_TRUE(report["interrupted"].get<bool>());
  const int recorded = report["frames_recorded"];
  EXPECT_GT(recorded, 0);
  EXPECT_LT(recorded, rows);
  EXPECT_EQ(static_cast<int>(read_video_frames(dir + "/out.mp4").size()), recorded);
  std::filesystem::remove_all(dir);
}

}  // namespace
