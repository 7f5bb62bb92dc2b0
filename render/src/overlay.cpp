// 2D overlays drawn with OpenCV on rendered frames (see overlay.h).
#include <render/overlay.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace toonface {

namespace {

void require_bgr(const cv::Mat& image, const char* what) {
  if (image.empty() || image.type() != CV_8UC3)
    throw std::invalid_argument(std::string(what) + " must be a non-empty 8-bit BGR image");
}

// iBUG-68 contours: [first, last] point ranges and whether they close.
struct Contour {
  int first, last;
  bool closed;
};
constexpr Contour kIbugContours[] = {{0, 16, false},  {17, 21, false}, {22, 26, false},
                                     {27, 30, false}, {31, 35, false}, {36, 41, true},
                                     {42, 47, true},  {48, 59, true},  {60, 67, true}};

}  // namespace

void draw_landmarks(cv::Mat& image, const std::vector<cv::Point2f>& landmarks, double scale,
                    cv::Point2f offset) {
  if (landmarks.empty()) return;
  constexpr int kShift = 4;  // sub-pixel coordinates for smooth lines
  auto at = [&](const cv::Point2f& p) {
    return cv::Point(static_cast<int>(std::lround((p.x * scale + offset.x) * (1 << kShift))),
                     static_cast<int>(std::lround((p.y * scale + offset.y) * (1 << kShift))));
  };
  const cv::Scalar line(80, 255, 120), dot(40, 200, 255);
  if (landmarks.size() == 68) {
    for (const Contour& c : kIbugContours) {
      std::vector<cv::Point> poly;
      for (int i = c.first; i <= c.last; ++i) poly.push_back(at(landmarks[i]));
      cv::polylines(image, poly, c.closed, line, 1, cv::LINE_AA, kShift);
    }
  }
  for (const auto& p : landmarks) cv::circle(image, at(p), 1 << kShift, dot, cv::FILLED, cv::LINE_AA, kShift);
}

void draw_camera_inset(cv::Mat& image, const cv::Mat& camera, const std::vector<cv::Point2f>& landmarks,
                       double fraction) {
  if (camera.empty()) return;
  require_bgr(camera, "the camera frame of the inset");
  if (!(fraction > 0 && fraction <= 1))
    throw std::invalid_argument("camera inset fraction must be in (0, 1]");
  const double scale = fraction * image.cols / camera.cols;
  cv::Size size(std::max(1, static_cast<int>(camera.cols * scale)),
                std::max(1, static_cast<int>(camera.rows * scale)));
  size.width = std::min(size.width, image.cols - 2);
  size.height = std::min(size.height, image.rows - 2);
  if (size.width <= 0 || size.height <= 0) return;
  const int margin = std::max(2, image.rows / 60);
  cv::Rect box(image.cols - size.width - margin, image.rows - size.height - margin, size.width, size.height);
  box &= cv::Rect(0, 0, image.cols, image.rows);
  cv::Mat roi = image(box);
  cv::resize(camera, roi, box.size(), 0, 0, cv::INTER_AREA);
  draw_landmarks(roi, landmarks, double(box.width) / camera.cols);
  cv::rectangle(image, box, cv::Scalar(40, 40, 40), 1);
}

void draw_text_lines(cv::Mat& image, const std::vector<std::string>& lines) {
  if (lines.empty()) return;
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  const double font_scale = std::clamp(image.rows / 600.0, 0.35, 1.0);
  int baseline = 0;
  const int line_height = cv::getTextSize("Ag", font, font_scale, 1, &baseline).height + baseline + 4;
  int width = 0;
  for (const auto& text : lines)
    width = std::max(width, cv::getTextSize(text, font, font_scale, 1, &baseline).width);
  cv::Rect band(0, 0, std::min(image.cols, width + 10),
                std::min(image.rows, line_height * int(lines.size()) + 6));
  cv::Mat roi = image(band);
  roi.convertTo(roi, -1, 0.45, 0);  // darken under the text
  for (size_t i = 0; i < lines.size(); ++i) {
    cv::Point origin(5, 3 + line_height * int(i + 1) - baseline - 2);
    cv::putText(image, lines[i], origin, font, font_scale, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  }
}

cv::Size side_by_side_size(cv::Size camera, cv::Size avatar) {
  if (camera.height <= 0 || avatar.height <= 0) return avatar;
  int width = static_cast<int>(std::lround(double(camera.width) * avatar.height / camera.height));
  width += width % 2;  // H.264 wants even sizes
  return {width + avatar.width, avatar.height};
}

cv::Mat side_by_side(const cv::Mat& camera, const std::vector<cv::Point2f>& landmarks,
                     const cv::Mat& avatar) {
  require_bgr(camera, "side_by_side: the camera frame");
  require_bgr(avatar, "side_by_side: the avatar frame");
  cv::Size size = side_by_side_size(camera.size(), avatar.size());
  cv::Mat out(size, CV_8UC3);
  const int camera_width = size.width - avatar.cols;
  cv::Mat left = out(cv::Rect(0, 0, camera_width, size.height));
  // INTER_AREA only where bilinear would alias (shrinking by 2 or more): at other ratios OpenCV's area
  // resize is a slow general path (1.3 ms for a 640x360 camera shown 533x300, against 0.1 ms).
  cv::resize(camera, left, left.size(), 0, 0,
             camera.rows >= 2 * size.height ? cv::INTER_AREA : cv::INTER_LINEAR);
  draw_landmarks(left, landmarks, double(camera_width) / camera.cols);
  avatar.copyTo(out(cv::Rect(camera_width, 0, avatar.cols, avatar.rows)));
  return out;
}

}  // namespace toonface
