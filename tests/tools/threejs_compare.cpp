// toonface's glTF renderer against three.js (evaluation/threejs_comparison.h, `toonface compare-threejs`)
// on a real Ready Player Me avatar: every case's silhouette IoU at least the bar 0.97, the colour
// difference printed and bounded, the head yaw's sign checked against check-glb's, one-line errors.
// Skips without chromium, build/threejs (tools/setup installs both) or the avatar.
#include <evaluation/threejs_comparison.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <string>

#include "run_command.h"
#include "test_data.h"
#include "threejs.h"

namespace {

using toonface::test::CommandResult;
using toonface::test::run_shell;
using toonface::test::run_toonface;

const char* kAvatar = "avatars/rpm-brunette-t.glb";
constexpr double kIouBar = 0.97;  // the issue's
// Measured 0.42-0.48 (cpu) and 0.5-0.6 (gl) at 400x400, mostly texture filtering at the eyes and lashes;
// a wrong colour space or texture would be tens.
constexpr double kColourBound = 3.0;

std::string check_glb() { return toonface::test::source_file("tools/check-glb"); }

/// A stand-in for check-glb: a shell script running \p body.
std::string fake_check_glb(const std::string& dir, const std::string& body) {
  const std::string path = dir + "/fake-check-glb";
  std::ofstream(path) << "#!/bin/sh\n" << body << "\n";
  std::filesystem::permissions(path, std::filesystem::perms::owner_all);
  return path;
}

/// The binary's one-line error (exit 1) containing \p text.
void expect_one_line_error(const CommandResult& r, const std::string& text) {
  toonface::test::expect_error(r, text);
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
}

}  // namespace

TEST(ThreejsCompare, ReadyPlayerMeMatchesThreejsInEveryCase) {
  TOONFACE_REQUIRE_THREEJS(kAvatar);
  const std::string dir = toonface::test::scratch_dir("threejs_compare");
  toonface::ThreejsComparisonOptions options;
  options.check_glb = check_glb();
  options.work_dir = dir;
  const toonface::ThreejsComparison result =
      toonface::compare_with_threejs(toonface::test::data_file(kAvatar), options);
  ASSERT_EQ(result.cases.size(), toonface::threejs_cases().size());
  std::map<std::string, const toonface::ThreejsCaseResult*> by_name;
  double min_iou = 1;
  for (const toonface::ThreejsCaseResult& r : result.cases) {
    const toonface::ImageComparison& c = r.comparison;
    std::printf("%s iou %.4f colour_diff %.2f (toonface %ld, three.js %ld pixels)\n", r.which.name.c_str(),
                c.iou, c.colour_difference, c.pixels_a, c.pixels_b);
    EXPECT_GE(c.iou, kIouBar) << r.which.name;
    EXPECT_LT(c.colour_difference, kColourBound) << r.which.name;
    // The head fills a good part of its framing (a blank or missing render would not).
    EXPECT_GT(c.pixels_both, 400L * 400 / 10) << r.which.name;
    EXPECT_EQ(r.threejs_weights, r.which.arkit_shape.empty() ? "" : r.which.arkit_shape + "=1");
    min_iou = std::min(min_iou, c.iou);
    by_name[r.which.name] = &r;
  }
  EXPECT_EQ(result.min_iou, min_iou);

  // Each case changes toonface's picture (the weights and the yaw were applied, not five neutral renders).
  const cv::Mat& neutral = by_name.at("neutral")->toonface;
  for (const char* name : {"jawOpen", "eyeBlinkLeft", "mouthSmileLeft", "yaw20"})
    EXPECT_GT(toonface::compare_images(neutral, by_name.at(name)->toonface).pixels_changed, 100) << name;

  // The yaw's sign: three.js turned the other way matches toonface's yaw 20 far worse than the same way.
  const std::string opposite = dir + "/threejs_yaw_minus20.png";
  const CommandResult r = run_shell(check_glb() + " " + toonface::test::data_file(kAvatar) + " --render " +
                                    opposite + " --view " + dir + "/view.json --unlit --head-yaw -20");
  ASSERT_EQ(r.code, 0) << r.output;
  const toonface::ThreejsCaseResult& yaw = *by_name.at("yaw20");
  const double wrong_way = toonface::compare_images(yaw.toonface, cv::imread(opposite)).iou;
  std::printf("yaw20 against three.js at -20: iou %.4f\n", wrong_way);
  EXPECT_LT(wrong_way, yaw.comparison.iou - 0.05);

  // The picture: a row per case, three labelled columns.
  const cv::Mat picture = toonface::threejs_comparison_picture(result);
  EXPECT_EQ(picture.cols, 3 * 400);
  EXPECT_GT(picture.rows, 5 * 400);
  EXPECT_LT(picture.rows, 5 * 440);
  // The VIEW.json three.js rendered is toonface's camera.
  std::ifstream view(dir + "/view.json");
  EXPECT_EQ(nlohmann::json::parse(view), toonface::threejs_view(result.camera));
}

