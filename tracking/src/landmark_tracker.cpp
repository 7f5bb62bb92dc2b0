#include "tracking/landmark_tracker.h"

#include "fit_checks.h"
#include "tracking/asm.h"
#include "tracking/dlib_tracker.h"

#include <stdexcept>

namespace toonface {

LandmarkTracker::LandmarkTracker(std::unique_ptr<LandmarkFitter> fitter,
                                 std::unique_ptr<FaceDetector> detector, TrackerOptions options)
    : fitter_(std::move(fitter)), detector_(std::move(detector)), options_(options) {
  if (!fitter_ || !detector_) throw std::invalid_argument("LandmarkTracker needs a fitter and a detector");
}

bool LandmarkTracker::acceptable(const FitResult& fit, const cv::Size& size) const {
  float threshold = options_.lost_quality >= 0 ? options_.lost_quality : fitter_->lost_quality();
  return fit.quality >= threshold && face_like(fit, size);
}

bool LandmarkTracker::face_like(const FitResult& fit, const cv::Size& size) const {
  if (!fit.landmarks.allFinite()) return false;
  if (interocular_distance(fit.landmarks) < options_.min_interocular) return false;
  // The face's centre must stay inside the frame.
  Eigen::Vector2f c = fit.landmarks.colwise().mean().transpose();
  if (c.x() < 0 || c.y() < 0 || c.x() >= size.width || c.y() >= size.height) return false;
  return plausible_face_shape(fit.landmarks);
}

TrackedFrame LandmarkTracker::track(const cv::Mat& frame) {
  if (frame.empty()) throw std::invalid_argument("empty video frame");
  TrackedFrame out;
  if (has_previous_) {
    FitResult fit = fitter_->fit_from(frame, previous_);
    if (acceptable(fit, frame.size())) {
      out.landmarks = previous_ = fit.landmarks;
      out.quality = fit.quality;
      out.tracked = true;
      return out;
    }
  }
  // Lost (or first frame): detect, and fit the detections nearest the last known face first.
  out.detected = true;
  std::vector<cv::Rect2f> boxes = detector_->detect(frame);
  if (has_previous_) {
    cv::Rect2f last = detector_like_box(previous_);
    cv::Point2f lc(last.x + 0.5f * last.width, last.y + 0.5f * last.height);
    std::stable_sort(boxes.begin(), boxes.end(), [&](const cv::Rect2f& a, const cv::Rect2f& b) {
      auto d = [&](const cv::Rect2f& r) {
        cv::Point2f c(r.x + 0.5f * r.width - lc.x, r.y + 0.5f * r.height - lc.y);
        return c.dot(c);
      };
      return d(a) < d(b);
    });
  }
  has_previous_ = false;
  for (size_t i = 0; i < boxes.size() && i < 3; ++i) {
    FitResult fit = fitter_->fit(frame, boxes[i]);
    // A fit from a fresh detection is also trusted when its shape agrees with the detector's box:
    // the detector confirms the face where the quality predictor is unsure (e.g. a face cut by the
    // frame's edge, which the photos it was trained on never show).
    bool confirmed = face_like(fit, frame.size()) &&
                     box_iou(detector_like_box(fit.landmarks), boxes[i]) >= options_.confirm_iou;
    if (confirmed || acceptable(fit, frame.size())) {
      out.landmarks = previous_ = fit.landmarks;
      out.quality = fit.quality;
      out.tracked = has_previous_ = true;
      return out;
    }
    if (i == 0) {
      out.landmarks = fit.landmarks;
      out.quality = fit.quality;
    }
  }
  return out;
}

std::unique_ptr<LandmarkFitter> make_landmark_fitter(const std::string& name, const std::string& model_path) {
  if (name == "asm")
    return std::make_unique<ActiveShapeModel>(
        ActiveShapeModel::load(model_path.empty() ? default_asm_model_path() : model_path));
  if (name == "dlib") return make_dlib_fitter(model_path.empty() ? kDlibShapeModel : model_path);
  throw std::invalid_argument("unknown tracker '" + name + "' (use asm or dlib)");
}

}  // namespace toonface
