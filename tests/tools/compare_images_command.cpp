// `toonface compare-images A B` end to end on PNGs the test draws: the printed line, the report's keys
// and values, the background flag, and one clear error line for each bad input.
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "run_command.h"
#include "test_data.h"

namespace {

using toonface::test::CommandResult;
using toonface::test::expect_error;
using toonface::test::run_toonface;

/// A picture of \p size in \p background with \p rect filled with \p fill (both B, G, R).
std::string write_picture(const std::string& path, cv::Size size, cv::Scalar background, cv::Rect rect,
                          cv::Scalar fill) {
  cv::Mat image(size, CV_8UC3, background);
  image(rect).setTo(fill);
  EXPECT_TRUE(cv::imwrite(path, image)) << path;
  return path;
}

}  // namespace

TEST(CompareImagesCommand, PrintsAndReportsIouAndColourDifference) {
  const std::string dir = toonface::test::scratch_dir("compare_images");
  const cv::Scalar white(255, 255, 255);
  // 40x20 at (10,10) and at (30,20): intersection 200 pixels, union 1400; fills 30 apart in red.
  const std::string a =
      write_picture(dir + "/a.png", {100, 60}, white, {10, 10, 40, 20}, cv::Scalar(0, 0, 200));
  const std::string b =
      write_picture(dir + "/b.png", {100, 60}, white, {30, 20, 40, 20}, cv::Scalar(0, 0, 170));
  const CommandResult r = run_toonface("compare-images " + a + " " + b + " --report " + dir + "/r.json");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("iou 0.143 colour_diff 10.0"), std::string::npos) << r.output;
  std::ifstream in(dir + "/r.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_DOUBLE_EQ(j.at("iou").get<double>(), 200.0 / 1400.0);
  EXPECT_DOUBLE_EQ(j.at("colour_difference").get<double>(), 10.0);  // 30 in one channel of three
  EXPECT_EQ(j.at("pixels_a").get<long>(), 800);
  EXPECT_EQ(j.at("pixels_b").get<long>(), 800);
  EXPECT_EQ(j.at("width").get<int>(), 100);
}

TEST(CompareImagesCommand, BackgroundFlagIsRgb) {
  const std::string dir = toonface::test::scratch_dir("compare_images_background");
  // A pure blue background (R,G,B = 0,0,255; OpenCV B,G,R = 255,0,0) with a black square.
  const cv::Scalar blue(255, 0, 0);
  const std::string a = write_picture(dir + "/a.png", {50, 40}, blue, {0, 0, 10, 10}, cv::Scalar(0, 0, 0));
  CommandResult r =
      run_toonface("compare-images " + a + " " + a + " --background 0,0,255 --report " + dir + "/r.json");
  ASSERT_EQ(r.code, 0) << r.output;
  std::ifstream in(dir + "/r.json");
  EXPECT_EQ(nlohmann::json::parse(in).at("pixels_a").get<long>(), 100);
  // Read as B,G,R it would be red, and the whole picture would be foreground.
  r = run_toonface("compare-images " + a + " " + a + " --background 255,0,0 --report " + dir + "/r2.json");
  ASSERT_EQ(r.code, 0) << r.output;
  std::ifstream in2(dir + "/r2.json");
  EXPECT_EQ(nlohmann::json::parse(in2).at("pixels_a").get<long>(), 50 * 40);
}

TEST(CompareImagesCommand, BadInputsGiveOneErrorLine) {
  const std::string dir = toonface::test::scratch_dir("compare_images_bad");
  const cv::Scalar white(255, 255, 255);
  const std::string a = write_picture(dir + "/a.png", {40, 30}, white, {0, 0, 5, 5}, cv::Scalar(0, 0, 0));
  const std::string b = write_picture(dir + "/b.png", {30, 40}, white, {0, 0, 5, 5}, cv::Scalar(0, 0, 0));
  expect_error(run_toonface("compare-images " + a + " " + b), "differ in size: A is 40x30, B is 30x40");
  expect_error(run_toonface("compare-images " + a + " " + dir + "/absent.png"), "absent.png");
  std::ofstream(dir + "/junk.png") << "not a picture";
  expect_error(run_toonface("compare-images " + dir + "/junk.png " + a), "cannot read the image");
  expect_error(run_toonface("compare-images " + a + " " + a + " --background 1,2"), "expected R,G,B");
  expect_error(run_toonface("compare-images " + a + " " + a + " --background 1,2,300"), "0..255");
}
