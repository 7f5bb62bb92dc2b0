// Screen-space ink lines from depth jumps: silhouettes against the background, an ear over the head,
// the lips over an open mouth. Done on the CPU because on llvmpipe a full-screen GL pass with
// neighbourhood taps costs several times more than OpenCV's vectorised min/max filters.
#include "depth_edges.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace toonface {

void ink_depth_edges(cv::Mat& bgr, const cv::Mat& depth, cv::Rect roi, const DepthEdgeParams& params) {
  roi &= cv::Rect(0, 0, bgr.cols, bgr.rows);
  if (roi.area() == 0 || params.radius_px <= 0) return;
  // View distance from window depth: z = n f / (f - d (f - n)) (background d = 1 gives far).
  const float n = params.near, f = params.far;
  cv::Mat distance;
  depth(roi).convertTo(distance, CV_32F, -(f - n), f);
  cv::divide(n * f, distance, distance);
  // Ink the far side of each jump: a pixel within radius of something nearer by more than the
  // threshold. The line then lies outside silhouettes (as an ink contour does) and leaves the
  // surface in front of it untouched.
  const int r = std::max(1, static_cast<int>(std::lround(params.radius_px)));
  const cv::Mat disc = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * r + 1, 2 * r + 1));
  cv::Mat nearest;
  cv::erode(distance, nearest, disc);
  cv::Mat line = (distance - nearest) > params.threshold;  // 8-bit 0/255
  // Soft edges: the line keeps full ink and gains a blurred rim, which anti-aliases it and the
  // silhouette beside it.
  cv::Mat rim;
  cv::blur(line, rim, cv::Size(3, 3));
  cv::max(line, rim, line);
  cv::Mat target = bgr(roi);
  for (int y = 0; y < roi.height; ++y) {
    const uchar* a = line.ptr<uchar>(y);
    cv::Vec3b* p = target.ptr<cv::Vec3b>(y);
    for (int x = 0; x < roi.width; ++x) {
      const int alpha = a[x];
      if (alpha == 0) continue;
      for (int c = 0; c < 3; ++c)
        p[x][c] = static_cast<uchar>((p[x][c] * (255 - alpha) + params.ink[c] * alpha) / 255);
    }
  }
}

}  // namespace toonface
