#pragma once
// Private: the cartoon ink line, drawn on the CPU where the depth buffer jumps (see depth_edges.cpp).
#include <opencv2/core.hpp>

namespace toonface {

/// \brief What ink_depth_edges needs to turn window depths into distances.
struct DepthEdgeParams {
  float near = 0.1f;  ///< the projection's near and far planes
  float far = 10.f;
  float threshold = 1.f;      ///< a jump in view depth larger than this draws a line
  float radius_px = 2.f;      ///< line width, outside the nearer surface
  cv::Vec3b ink{20, 18, 28};  ///< BGR
};

/// \brief Darkens \p bgr along depth discontinuities of \p depth (window depths 0..1, 1 = background,
/// both in GL's bottom-up row order flipped to top-down like \p bgr), inside \p roi only.
/// Requires: bgr CV_8UC3 and depth CV_32F of the same size; roi inside them.
void ink_depth_edges(cv::Mat& bgr, const cv::Mat& depth, cv::Rect roi, const DepthEdgeParams& params);

}  // namespace toonface
