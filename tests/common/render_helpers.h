#pragma once
// Shared by the render tests: one headless GL context per test executable, and the foreground mask of a
// rendered image.
#include <render/gl_context.h>

#include <opencv2/core.hpp>

namespace toonface::test {

/// One context for the whole executable: creating EGL contexts is the slow part.
inline HeadlessGlContext& gl_context() {
  static HeadlessGlContext gl;
  return gl;
}

/// Pixels that differ from \p background by more than a little (sum of channel differences > 30).
inline cv::Mat foreground(const cv::Mat& image, const cv::Vec3b& background) {
  cv::Mat diff;
  cv::absdiff(image, cv::Scalar(background[0], background[1], background[2]), diff);
  cv::Mat gray;
  cv::transform(diff, gray, cv::Matx13f(1, 1, 1));
  return gray > 30;
}

}  // namespace toonface::test
