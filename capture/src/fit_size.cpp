#include "capture/fit_size.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace toonface {

cv::Size fit_size(cv::Size source, cv::Size fit) {
  if (fit.width < 0 || fit.height < 0)
    throw std::invalid_argument("fit size must not be negative: " + std::to_string(fit.width) + "x" +
                                std::to_string(fit.height));
  if (source.width <= 0 || source.height <= 0) throw std::invalid_argument("fit_size of an empty size");
  double scale = 1.0;
  if (fit.width > 0) scale = std::min(scale, static_cast<double>(fit.width) / source.width);
  if (fit.height > 0) scale = std::min(scale, static_cast<double>(fit.height) / source.height);
  if (scale >= 1.0) return source;
  auto side = [scale](int length, int bound) {
    int scaled = std::max(1, static_cast<int>(std::lround(length * scale)));
    return bound > 0 ? std::min(scaled, bound) : scaled;
  };
  return {side(source.width, fit.width), side(source.height, fit.height)};
}

cv::Mat shrink_to_fit(const cv::Mat& image, cv::Size fit) {
  cv::Size target = fit_size(image.size(), fit);
  if (target == image.size()) return image;
  cv::Mat out;
  cv::resize(image, out, target, 0.0, 0.0, cv::INTER_AREA);
  return out;
}

}  // namespace toonface
