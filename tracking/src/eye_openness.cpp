#include "tracking/eye_openness.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace toonface {

cv::Mat eye_patch(const cv::Mat& image, const Landmarks& landmarks, bool left_eye, int eye_px,
                  cv::Matx23f* patch_to_image) {
  if (image.empty()) throw std::invalid_argument("eye patch: empty image");
  if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3))
    throw std::invalid_argument("eye patch: image must be 8-bit grey or BGR");
  const int o = left_eye ? 42 : 36;
  if (!landmarks.middleRows(o, 6).allFinite())
    throw std::invalid_argument("eye patch: eye points not finite");
  const Eigen::RowVector2f a = landmarks.row(o), b = landmarks.row(o + 3);
  const float width = (b - a).norm();
  const int pw = eye_px * 3 / 2, ph = eye_px;
  if (!(width > 1e-3f)) return cv::Mat(ph, pw, CV_8U, cv::Scalar(0));
  // Frame -> image: x_img = c + (u * (x - pw/2) + v * (y - ph/2)) * width / eye_px.
  const Eigen::RowVector2f c = 0.5f * (a + b), u = (b - a) / width, v(-u.y(), u.x());
  const float s = width / static_cast<float>(eye_px);
  const float cx = 0.5f * static_cast<float>(pw - 1), cy = 0.5f * static_cast<float>(ph - 1);
  cv::Matx23f frame_to_image(s * u.x(), s * v.x(), c.x() - s * (u.x() * cx + v.x() * cy), s * u.y(),
                             s * v.y(), c.y() - s * (u.y() * cx + v.y() * cy));
  if (patch_to_image) *patch_to_image = frame_to_image;
  cv::Mat grey = image;
  if (image.channels() == 3) cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  cv::Mat patch;
  cv::warpAffine(grey, patch, frame_to_image, cv::Size(pw, ph), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                 cv::BORDER_REPLICATE);
  return patch;
}

double eye_openness(const cv::Mat& image, const Landmarks& landmarks, bool left_eye) {
  constexpr int kEye = 32;  // eye width in patch pixels; the corners sit at x = 8 and x = 40
  const cv::Mat patch = eye_patch(image, landmarks, left_eye, kEye);
  cv::Mat smooth;
  cv::GaussianBlur(patch, smooth, cv::Size(3, 3), 0.8);
  // The eye's inside (between the corners) and +-0.375 eye widths about the corner line: the lids and
  // iris, not the brow.
  const int x0 = 12, x1 = 36, y0 = 4, y1 = 28;
  std::vector<uchar> values;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) values.push_back(smooth.at<uchar>(y, x));
  auto quantile = [&values](double q) {
    std::vector<uchar> v = values;
    const auto k = static_cast<std::ptrdiff_t>(q * static_cast<double>(v.size() - 1));
    std::nth_element(v.begin(), v.begin() + k, v.end());
    return static_cast<double>(v[static_cast<std::size_t>(k)]);
  };
  const double dark = quantile(0.05), skin = quantile(0.6);
  if (skin - dark < 8) return 0.0;  // no contrast: nothing to measure
  const double threshold = dark + 0.5 * (skin - dark);
  // Per column, the height of the dark run through the column's darkest pixel; the eye's openness is
  // the tallest such run (averaged over 5 columns: the iris, not one dark pixel column).
  std::vector<double> height(static_cast<std::size_t>(x1 - x0), 0.0);
  for (int x = x0; x < x1; ++x) {
    int darkest = y0;
    for (int y = y0; y < y1; ++y)
      if (smooth.at<uchar>(y, x) < smooth.at<uchar>(darkest, x)) darkest = y;
    if (smooth.at<uchar>(darkest, x) >= threshold) continue;
    int top = darkest, bottom = darkest;
    while (top > y0 && smooth.at<uchar>(top - 1, x) < threshold) --top;
    while (bottom + 1 < y1 && smooth.at<uchar>(bottom + 1, x) < threshold) ++bottom;
    height[static_cast<std::size_t>(x - x0)] = bottom - top + 1;
  }
  double best = 0.0;
  for (std::size_t i = 0; i + 5 <= height.size(); ++i) {
    double sum = 0.0;
    for (std::size_t j = i; j < i + 5; ++j) sum += height[j];
    best = std::max(best, sum / 5.0);
  }
  return best / kEye;
}

namespace {

constexpr int kTemplateEye = 32;  // eye width in patch pixels: patches of 48 x 32
constexpr int kMargin = 6;        // the template is the patch without this border
constexpr int kSearch = 2;        // shifts searched around the template's place
// The similarity left when the lid covers the iris (the lash line and the skin around still match).
constexpr double kClosedSimilarity = 0.35;

}  // namespace

void EyeTemplates::calibrate(const cv::Mat& image, const Landmarks& landmarks) {
  const cv::Rect inner(kMargin, kMargin, kTemplateEye * 3 / 2 - 2 * kMargin, kTemplateEye - 2 * kMargin);
  left_ = eye_patch(image, landmarks, true, kTemplateEye)(inner).clone();
  right_ = eye_patch(image, landmarks, false, kTemplateEye)(inner).clone();
}

EyeOpenness EyeTemplates::measure(const cv::Mat& image, const Landmarks& landmarks) const {
  if (!calibrated()) throw std::logic_error("eye templates: measure() before calibrate()");
  const cv::Rect search(kMargin - kSearch, kMargin - kSearch, left_.cols + 2 * kSearch,
                        left_.rows + 2 * kSearch);
  auto similarity = [&](bool left_eye) {
    const cv::Mat patch = eye_patch(image, landmarks, left_eye, kTemplateEye);
    cv::Mat score;
    cv::matchTemplate(patch(search), left_eye ? left_ : right_, score, cv::TM_CCOEFF_NORMED);
    double best = 0.0;
    cv::minMaxLoc(score, nullptr, &best);
    if (!std::isfinite(best)) return 0.0;
    return std::clamp((best - kClosedSimilarity) / (1.0 - kClosedSimilarity), 0.0, 1.0);
  };
  return {similarity(true), similarity(false)};
}

}  // namespace toonface