TEST(ThreejsCompare, CommandPrintsEachCaseAndWritesTheReport) {
  TOONFACE_REQUIRE_THREEJS(kAvatar);
  const std::string dir = toonface::test::scratch_dir("threejs_compare_command");
  const CommandResult r =
      run_toonface("compare-threejs " + toonface::test::data_file(kAvatar) + " --size 240x300 --report " +
                   dir + "/r.json --picture " + dir + "/side.png");
  ASSERT_EQ(r.code, 0) << r.output;
  const std::regex line(
      "(neutral|jawOpen|eyeBlinkLeft|mouthSmileLeft|yaw20) iou [01]\\.\\d{3} colour_diff [0-9.]+");
  int lines = 0;
  for (std::sregex_iterator it(r.output.begin(), r.output.end(), line), end; it != end; ++it) ++lines;
  EXPECT_EQ(lines, 5) << r.output;

  std::ifstream in(dir + "/r.json");
  const nlohmann::json report = nlohmann::json::parse(in);
  EXPECT_EQ(report.at("size"), nlohmann::json({240, 300}));
  EXPECT_EQ(report.at("avatar"), toonface::test::data_file(kAvatar));
  EXPECT_EQ(report.at("cases").size(), 5u);
  double min_iou = 1;
  for (const auto& [name, c] : report.at("cases").items()) {
    EXPECT_GE(c.at("iou").get<double>(), kIouBar) << name;
    EXPECT_LT(c.at("colour_difference").get<double>(), kColourBound) << name;
    EXPECT_GT(c.at("pixels_both").get<long>(), 0) << name;
    min_iou = std::min(min_iou, c.at("iou").get<double>());
  }
  EXPECT_EQ(report.at("min_iou").get<double>(), min_iou);
  const cv::Mat picture = cv::imread(dir + "/side.png");
  EXPECT_EQ(picture.cols, 3 * 240);
  EXPECT_GT(picture.rows, 5 * 300);
}

TEST(ThreejsCompare, FailuresAreOneLineNamingTheCase) {
  TOONFACE_REQUIRE_DATA(kAvatar);  // stand-ins for check-glb: no browser needed
  const std::string dir = toonface::test::scratch_dir("threejs_compare_errors");
  const std::string glb = toonface::test::data_file(kAvatar);

  const std::string failing = fake_check_glb(dir, "echo 'check-glb: error: no browser here' >&2; exit 1");
  CommandResult r = run_toonface("compare-threejs " + glb + " --check-glb " + failing);
  expect_one_line_error(r, "case neutral: check-glb: error: no browser here");

  // A PNG of the wrong size: the stand-in copies a 10x10 one to the --render path.
  cv::imwrite(dir + "/small.png", cv::Mat(10, 10, CV_8UC3, cv::Scalar(0, 0, 0)));
  const std::string wrong_size = fake_check_glb(dir, "while [ $# -gt 0 ]; do [ \"$1\" = --render ] && cp " +
                                                         dir + "/small.png \"$2\"; shift; done; exit 0");
  r = run_toonface("compare-threejs " + glb + " --check-glb " + wrong_size);
  expect_one_line_error(r, "case neutral: three.js's render is 10x10, toonface's 400x400");

  const std::string silent = fake_check_glb(dir, "exit 0");
  r = run_toonface("compare-threejs " + glb + " --check-glb " + silent);
  expect_one_line_error(r, "case neutral: check-glb wrote no readable PNG");

  r = run_toonface("compare-threejs " + glb + " --check-glb " + dir + "/absent");
  expect_one_line_error(r, "check-glb '" + dir + "/absent' does not exist");
  r = run_toonface("compare-threejs " + dir + "/absent.glb --check-glb " + silent);
  expect_one_line_error(r, "absent.glb");
  r = run_toonface("compare-threejs " + glb + " --size 400");
  expect_one_line_error(r, "--size '400'");
}
