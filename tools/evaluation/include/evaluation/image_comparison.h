#pragma once
/// \file image_comparison.h
/// \brief Two renders of one view compared, e.g. toonface's against the reference glTF renderer's
/// (three.js, tools/check-glb): how well the silhouettes overlap and how close the colours are where both
/// show the avatar (docs/design/threejs-check.md).

#include <opencv2/core.hpp>

namespace toonface {

/// \brief What counts as the foreground of a render: every pixel that differs from the background colour
/// by more than \p tolerance in at least one channel.
struct ImageComparisonOptions {
  cv::Vec3b background_bgr{255, 255, 255};  ///< the view's clear colour, in OpenCV's B, G, R order
  int tolerance = 8;                        ///< per channel, 0..254; a pixel within it is background
};

/// \brief The comparison of two same-size renders A and B.
/// Ensures pixels_both <= min(pixels_a, pixels_b), pixels_either = pixels_a + pixels_b - pixels_both,
/// 0 <= iou <= 1, 0 <= colour_difference <= 255, changed_box inside the image.
struct ImageComparison {
  long pixels_a = 0;       ///< foreground pixels of A
  long pixels_b = 0;       ///< foreground pixels of B
  long pixels_both = 0;    ///< foreground in both (the intersection)
  long pixels_either = 0;  ///< foreground in either (the union)
  /// pixels_both / pixels_either; 0 when neither image has a foreground pixel (nothing drawn is no match)
  double iou = 0;
  /// mean absolute difference over the intersection's pixels and the three channels, 0-255; 0 when the
  /// intersection is empty
  double colour_difference = 0;
  long pixels_changed = 0;  ///< pixels foreground in either whose colours differ by more than the tolerance
  cv::Rect changed_box;     ///< the bounding box of those pixels; empty when there is none
};

/// \brief The foreground mask of \p image (CV_8U, 255 = foreground) by \p options.
/// \pre image is CV_8UC3 (BGR) and not empty.
/// \throw std::invalid_argument if it is empty or not 8-bit, 3-channel, or the tolerance is not in 0..254.
cv::Mat foreground_mask(const cv::Mat& image, const ImageComparisonOptions& options = {});

/// \brief Compares renders \p a and \p b of one view: their silhouettes' IoU and their colour difference
/// where both are foreground.
/// \pre a and b are CV_8UC3 (BGR), not empty, of one size.
/// \throw std::invalid_argument on an empty image, a type other than CV_8UC3, different sizes (the
/// message gives both) or a tolerance not in 0..254.
ImageComparison compare_images(const cv::Mat& a, const cv::Mat& b,
                               const ImageComparisonOptions& options = {});

}  // namespace toonface
