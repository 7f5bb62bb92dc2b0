// `toonface live`: no camera gives a clear one-line error and a non-zero exit; a paced video standing in
// for the camera runs the live loop headless (and in a window under xvfb-run), records, and reports
// latency.
#include "run_command.h"
#include "test_data.h"
#include "video_frames.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <nlohmann/json.hpp>

#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace {

using toonface::test::CommandResult;

CommandResult run(const std::string& prefix, const std::string& args) {
  return toonface::test::run_shell(prefix + " " + std::string(TOONFACE_BIN) + " " + args);
}

using toonface::test::count_video_frames;

bool has_camera() { return std::filesystem::exists("/dev/video0"); }

// The first \p frames frames of cap13 as an MJPEG clip at 25 fps (the live loop reads it paced).
std::string short_clip(const std::string& dir, int frames) {
  cv::VideoCapture in(toonface::test::data_file("video/cap13_edit2.webm"));
  const std::string path = dir + "/clip.avi";
  cv::VideoWriter out;
  cv::Mat frame;
  for (int i = 0; i < frames && in.read(frame); ++i) {
    if (!out.isOpened()) out.open(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25.0, frame.size());
    out.write(frame);
  }
  return path;
}

}  // namespace

TEST(Live, WithoutACameraSaysSoAndFails) {
  if (has_camera()) GTEST_SKIP() << "this machine has a camera";
  const CommandResult r = run("", "live --headless");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("toonface: error: no camera found"), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << "one line: " << r.output;
}

TEST(Live, NamedDeviceThatIsNotThere) {
  const CommandResult r = run("", "live --headless --device /dev/video97");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("/dev/video97"), std::string::npos) << r.output;
}

TEST(Live, WindowWithoutADisplayIsAClearError) {
  TOONFACE_REQUIRE_DATA("video/cap13_edit2.webm");
  const std::string dir = toonface::test::scratch_dir("live_nodisplay");
  const std::string clip = short_clip(dir, 5);
  const CommandResult r = run("env -u DISPLAY", "live --video " + clip + " --avatar cartoon");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("no display"), std::string::npos) << r.output;
}

TEST(Live, PacedVideoHeadlessRecordsAndReportsLatency) {
  TOONFACE_REQUIRE_DATA("video/cap13_edit2.webm");
  const std::string dir = toonface::test::scratch_dir("live_video");
  const std::string clip = short_clip(dir, 30);
  const CommandResult r = run("EGL_PLATFORM=surfaceless",
                              "live --headless --video " + clip + " --avatar cartoon --record " + dir +
                                  "/out.mp4 --weights " + dir + "/w.csv --report " + dir + "/r.json");
  ASSERT_EQ(r.code, 0) << r.output;
  nlohmann::json report = nlohmann::json::parse(std::ifstream(dir + "/r.json"));
  const int frames = report["frames"].get<int>();
  // Latest-frame mode: a slow frame may be dropped, never queued; every frame is accounted for.
  EXPECT_EQ(frames + report["frames_dropped"].get<int>(), 30) << r.output;
  EXPECT_GE(frames, 1);  // how many keep up depends on the machine's load: no speed claim here
  EXPECT_GE(report["frames_tracked"].get<int>(), frames / 2);
  EXPECT_EQ(report["frames_recorded"].get<int>(), frames);
  EXPECT_EQ(count_video_frames(dir + "/out.mp4"), frames);
  EXPECT_GT(report["latency_ms_median"].get<double>(), 0.0);
  EXPECT_GE(report["latency_ms_p95"].get<double>(), report["latency_ms_median"].get<double>());
  EXPECT_FALSE(report["window"].get<bool>());
  // Paced: 30 frames at 25 fps take about 1.2 s, so the loop cannot run faster than the source.
  EXPECT_LT(report["fps"].get<double>(), 40.0);
}

