#pragma once
// Private: the ASM's local appearance descriptors. The image is resampled into a small face-aligned
// frame; there, 8 signed gradient-orientation channels are summed over square cells around each
// landmark through an 8-channel integral image (sub-pixel cell positions by bilinear lookup), and each
// landmark's grid x grid x 8 histogram is normalized SIFT-style (unit length, clipped, renormalized).
//
// Speed (tracking runs this 4 times a frame): only the part of the frame that the landmarks' cells
// touch is resampled and integrated, and the integral holds fixed-point integers (the gradient votes
// in units of 2^-k), so that a cell's sum is exact: it does not depend on where the integrated region
// starts, and training, search and a whole-frame build give bit-identical descriptors.
#include "tracking/landmarks.h"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace toonface::detail {

/// \brief atan2(y, x) in [0, 2pi) to about 0.3 degree: plenty for 45-degree bins, much cheaper than
/// std::atan2. Its polynomial defines the orientation bins (the SIMD paths use the same one).
inline float fast_angle(float y, float x) {
  float ax = std::abs(x), ay = std::abs(y);
  float mx = std::max(ax, ay), mn = std::min(ax, ay);
  if (mx == 0.f) return 0.f;
  float t = mn / mx, s = t * t;
  float r = ((-0.0464964749f * s + 0.15931422f) * s - 0.327622764f) * s * t + t;
  if (ay > ax) r = 1.57079637f - r;
  if (x < 0) r = 3.14159274f - r;
  if (y < 0) r = 6.28318548f - r;
  return r;
}

/// The instruction sets the features' hot loops can use; every one gives bit-identical results.
enum class SimdLevel { scalar, sse2, avx2 };

/// \brief The best level this CPU (and build) supports.
SimdLevel best_simd_level();

/// Integral image of 8 orientation channels over (part of) one resampled crop. Reused across builds:
/// its buffers grow once and are not reallocated per frame.
class OrientationIntegral {
 public:
  /// \brief Resamples \p image (8-bit grey or BGR) by the 2x3 affine \p image_to_frame into a
  /// \p size frame, to the same pixels as cv::warpAffine(INTER_LINEAR, BORDER_REPLICATE) (its own
  /// fixed-point map, then cv::remap; tests/tracking/asm_features.cpp checks it), but only where
  /// describe(points, c, grid) with c * grid <= \p extent reads, widened by \p margin pixels; then
  /// computes the channels and their integral there.
  void build(const cv::Mat& image, const cv::Matx23f& image_to_frame, cv::Size size, const Landmarks& points,
             float extent, int margin = 0);
  /// \brief The same over the whole frame (any points, cells up to \p extent pixels per landmark).
  void build(const cv::Mat& image, const cv::Matx23f& image_to_frame, cv::Size size, float extent);
  /// \brief Whether describe(points, cell, grid) reads only what the last build() integrated.
  bool covers(const Landmarks& points, float cell, int grid) const;
  /// \brief Writes the descriptors of \p points (frame pixels) into \p out
  /// (kNumLandmarks * grid * grid * 8 floats). \pre covers(points, cell, grid), grid <= 8;
  /// \throw std::logic_error otherwise.
  void describe(const Landmarks& points, float cell, int grid, float* out) const;
  /// \brief describe() if covers(points, cell, grid), else false (and \p out untouched).
  bool try_describe(const Landmarks& points, float cell, int grid, float* out) const;

  /// The integrated pixels (frame coordinates) of the last build.
  cv::Rect region() const { return region_; }
  /// \brief Uses \p level, or the best supported one below it (tests compare the levels).
  void set_simd_level(SimdLevel level);
  SimdLevel simd_level() const { return simd_; }

 private:
  struct CellCorners;  // every landmark's cell edges in integral corners, and their fractions
  /// \brief The corners describe(points, cell, grid) reads into \p c; false unless all are integrated.
  bool cell_corners(const Landmarks& points, float cell, int grid, CellCorners& c) const;
  void build_region(const cv::Mat& image, const cv::Matx23f& image_to_frame, cv::Rect region, float extent);

  int width_ = 0, height_ = 0;         // the frame
  cv::Rect region_;                    // pixels summed; integral corners region_.x .. region_.x + width
  int max_box_ = 0;                    // the widest corner span (integral columns) one landmark may read
  float unit_ = 1.f;                   // value of one integral step (2^-k)
  std::vector<int> adelta_, bdelta_;   // per-column terms of the resampling map
  std::vector<short> map_xy_;          // fixed-point resampling map of the region (cv::remap's CV_16SC2)
  std::vector<unsigned short> map_a_;  // its interpolation table indices (CV_16UC1)
  std::vector<uchar> crop_, grey_;     // the resampled region (+1 pixel for the gradients)
  std::vector<uchar> row_;             // one row, widened by a pixel on each side
  std::vector<int32_t> bin_, votes_;   // one row's lower bins and fixed-point vote pairs
  std::vector<uint32_t> integral_;     // (region h + 1) x (region w + 1) x 8, wrapping arithmetic
  SimdLevel simd_ = best_simd_level();
};

}  // namespace toonface::detail
