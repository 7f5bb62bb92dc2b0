#pragma once
/// \file eye_openness.h
/// \brief How open each eye is, measured in the image around the eye landmarks. 68-point trackers
/// (the ASM and dlib alike) close a winking eye's lid points only partly, so the eye aspect ratio
/// alone cannot tell a wink; the image can: an open eye shows a tall dark iris between the lids, a
/// closed one only the thin dark line of the lashes.

#include "tracking/blink.h"
#include "tracking/landmarks.h"

#include <opencv2/core.hpp>

namespace toonface {

/// \brief The eye-aligned grey patch around one eye: the corner-to-corner axis is horizontal, the eye
/// width (corner distance) is \p eye_px pixels, the patch spans 1.5 eye widths by 1 eye width, centred
/// on the corners' midpoint. \p left_eye selects the subject's left eye (points 42-47), else 36-41.
/// \throw std::invalid_argument for an empty image, non-8-bit image or non-finite eye points.
/// \p patch_to_image, when given, receives the affine map from patch to image pixels.
cv::Mat eye_patch(const cv::Mat& image, const Landmarks& landmarks, bool left_eye, int eye_px = 32,
                  cv::Matx23f* patch_to_image = nullptr);

/// \brief The measured openness of one eye: the height of the dark iris region between the lids over
/// the eye width (about 0.3-0.45 open, under 0.15 closed). 0 when the eye corners coincide.
/// \throw std::invalid_argument as eye_patch().
double eye_openness(const cv::Mat& image, const Landmarks& landmarks, bool left_eye);

/// \brief How much each eye still looks like it did open: per eye, the normalized cross-correlation
/// of its patch with the same eye's patch from a frame with open eyes (calibration), best over shifts
/// of +-2 patch pixels, 0.35 (a closed eye) mapped to 0. The correlation is about 0.7-1 for the open eye
/// (lighting and small pose changes), lower when the lid covers the iris. Robust where the dark-run openness
/// is fooled by lashes, creases and shadows.
///
/// Represents: the two open-eye templates of one user. Requires calibration before measure().
class EyeTemplates {
 public:
  /// \brief Takes both eyes' open templates from \p image. \throw std::invalid_argument as eye_patch().
  void calibrate(const cv::Mat& image, const Landmarks& landmarks);
  bool calibrated() const { return !left_.empty() && !right_.empty(); }
  /// \brief The similarity of each eye to its template on the EyeOpenness scale: 1 for the template
  /// itself, 0 at or below the similarity of a closed eye (0.35).
  /// \throw std::logic_error before calibrate(); std::invalid_argument as eye_patch().
  EyeOpenness measure(const cv::Mat& image, const Landmarks& landmarks) const;

 private:
  cv::Mat left_, right_;  ///< inner parts of the open-eye patches
};

/// \brief eye_openness() of both eyes. \throw std::invalid_argument as eye_patch().
inline EyeOpenness measure_eye_openness(const cv::Mat& image, const Landmarks& landmarks) {
  return {eye_openness(image, landmarks, true), eye_openness(image, landmarks, false)};
}

}  // namespace toonface
