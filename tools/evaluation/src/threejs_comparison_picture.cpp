// The side-by-side picture and the report of a three.js comparison (evaluation/threejs_comparison.h).
#include "evaluation/threejs_comparison.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdio>
#include <stdexcept>

namespace toonface {
namespace {

constexpr int kLabelHeight = 16;
constexpr double kFontScale = 0.38;

/// \p image under a grey strip with \p label.
cv::Mat labelled(const cv::Mat& image, const std::string& label) {
  cv::Mat tile(image.rows + kLabelHeight, image.cols, CV_8UC3, cv::Scalar(235, 235, 235));
  image.copyTo(tile(cv::Rect(0, kLabelHeight, image.cols, image.rows)));
  // Smaller on narrow tiles, so that the label fits.
  int baseline = 0;
  const double width = cv::getTextSize(label, cv::FONT_HERSHEY_SIMPLEX, kFontScale, 1, &baseline).width;
  const double scale = std::min(kFontScale, kFontScale * (image.cols - 8) / std::max(width, 1.0));
  cv::putText(tile, label, {4, kLabelHeight - 4}, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(40, 40, 40), 1,
              cv::LINE_AA);
  return tile;
}

std::string figures(const ImageComparison& c) {
  char text[64];
  std::snprintf(text, sizeof text, "iou %.4f colour diff %.2f", c.iou, c.colour_difference);
  return text;
}

}  // namespace

cv::Mat threejs_comparison_picture(const ThreejsComparison& comparison) {
  if (comparison.cases.empty()) throw std::invalid_argument("three.js comparison picture: no case");
  const cv::Size size = comparison.cases.front().toonface.size();
  std::vector<cv::Mat> rows;
  for (const ThreejsCaseResult& r : comparison.cases) {
    if (r.toonface.empty() || r.toonface.type() != CV_8UC3 || r.toonface.size() != size ||
        r.threejs.type() != CV_8UC3 || r.threejs.size() != size)
      throw std::invalid_argument("three.js comparison picture: case " + r.which.name +
                                  " has no two BGR images of the first case's size");
    cv::Mat difference;
    cv::absdiff(r.toonface, r.threejs, difference);
    difference.convertTo(difference, CV_8UC3, 4.0);  // saturates at 255
    cv::Mat row;
    cv::hconcat(std::vector<cv::Mat>{labelled(r.toonface, r.which.name + ": toonface"),
                                     labelled(r.threejs, "three.js"),
                                     labelled(difference, "4x diff: " + figures(r.comparison))},
                row);
    rows.push_back(row);
  }
  cv::Mat picture;
  cv::vconcat(rows, picture);
  return picture;
}

nlohmann::json threejs_comparison_report(const ThreejsComparison& comparison) {
  nlohmann::json cases = nlohmann::json::object();
  for (const ThreejsCaseResult& r : comparison.cases) {
    const ImageComparison& c = r.comparison;
    const cv::Rect& box = c.changed_box;
    cases[r.which.name] = {{"iou", c.iou},
                           {"colour_difference", c.colour_difference},
                           {"pixels_toonface", c.pixels_a},
                           {"pixels_threejs", c.pixels_b},
                           {"pixels_both", c.pixels_both},
                           {"pixels_either", c.pixels_either},
                           {"pixels_changed", c.pixels_changed},
                           {"changed_box", {box.x, box.y, box.width, box.height}},
                           {"arkit_shape", r.which.arkit_shape},
                           {"head_yaw_deg", r.which.head_yaw_deg},
                           {"threejs_weights", r.threejs_weights}};
  }
  return {{"avatar", comparison.avatar},
          {"size", {comparison.width, comparison.height}},
          {"camera", threejs_view(comparison.camera)},
          {"min_iou", comparison.min_iou},
          {"cases", cases}};
}

}  // namespace toonface
