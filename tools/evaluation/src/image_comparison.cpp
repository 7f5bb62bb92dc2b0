#include "evaluation/image_comparison.h"

#include <algorithm>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace toonface {
namespace {

/// \p what names the image in the message, e.g. "image comparison: image A".
void require_bgr(const cv::Mat& image, const std::string& what) {
  if (image.empty()) throw std::invalid_argument(what + " is empty");
  if (image.type() != CV_8UC3)
    throw std::invalid_argument(what + " is not 8-bit BGR (3 channels), it has " +
                                std::to_string(image.channels()) + " channel(s) of OpenCV depth " +
                                std::to_string(image.depth()));
}

void require_tolerance(const ImageComparisonOptions& options) {
  if (options.tolerance < 0 || options.tolerance > 254)
    throw std::invalid_argument("image comparison: the tolerance must be in 0..254, got " +
                                std::to_string(options.tolerance));
}

int max_channel_difference(const cv::Vec3b& p, const cv::Vec3b& q) {
  return std::max({std::abs(p[0] - q[0]), std::abs(p[1] - q[1]), std::abs(p[2] - q[2])});
}

std::string size_text(const cv::Mat& m) { return std::to_string(m.cols) + "x" + std::to_string(m.rows); }

}  // namespace

cv::Mat foreground_mask(const cv::Mat& image, const ImageComparisonOptions& options) {
  require_bgr(image, "foreground mask: the image");
  require_tolerance(options);
  cv::Mat mask(image.size(), CV_8U);
  for (int y = 0; y < image.rows; ++y) {
    const cv::Vec3b* row = image.ptr<cv::Vec3b>(y);
    unsigned char* out = mask.ptr<unsigned char>(y);
    for (int x = 0; x < image.cols; ++x)
      out[x] = max_channel_difference(row[x], options.background_bgr) > options.tolerance ? 255 : 0;
  }
  return mask;
}

ImageComparison compare_images(const cv::Mat& a, const cv::Mat& b, const ImageComparisonOptions& options) {
  require_bgr(a, "image comparison: image A");
  require_bgr(b, "image comparison: image B");
  require_tolerance(options);
  if (a.size() != b.size())
    throw std::invalid_argument("image comparison: the images differ in size: A is " + size_text(a) +
                                ", B is " + size_text(b));
  ImageComparison r;
  double difference_sum = 0;
  int x0 = a.cols, y0 = a.rows, x1 = -1, y1 = -1;
  for (int y = 0; y < a.rows; ++y) {
    const cv::Vec3b* pa = a.ptr<cv::Vec3b>(y);
    const cv::Vec3b* pb = b.ptr<cv::Vec3b>(y);
    for (int x = 0; x < a.cols; ++x) {
      const bool in_a = max_channel_difference(pa[x], options.background_bgr) > options.tolerance;
      const bool in_b = max_channel_difference(pb[x], options.background_bgr) > options.tolerance;
      r.pixels_a += in_a;
      r.pixels_b += in_b;
      if (in_a && in_b) {
        ++r.pixels_both;
        for (int c = 0; c < 3; ++c) difference_sum += std::abs(pa[x][c] - pb[x][c]);
      }
      if ((in_a || in_b) && max_channel_difference(pa[x], pb[x]) > options.tolerance) {
        ++r.pixels_changed;
        x0 = std::min(x0, x);
        y0 = std::min(y0, y);
        x1 = std::max(x1, x);
        y1 = std::max(y1, y);
      }
    }
  }
  r.pixels_either = r.pixels_a + r.pixels_b - r.pixels_both;
  r.iou =
      r.pixels_either > 0 ? static_cast<double>(r.pixels_both) / static_cast<double>(r.pixels_either) : 0.0;
  r.colour_difference = r.pixels_both > 0 ? difference_sum / (3.0 * static_cast<double>(r.pixels_both)) : 0.0;
  if (r.pixels_changed > 0) r.changed_box = cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1);
  return r;
}

}  // namespace toonface
