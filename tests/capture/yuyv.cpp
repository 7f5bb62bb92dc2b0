// yuyv_to_bgr against OpenCV: exact at full size, close to cvtColor + resize(INTER_AREA) when shrunk.
#include "capture/yuyv.h"

#include "mjpeg_clip.h"
#include "test_data.h"

#include <opencv2/imgproc.hpp>

#include <gtest/gtest.h>

using namespace toonface;

namespace {

/// \p bgr as YUYV rows of \p stride bytes (through OpenCV's BGR->I420, BT.601 as its YUV2BGR_YUYV),
/// the padding bytes set to 0x5A.
std::vector<std::uint8_t> to_yuyv(const cv::Mat& bgr, std::size_t stride) {
  cv::Mat i420;
  cv::cvtColor(bgr, i420, cv::COLOR_BGR2YUV_I420);
  const int w = bgr.cols, h = bgr.rows;
  const std::uint8_t* y_plane = i420.ptr<std::uint8_t>();
  const std::uint8_t* u_plane = y_plane + w * h;
  const std::uint8_t* v_plane = u_plane + w * h / 4;
  std::vector<std::uint8_t> data(stride * h, 0x5A);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; x += 2) {
      std::uint8_t* p = data.data() + y * stride + x * 2;
      int chroma = (y / 2) * (w / 2) + x / 2;
      p[0] = y_plane[y * w + x];
      p[1] = u_plane[chroma];
      p[2] = y_plane[y * w + x + 1];
      p[3] = v_plane[chroma];
    }
  return data;
}

cv::Mat reference_full(const std::vector<std::uint8_t>& data, cv::Size size, std::size_t stride) {
  cv::Mat bgr;
  cv::cvtColor(cv::Mat(size, CV_8UC2, const_cast<std::uint8_t*>(data.data()), stride), bgr,
               cv::COLOR_YUV2BGR_YUYV);
  return bgr;
}

cv::Mat frame_720p() {
  std::vector<cv::Mat> frames = test::synthetic_human_frames(TOONFACE_SOURCE_DIR, 1);
  EXPECT_EQ(frames.size(), 1u) << "recordings/synthetic_human.mp4 unreadable";
  return frames.empty() ? cv::Mat(720, 1280, CV_8UC3, cv::Scalar(90, 120, 160)) : frames[0];
}

}  // namespace

TEST(Yuyv, ShrinkFactorIsTheSmallestIntegerThatFits) {
  EXPECT_EQ(yuyv_shrink_factor({1280, 720}, {0, 0}), 1);
  EXPECT_EQ(yuyv_shrink_factor({1280, 720}, {1280, 720}), 1);
  EXPECT_EQ(yuyv_shrink_factor({1280, 720}, {640, 480}), 2);
  EXPECT_EQ(yuyv_shrink_factor({1280, 720}, {500, 500}), 3);
  EXPECT_EQ(yuyv_shrink_factor({1280, 720}, {320, 240}), 4);
  EXPECT_EQ(yuyv_shrink_factor({640, 480}, {640, 480}), 1);
  EXPECT_EQ(yuyv_shrink_factor({640, 480}, {0, 240}), 2) << "a 0 side is free";
  for (cv::Size fit : {cv::Size(640, 480), cv::Size(333, 250), cv::Size(7, 7)}) {
    int k = yuyv_shrink_factor({1280, 720}, fit);
    EXPECT_LE(1280 / k, fit.width);
    EXPECT_LE(720 / k, fit.height);
    EXPECT_TRUE(1280 / (k - 1) > fit.width || 720 / (k - 1) > fit.height) << "k - 1 would not fit";
  }
  EXPECT_EQ(yuyv_output_size({1280, 720}, {640, 480}), cv::Size(640, 360));
  EXPECT_THROW(yuyv_shrink_factor({1280, 720}, {-2, 0}), std::invalid_argument);
}

TEST(Yuyv, FullSizeIsExactlyCvtColor) {
  cv::Mat frame = frame_720p();
  const std::size_t stride = 1280 * 2 + 64;  // padded lines, as some drivers give
  std::vector<std::uint8_t> yuyv = to_yuyv(frame, stride);
  cv::Mat out = yuyv_to_bgr(yuyv.data(), {1280, 720}, stride);
  cv::Mat reference = reference_full(yuyv, {1280, 720}, stride);
  ASSERT_EQ(out.size(), cv::Size(1280, 720));
  EXPECT_EQ(cv::norm(out, reference, cv::NORM_INF), 0.0);
}

TEST(Yuyv, ShrunkConversionIsCloseToCvtColorThenInterArea) {
  cv::Mat frame = frame_720p();
  for (std::size_t stride : {std::size_t(1280 * 2), std::size_t(1280 * 2 + 128)}) {
    std::vector<std::uint8_t> yuyv = to_yuyv(frame, stride);
    cv::Mat full = reference_full(yuyv, {1280, 720}, stride);
    for (cv::Size fit : {cv::Size(640, 480), cv::Size(500, 500), cv::Size(320, 240), cv::Size(200, 200)}) {
      cv::Mat out = yuyv_to_bgr(yuyv.data(), {1280, 720}, stride, fit);
      const int k = yuyv_shrink_factor({1280, 720}, fit);
      ASSERT_EQ(out.size(), cv::Size(1280 / k, 720 / k));
      EXPECT_EQ(out.type(), CV_8UC3);
      // The reference averages whole k x k blocks too: the columns and rows left out are cut first.
      cv::Mat reference;
      cv::resize(full(cv::Rect(0, 0, out.cols * k, out.rows * k)), reference, out.size(), 0.0, 0.0,
                 cv::INTER_AREA);
      double diff = test::mean_abs_diff(out, reference);
      EXPECT_LT(diff, 2.0) << "k " << k << " stride " << stride;
      EXPECT_LT(cv::norm(out, reference, cv::NORM_INF), 40.0) << "k " << k;
    }
  }
}

TEST(Yuyv, FlatColoursSurviveTheShrink) {
  for (cv::Scalar colour : {cv::Scalar(0, 0, 0), cv::Scalar(255, 255, 255), cv::Scalar(40, 120, 200)}) {
    cv::Mat image(480, 640, CV_8UC3, colour);
    std::vector<std::uint8_t> yuyv = to_yuyv(image, 1280);
    cv::Mat full = reference_full(yuyv, {640, 480}, 1280);
    cv::Mat out = yuyv_to_bgr(yuyv.data(), {640, 480}, 1280, {320, 240});
    ASSERT_EQ(out.size(), cv::Size(320, 240));
    cv::Scalar want = cv::mean(full), got = cv::mean(out);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], want[c], 1.0) << colour;
  }
}

TEST(Yuyv, BadGeometryIsAnInvalidArgument) {
  std::vector<std::uint8_t> data(64 * 48 * 2, 128);
  EXPECT_THROW(yuyv_to_bgr(data.data(), {63, 48}, 128), std::invalid_argument) << "odd width";
  EXPECT_THROW(yuyv_to_bgr(data.data(), {64, 48}, 100), std::invalid_argument) << "line too short";
  EXPECT_THROW(yuyv_to_bgr(data.data(), {64, 0}, 128), std::invalid_argument);
  EXPECT_THROW(yuyv_to_bgr(nullptr, {64, 48}, 128), std::invalid_argument);
  EXPECT_EQ(yuyv_to_bgr(data.data(), {64, 48}, 128, {1, 1}).size(), cv::Size(1, 1));
}