TEST(Live, WindowUnderXvfb) {
  TOONFACE_REQUIRE_DATA("video/cap13_edit2.webm");
  if (!std::filesystem::exists("/usr/bin/xvfb-run")) GTEST_SKIP() << "xvfb-run is not installed";
  const std::string dir = toonface::test::scratch_dir("live_window");
  const std::string clip = short_clip(dir, 10);
  const CommandResult r = run("xvfb-run -a -s '-screen 0 1280x720x24'",
                              "live --video " + clip + " --avatar cartoon --report " + dir + "/r.json");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("window"), std::string::npos) << r.output;
  nlohmann::json report = nlohmann::json::parse(std::ifstream(dir + "/r.json"));
  EXPECT_TRUE(report["window"].get<bool>());
  EXPECT_GE(report["frames"].get<int>(), 1);
}

TEST(Live, SettingsPanelUnderXvfb) {
  TOONFACE_REQUIRE_DATA("video/cap13_edit2.webm");
  if (!std::filesystem::exists("/usr/bin/xvfb-run")) GTEST_SKIP() << "xvfb-run is not installed";
  const std::string dir = toonface::test::scratch_dir("live_panel");
  const std::string clip = short_clip(dir, 10);
  const CommandResult r = run("xvfb-run -a -s '-screen 0 1280x720x24'",
                              "live --video " + clip + " --avatar cartoon --panel --gain 1.5 --screenshot " +
                                  dir + "/shot.png --report " + dir + "/r.json");
  ASSERT_EQ(r.code, 0) << r.output;
  nlohmann::json report = nlohmann::json::parse(std::ifstream(dir + "/r.json"));
  EXPECT_TRUE(report["window"].get<bool>());
  EXPECT_TRUE(report["panel"].get<bool>());
  EXPECT_GE(report["frames"].get<int>(), 1);
  EXPECT_EQ(report["frames"].get<int>() + report["frames_dropped"].get<int>(), 10) << r.output;
  // The screenshot is the whole window (the 400x300 clip beside the 400x300 avatar, scaled 3/2); the
  // panel's dark background covers its top left corner, where the camera frame alone is brighter.
  const cv::Mat shot = cv::imread(dir + "/shot.png");
  ASSERT_FALSE(shot.empty()) << r.output;
  EXPECT_EQ(shot.cols, 1200);
  EXPECT_EQ(shot.rows, 450);
  const double panel_mean = cv::mean(shot(cv::Rect(20, 200, 100, 100)))[0];
  const double camera_mean = cv::mean(shot(cv::Rect(400, 200, 100, 100)))[0];
  EXPECT_LT(panel_mean, camera_mean) << "panel " << panel_mean << ", camera " << camera_mean;
}

TEST(Live, ScreenshotNeedsTheWindow) {
  const CommandResult r = run("", "live --headless --video /nonexistent.avi --screenshot x.png");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("--screenshot needs the window"), std::string::npos) << r.output;
}

// The settings reach the weights: with --gain 0 (the panel's gain slider at 0) every blendshape column
// of the weights CSV is 0, while gain 1 moves some on the same clip.
TEST(Live, GainReachesTheWeights) {
  TOONFACE_REQUIRE_DATA("video/cap13_edit2.webm");
  const std::string dir = toonface::test::scratch_dir("live_gain");
  const std::string clip = short_clip(dir, 12);
  auto max_weight = [&](const std::string& gain) {
    const std::string csv = dir + "/w" + gain + ".csv";
    const CommandResult r =
        run("EGL_PLATFORM=surfaceless",
            "live --headless --video " + clip + " --avatar cartoon --gain " + gain + " --weights " + csv);
    EXPECT_EQ(r.code, 0) << r.output;
    std::ifstream in(csv);
    std::string line;
    std::getline(in, line);  // header
    double best = 0;
    int rows = 0;
    while (std::getline(in, line)) {
      std::stringstream fields(line);
      std::string field;
      for (int column = 0; std::getline(fields, field, ','); ++column)
        if (column >= 2 && column < 2 + 52) best = std::max(best, std::stod(field));
      ++rows;
    }
    EXPECT_GE(rows, 1);
    return best;
  };
  EXPECT_EQ(max_weight("0"), 0.0);
  EXPECT_GT(max_weight("1"), 0.0);
}
