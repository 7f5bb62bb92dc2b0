// compare_images() and foreground_mask() (evaluation/image_comparison.h) on synthetic images whose
// answers are known by hand: rectangles on a background, known fills, bad inputs.
#include <evaluation/image_comparison.h>
#include <opencv2/imgproc.hpp>

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

namespace {

using toonface::compare_images;
using toonface::ImageComparison;
using toonface::ImageComparisonOptions;

const cv::Vec3b kWhite(255, 255, 255);

cv::Mat with_rect(cv::Size size, cv::Rect rect, cv::Scalar fill, cv::Vec3b background = kWhite) {
  cv::Mat image(size, CV_8UC3, cv::Scalar(background[0], background[1], background[2]));
  image(rect).setTo(fill);
  return image;
}

TEST(ImageComparison, IouOfTwoKnownRectangles) {
  // A: 40x20 at (10,10); B: 40x20 at (30,20). Intersection: x 30..50, y 20..30 = 20x10 = 200 pixels;
  // union 800 + 800 - 200 = 1400.
  const cv::Size size(100, 60);
  const cv::Mat a = with_rect(size, {10, 10, 40, 20}, cv::Scalar(0, 0, 200));
  const cv::Mat b = with_rect(size, {30, 20, 40, 20}, cv::Scalar(0, 0, 200));
  const ImageComparison r = compare_images(a, b);
  EXPECT_EQ(r.pixels_a, 800);
  EXPECT_EQ(r.pixels_b, 800);
  EXPECT_EQ(r.pixels_both, 200);
  EXPECT_EQ(r.pixels_either, 1400);
  EXPECT_DOUBLE_EQ(r.iou, 200.0 / 1400.0);
  EXPECT_DOUBLE_EQ(r.colour_difference, 0.0);  // one fill in both
  // Changed: the union less the intersection (same colour there); its box spans both rectangles.
  EXPECT_EQ(r.pixels_changed, 1200);
  EXPECT_EQ(r.changed_box, cv::Rect(10, 10, 60, 30));
}

TEST(ImageComparison, IdenticalImagesMatchExactly) {
  const cv::Mat a = with_rect({64, 48}, {5, 6, 20, 30}, cv::Scalar(10, 120, 30));
  const ImageComparison r = compare_images(a, a.clone());
  EXPECT_DOUBLE_EQ(r.iou, 1.0);
  EXPECT_DOUBLE_EQ(r.colour_difference, 0.0);
  EXPECT_EQ(r.pixels_changed, 0);
  EXPECT_TRUE(r.changed_box.empty());
}

TEST(ImageComparison, ColourDifferenceOfKnownFills) {
  // One rectangle, B, G, R = (100, 50, 0) against (110, 20, 0): |10| + |30| + |0| over 3 channels = 40 / 3.
  const cv::Mat a = with_rect({50, 50}, {10, 10, 30, 30}, cv::Scalar(100, 50, 0));
  const cv::Mat b = with_rect({50, 50}, {10, 10, 30, 30}, cv::Scalar(110, 20, 0));
  const ImageComparison r = compare_images(a, b);
  EXPECT_DOUBLE_EQ(r.iou, 1.0);
  EXPECT_NEAR(r.colour_difference, 40.0 / 3.0, 1e-12);
  EXPECT_EQ(r.pixels_changed, 900);  // 30 > the tolerance of 8 in the green channel
  EXPECT_EQ(r.changed_box, cv::Rect(10, 10, 30, 30));
}

TEST(ImageComparison, ColourDifferenceCountsOnlyTheIntersection) {
  // Left half of A's square is (0,0,0), right half (60,60,60); B has only the right half, (0,0,0).
  cv::Mat a = with_rect({40, 20}, {0, 0, 20, 20}, cv::Scalar(0, 0, 0));
  a(cv::Rect(20, 0, 20, 20)).setTo(cv::Scalar(60, 60, 60));
  const cv::Mat b = with_rect({40, 20}, {20, 0, 20, 20}, cv::Scalar(0, 0, 0));
  const ImageComparison r = compare_images(a, b);
  EXPECT_DOUBLE_EQ(r.iou, 0.5);
  EXPECT_DOUBLE_EQ(r.colour_difference, 60.0);
}

TEST(ImageComparison, BackgroundAndToleranceDecideTheForeground) {
  // On a grey background, a pixel 5 away is background at tolerance 8 and foreground at tolerance 4.
  const cv::Vec3b grey(128, 128, 128);
  const cv::Mat a = with_rect({30, 30}, {0, 0, 10, 10}, cv::Scalar(133, 128, 128), grey);
  ImageComparisonOptions options;
  options.background_bgr = grey;
  EXPECT_EQ(cv::countNonZero(toonface::foreground_mask(a, options)), 0);
  EXPECT_EQ(compare_images(a, a, options).iou, 0.0);  // nothing drawn: no match
  options.tolerance = 4;
  EXPECT_EQ(cv::countNonZero(toonface::foreground_mask(a, options)), 100);
  EXPECT_DOUBLE_EQ(compare_images(a, a, options).iou, 1.0);
  // Against white, the whole grey image is foreground.
  EXPECT_EQ(compare_images(a, a).pixels_a, 900);
}

TEST(ImageComparison, BadInputsThrowClearMessages) {
  const cv::Mat a = with_rect({40, 30}, {0, 0, 10, 10}, cv::Scalar(0, 0, 0));
  const cv::Mat b = with_rect({30, 40}, {0, 0, 10, 10}, cv::Scalar(0, 0, 0));
  try {
    (void)compare_images(a, b);
    FAIL() << "no error for different sizes";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("40x30"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("30x40"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)compare_images(cv::Mat(), a), std::invalid_argument);
  EXPECT_THROW((void)compare_images(a, cv::Mat()), std::invalid_argument);
  EXPECT_THROW((void)compare_images(cv::Mat(40, 30, CV_8UC1, cv::Scalar(0)), a), std::invalid_argument);
  EXPECT_THROW((void)toonface::foreground_mask(cv::Mat()), std::invalid_argument);
  ImageComparisonOptions options;
  options.tolerance = -1;
  EXPECT_THROW((void)compare_images(a, a, options), std::invalid_argument);
}

}  // namespace
