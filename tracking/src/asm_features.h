#pragma once
// Private: the ASM's local appearance descriptors. The image is resampled into a small face-aligned
// frame; there, 8 signed gradient-orientation channels are summed over square cells around each
// landmark through an 8-channel integral image (sub-pixel cell positions by bilinear lookup), and each
// landmark's grid x grid x 8 histogram is normalized SIFT-style (unit length, clipped, renormalized).
#include "tracking/landmarks.h"

#include <opencv2/core.hpp>

#include <vector>

namespace toonface::detail {

/// Integral image of 8 orientation channels of one resampled crop.
class OrientationIntegral {
 public:
  /// \brief Resamples \p image (8-bit grey or BGR) by the 2x3 affine \p image_to_frame into a
  /// \p size crop, then computes the channels and their integral.
  void build(const cv::Mat& image, const cv::Matx23f& image_to_frame, cv::Size size);
  /// \brief Appends-free: writes the descriptors of \p points (frame pixels) into \p out
  /// (kNumLandmarks * grid * grid * 8 floats).
  void describe(const Landmarks& points, float cell, int grid, float* out) const;

 private:
  int width_ = 0, height_ = 0;
  cv::Mat crop_, grey_;
  std::vector<float> integral_;  // (height+1) x (width+1) x 8
};

}  // namespace toonface::detail
