// The project's own clip end to end, as on a fresh machine: recordings/synthetic_human.mp4 (made by
// `toonface render-clip`, truth in recordings/synthetic_human.csv) replayed by the toonface binary with an
// empty data folder (so the committed ASM and dlib's HOG detector track, the built-in human solves), and
// its weights and head pose compared with the truth. Also: render-clip is deterministic and still renders
// the committed clip. The bars and how they were chosen: docs/design/recordings.md.
#include "run_command.h"
#include "test_data.h"
#include "video_frames.h"

#include <evaluation/synthetic_clip.h>
#include <tracking/weights_csv.h>

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace toonface {
namespace {

// Bars: the figures measured when the clip was committed (docs/design/recordings.md), with margin. The
// pipeline is deterministic, so the margin is for changes of the tracker and the solver, not for noise.
constexpr double kWeightsMaeBar = 0.075;  // measured 0.056
constexpr double kUndrivenBar = 0.015;    // measured 0.005
const std::vector<std::pair<std::string, double>> kShapeBars = {
    {"jawOpen", 0.035},          // 0.020
    {"eyeBlinkLeft", 0.07},      // 0.051
    {"eyeBlinkRight", 0.07},     // 0.052
    {"mouthSmileLeft", 0.075},   // 0.058 (not recovered: answering 0 scores 0.059)
    {"mouthSmileRight", 0.07},   // 0.049
    {"browDownLeft", 0.075},     // 0.056
    {"browDownRight", 0.09},     // 0.071
    {"browInnerUp", 0.07},       // 0.053
    {"browOuterUpLeft", 0.10},   // 0.076
    {"browOuterUpRight", 0.10},  // 0.075
};
// Head angle errors in degrees (median, mean): measured yaw 1.37, 1.49; pitch 0.68, 1.05; roll 0.43, 0.46.
constexpr double kYawMedianBar = 2.0, kYawMeanBar = 2.25, kPitchMedianBar = 1.0, kPitchMeanBar = 1.6,
                 kRollMedianBar = 0.7, kRollMeanBar = 0.7;
// Swing recovered (gain of measured on truth): measured yaw 0.81, pitch 0.77, roll 1.02.
constexpr double kYawGainMin = 0.65, kPitchGainMin = 0.6, kRollGainMin = 0.85, kRollGainMax = 1.2;

/// The mean of \p column of \p take over the frames where \p when holds.
template <class When>
double mean_where(const LiveLinkTake& take, int column, const std::vector<ArkitWeights>& truth, When when) {
  double sum = 0;
  int n = 0;
  for (size_t f = 0; f < truth.size() && f < take.weights.size(); ++f)
    if (when(truth[f])) sum += take.weights[f][size_t(column)], ++n;
  EXPECT_GT(n, 0) << "no frame of the truth qualifies";
  return n > 0 ? sum / n : 0.0;
}

// The truth comparison's bars (the measured figures of docs/design/recordings.md, with margin).
void expect_within_bars(const ClipScore& score) {
  EXPECT_LT(score.weights_mae, kWeightsMaeBar);
  for (const auto& [shape, bar] : kShapeBars) EXPECT_LT(score.shape_mae.at(shape), bar) << shape;
  EXPECT_LT(score.undriven_mean, kUndrivenBar);
  EXPECT_LT(score.yaw_deg.median, kYawMedianBar);
  EXPECT_LT(score.yaw_deg.mean, kYawMeanBar);
  EXPECT_LT(score.pitch_deg.median, kPitchMedianBar);
  EXPECT_LT(score.pitch_deg.mean, kPitchMeanBar);
  EXPECT_LT(score.roll_deg.median, kRollMedianBar);
  EXPECT_LT(score.roll_deg.mean, kRollMeanBar);
  EXPECT_GT(score.pose_gain.x(), kYawGainMin);
  EXPECT_GT(score.pose_gain.y(), kPitchGainMin);
  EXPECT_GT(score.pose_gain.z(), kRollGainMin);
  EXPECT_LT(score.pose_gain.z(), kRollGainMax);
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string clip_path() { return test::source_file("recordings/synthetic_human.mp4"); }
std::string truth_path() { return test::source_file("recordings/synthetic_human.csv"); }

// A fresh machine: no ../shared, TOONFACE_DATA (and --data, for the commands that take it) name an empty
// folder.
test::CommandResult run_fresh(const std::string& empty, const std::string& args) {
  return test::run_toonface(args, "EGL_PLATFORM=surfaceless TOONFACE_DATA=" + empty);
}

TEST(RecordedClip, ReplaysOnAFreshMachineCloseToTheTruth) {
  ASSERT_TRUE(std::filesystem::is_regular_file(clip_path())) << clip_path();
  const LiveLinkTake truth = read_live_link_csv(truth_path());
  const long frames = long(truth.weights.size());
  ASSERT_EQ(frames, 500);

  const std::string dir = test::scratch_dir("recorded_clip");
  const std::string empty = dir + "/empty-data";
  std::filesystem::create_directories(empty);
  const test::CommandResult r =
      run_fresh(empty, "replay " + clip_path() + " --headless --report " + dir + "/r.json --weights " + dir +
                           "/w.csv --record " + dir + "/out.mp4 --data " + empty);
  ASSERT_EQ(r.code, 0) << r.output;
  const nlohmann::json report = nlohmann::json::parse(read_text(dir + "/r.json"));
  EXPECT_EQ(report["solver_rig"], "builtin-human") << "not a fresh machine: " << report.dump();
  EXPECT_EQ(report["tracker"], "asm");

  // Every frame replayed and recorded.
  EXPECT_EQ(report["frames"].get<long>(), frames);
  EXPECT_EQ(report["frames_recorded"].get<long>(), frames);
  EXPECT_EQ(test::count_video_frames(dir + "/out.mp4"), frames);
  const LiveLinkTake measured = read_live_link_csv(dir + "/w.csv");
  ASSERT_EQ(long(measured.weights.size()), frames);
  // Tracked: the detector finds the face and the ASM keeps it.
  EXPECT_GE(report["frames_tracked"].get<double>(), 0.95 * double(frames));

  const ClipScore score = compare_with_truth(truth, measured);
  std::cout << "recorded clip vs truth: " << clip_score_json(score).dump(2) << "\n";
  EXPECT_EQ(score.frames, frames);
  expect_within_bars(score);

  // What the MAE hides: the jaw is recovered well below answering 0 (measured 0.020 against 0.044); blinks
  // and winks are seen (closed eyes read 1.00, the open eye of a wink 0.18 and 0.21, open eyes 0.04).
  EXPECT_LT(score.shape_mae.at("jawOpen"), 0.6 * score.shape_zero_mae.at("jawOpen"));
  const int left = arkit_index("eyeBlinkLeft"), right = arkit_index("eyeBlinkRight");
  auto closed = [](int k) { return [k](const ArkitWeights& w) { return w[size_t(k)] >= 0.9; }; };
  auto only = [](int k, int other) {
    return [k, other](const ArkitWeights& w) { return w[size_t(k)] >= 0.9 && w[size_t(other)] == 0; };
  };
  auto open = [&](const ArkitWeights& w) { return w[size_t(left)] == 0 && w[size_t(right)] == 0; };
  EXPECT_GT(mean_where(measured, left, truth.weights, closed(left)), 0.8);
  EXPECT_GT(mean_where(measured, right, truth.weights, closed(right)), 0.8);
  EXPECT_LT(mean_where(measured, right, truth.weights, only(left, right)), 0.4);  // a left wink
  EXPECT_LT(mean_where(measured, left, truth.weights, only(right, left)), 0.4);   // a right wink
  EXPECT_LT(mean_where(measured, left, truth.weights, open), 0.1);
  EXPECT_LT(mean_where(measured, right, truth.weights, open), 0.1);
}

// What a 720p webcam records: the clip upscaled into a 1280x720 MJPEG frame (pillarboxed, the face 1.5x
// larger), replayed with the default --input-size: decoded at half scale (640x360, the face three quarters
// of the committed clip's) and tracked as close to the truth, within the same bars.
TEST(RecordedClip, AsA720pMjpegWebcamRecordingItReplaysWithinTheSameBars) {
  const LiveLinkTake truth = read_live_link_csv(truth_path());
  const long frames = long(truth.weights.size());
  const std::string dir = test::scratch_dir("recorded_clip_720p");
  const std::string empty = dir + "/empty-data";
  std::filesystem::create_directories(empty);
  const std::string clip = dir + "/clip720.avi";
  {
    cv::VideoWriter writer(clip, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25.0, {1280, 720});
    ASSERT_TRUE(writer.isOpened());
    for (const cv::Mat& frame : test::read_video_frames(clip_path())) {
      cv::Mat big(720, 1280, CV_8UC3, cv::Scalar(40, 40, 40));
      cv::resize(frame, big(cv::Rect(160, 0, 960, 720)), {960, 720}, 0, 0, cv::INTER_LINEAR);
      writer.write(big);
    }
  }
  const test::CommandResult r = run_fresh(empty, "replay " + clip + " --headless --report " + dir +
                                                     "/r.json --weights " + dir + "/w.csv --data " + empty);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("1280x720 decoded at 640x360"), std::string::npos) << r.output;
  const nlohmann::json report = nlohmann::json::parse(read_text(dir + "/r.json"));
  EXPECT_EQ(report["native_size"], nlohmann::json({1280, 720}));
  EXPECT_EQ(report["input_size"], nlohmann::json({640, 360}));
  EXPECT_EQ(report["frames"].get<long>(), frames);
  const LiveLinkTake measured = read_live_link_csv(dir + "/w.csv");
  ASSERT_EQ(long(measured.weights.size()), frames);
  const ClipScore score = compare_with_truth(truth, measured);
  std::cout << "720p MJPEG clip vs truth: " << clip_score_json(score).dump(2) << "\n";
  expect_within_bars(score);

  // --input-size native keeps the camera's size; a bad value is one line.
  const test::CommandResult native =
      run_fresh(empty, "replay " + clip + " --headless --input-size native --report " + dir +
                           "/n.json --data " + empty);
  ASSERT_EQ(native.code, 0) << native.output;
  EXPECT_EQ(nlohmann::json::parse(read_text(dir + "/n.json"))["input_size"], nlohmann::json({1280, 720}));
  const test::CommandResult bad = run_fresh(empty, "replay " + clip + " --input-size 12x");
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.output.find("--input-size '12x': use WIDTHxHEIGHT"), std::string::npos) << bad.output;
}

TEST(RecordedClip, RenderClipIsDeterministicAndStillRendersTheCommittedClip) {
  const std::string dir = test::scratch_dir("render_clip_twice");
  const std::string empty = dir + "/empty-data";
  std::filesystem::create_directories(empty);
  for (const char* name : {"a", "b"}) {
    const test::CommandResult r =
        run_fresh(empty, "render-clip " + dir + "/" + name + ".mp4 --seconds 1.2 --report " + dir + "/" +
                             name + ".json");
    ASSERT_EQ(r.code, 0) << r.output;
  }
  // Same arguments: the same truth, byte for byte, and the same frames.
  const std::string truth_a = read_text(dir + "/a.csv");
  EXPECT_EQ(truth_a, read_text(dir + "/b.csv"));
  const std::vector<cv::Mat> a = test::read_video_frames(dir + "/a.mp4"),
                             b = test::read_video_frames(dir + "/b.mp4");
  ASSERT_EQ(a.size(), 30u);
  ASSERT_EQ(b.size(), a.size());
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].size(), cv::Size(640, 480));
    EXPECT_EQ(cv::norm(a[i], b[i], cv::NORM_INF), 0.0) << "frame " << i;
  }
  // The committed clip is what the code renders now: its truth starts with the same rows, its first
  // frames match within the encoder's loss (encoding 30 or 500 frames is not bit-identical).
  const std::string committed = read_text(truth_path());
  EXPECT_EQ(committed.substr(0, truth_a.size()), truth_a) << "recordings/ is stale: see recordings/README.md";
  const std::vector<cv::Mat> clip = test::read_video_frames(clip_path());
  ASSERT_GE(clip.size(), a.size());
  for (size_t i = 0; i < a.size(); ++i) {
    cv::Mat diff;
    cv::absdiff(a[i], clip[i], diff);
    EXPECT_LT(cv::mean(diff)[0], 2.0) << "frame " << i << ": recordings/ is stale";
  }
}

TEST(RecordedClip, RenderClipRejectsBadOutputsInOneLine) {
  const std::string dir = test::scratch_dir("render_clip_bad");
  test::expect_error(test::run_toonface("render-clip " + dir + "/clip.avi", "EGL_PLATFORM=surfaceless"),
                     "use a .webm (VP8) or .mp4 (H.264) file name");
  test::expect_error(
      test::run_toonface("render-clip /nonexistent/folder/clip.mp4", "EGL_PLATFORM=surfaceless"),
      "cannot write truth CSV '/nonexistent/folder/clip.csv'");
  const test::CommandResult r = test::run_toonface("render-clip " + dir + "/clip.mp4 --fps 0");
  EXPECT_NE(r.code, 0);
  EXPECT_FALSE(r.signaled) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir + "/clip.mp4"));
}

}  // namespace
}  // namespace toonface
