#pragma once
// Landmark fitting on one image and tracking on video, behind one interface for every backend
// (the Active Shape Model in asm.h, dlib's regression trees in dlib_tracker.h).
#include "tracking/face_detector.h"
#include "tracking/landmarks.h"

#include <memory>
#include <string>

namespace toonface {

/// One landmark fit: the shape and how much to trust it.
struct FitResult {
  Landmarks landmarks = Landmarks::Zero();
  /// Fit quality in [0, 1]: 1 = certainly a good fit; below the fitter's lost_quality() the fit is
  /// taken as failed (face lost or landmarks off the face).
  float quality = 0.f;
};

/// A landmark fitter: places 68 points on a face in an image.
/// Requires an 8-bit grey or BGR image. Stateless between calls (so one instance per thread).
class LandmarkFitter {
 public:
  virtual ~LandmarkFitter() = default;
  /// \brief Fits the face in \p box (a box in the face detector's convention).
  /// \throw std::invalid_argument for an empty image or box.
  virtual FitResult fit(const cv::Mat& image, const cv::Rect2f& box) const = 0;
  /// \brief Fits the face starting from \p start (e.g. the previous frame's shape), the way video
  /// tracking does.
  virtual FitResult fit_from(const cv::Mat& image, const Landmarks& start) const = 0;
  /// Fits whose quality is below this are failures.
  virtual float lost_quality() const = 0;
  virtual std::string name() const = 0;
};

/// Options of LandmarkTracker.
struct TrackerOptions {
  /// Re-detect when the fit quality is below this (negative: use the fitter's lost_quality()).
  float lost_quality = -1.f;
  /// Minimum face size (interocular distance in pixels) still accepted as tracked.
  float min_interocular = 8.f;
  /// A fit from a fresh detection counts as tracked, whatever its quality, when the detector-style box
  /// of its shape overlaps the detection by at least this IoU (and the shape is face-like).
  float confirm_iou = 0.5f;
};

/// One tracked video frame.
struct TrackedFrame {
  Landmarks landmarks = Landmarks::Zero();
  float quality = 0.f;
  /// True if the face was found and fitted well in this frame (landmarks are valid).
  bool tracked = false;
  /// True if the face detector ran in this frame (start, or recovery after a loss).
  bool detected = false;
};

/// Tracks one face through a video: initializes from a face detection, then starts each frame from
/// the previous frame's shape; when the fit quality drops below the loss threshold (or the shape
/// leaves the image) it runs the detector again in the same frame and refits.
/// Owns its fitter and detector; not thread-safe (one tracker per video stream).
class LandmarkTracker {
 public:
  /// \pre fitter and detector non-null.
  LandmarkTracker(std::unique_ptr<LandmarkFitter> fitter, std::unique_ptr<FaceDetector> detector,
                  TrackerOptions options = {});
  /// \brief Tracks the face in the next frame. \throw std::invalid_argument for an empty frame.
  TrackedFrame track(const cv::Mat& frame);
  /// \brief Forgets the previous shape: the next frame starts from a detection.
  void reset() { has_previous_ = false; }
  const LandmarkFitter& fitter() const { return *fitter_; }

 private:
  bool acceptable(const FitResult& fit, const cv::Size& size) const;
  bool face_like(const FitResult& fit, const cv::Size& size) const;

  std::unique_ptr<LandmarkFitter> fitter_;
  std::unique_ptr<FaceDetector> detector_;
  TrackerOptions options_;
  Landmarks previous_ = Landmarks::Zero();
  bool has_previous_ = false;
};

/// \brief A fitter by name: "asm" (the model at \p model_path, empty = the project's committed model)
/// or "dlib" (\p model_path empty = Debian's libdlib-data 68-point predictor).
/// \throw std::invalid_argument for another name, std::runtime_error if the model cannot be loaded.
std::unique_ptr<LandmarkFitter> make_landmark_fitter(const std::string& name,
                                                     const std::string& model_path = "");

}  // namespace toonface
