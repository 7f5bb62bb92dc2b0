#include "tracking/expression_tracker.h"

#include <algorithm>
#include <stdexcept>

namespace toonface {

ExpressionTracker::ExpressionTracker(const BlendshapeRig& rig, ExpressionTrackerOptions options)
    : options_(std::move(options)), solver_(rig, options_.solver), blink_(options_.blink) {
  if (options_.relax_frames < 1) throw std::invalid_argument("relax_frames must be >= 1");
  if (options_.landmark_filter) landmark_filter_.emplace(2 * 68, *options_.landmark_filter);
  if (options_.weights_filter) weights_filter_.emplace(solver_.expression_count(), *options_.weights_filter);
  offset_ = Eigen::VectorXd::Zero(solver_.expression_count());
  last_.weights = offset_;
  blink_left_ = solver_.find("eyeBlink_L");
  blink_right_ = solver_.find("eyeBlink_R");
  collecting_ = options_.calibration_frames > 0;
}

void ExpressionTracker::start_calibration() {
  pending_.clear();
  pending_eyes_.clear();
  collecting_ = options_.calibration_frames > 0;
}

void ExpressionTracker::calibrate(const std::vector<PixelLandmarks>& frames,
                                  const std::vector<EyeOpenness>& eyes) {
  if (frames.empty()) throw std::invalid_argument("calibration: no frames");
  if (options_.fit_identity && solver_.identity_count() > 0) solver_.fit_identity(frames);
  // The weights a relaxed face still gets (tracker bias, identity the model cannot express) become
  // the neutral offset: their per-expression median.
  std::vector<Eigen::VectorXd> solved;
  std::vector<HeadPose> poses;
  WeightsSolution warm;
  for (const auto& u : frames) {
    warm = solver_.solve(u, warm.valid() ? &warm : nullptr);
    solved.push_back(warm.weights);
    poses.push_back(warm.pose);
  }
  offset_.setZero(solver_.expression_count());
  if (options_.neutral_offset) {
    std::vector<double> column(solved.size());
    for (int k = 0; k < solver_.expression_count(); ++k) {
      for (std::size_t f = 0; f < solved.size(); ++f) column[f] = solved[f][k];
      std::nth_element(column.begin(), column.begin() + static_cast<long>(column.size() / 2), column.end());
      offset_[k] = std::min(column[column.size() / 2], options_.max_neutral_offset);
    }
  }
  blink_.calibrate(frames, poses, eyes.size() == frames.size() ? eyes : std::vector<EyeOpenness>{});
  calibrated_ = true;
  collecting_ = false;
  pending_.clear();
  pending_eyes_.clear();
}

Eigen::VectorXd ExpressionTracker::apply_offset(const Eigen::VectorXd& raw) const {
  // Rescale so that the offset maps to 0 and 1 stays 1.
  return ((raw - offset_).array() / (1.0 - offset_.array())).cwiseMax(0.0).cwiseMin(1.0).matrix();
}

ExpressionFrame ExpressionTracker::update(const PixelLandmarks& landmarks, double time_s,
                                          const EyeOpenness* eyes) {
  PixelLandmarks u = landmarks;
  if (landmark_filter_) {
    // Validate before filtering so a NaN never enters the filter state (solve() names the point).
    if (!landmarks.allFinite()) (void)solver_.solve(landmarks);
    const Eigen::Map<const Eigen::VectorXd> flat(landmarks.data(), 136);
    const Eigen::VectorXd filtered = landmark_filter_->filter(flat, time_s);
    u = Eigen::Map<const PixelLandmarks>(filtered.data());
  }
  warm_ = solver_.solve(u, warm_.valid() ? &warm_ : nullptr);
  ExpressionFrame frame;
  frame.pose = warm_.pose;
  frame.rms_px = warm_.rms_px;
  frame.tracked = true;
  frame.weights = apply_offset(warm_.weights);
  if (options_.ear_blink && blink_left_ >= 0 && blink_right_ >= 0) {
    const BlinkWeights b = blink_.estimate(u, warm_.pose, eyes);
    frame.weights[blink_left_] = b.left;
    frame.weights[blink_right_] = b.right;
  }
  if (weights_filter_) {
    if (lost_frames_ > 0) weights_filter_->reset_to(last_.weights, time_s - 1e-3);
    frame.weights = weights_filter_->filter(frame.weights, time_s).cwiseMax(0.0).cwiseMin(1.0);
  }
  if (collecting_) {
    pending_.push_back(landmarks);
    if (eyes) pending_eyes_.push_back(*eyes);
    frame.calibrating = true;
    if (static_cast<int>(pending_.size()) >= options_.calibration_frames)
      calibrate(std::vector(pending_), std::vector(pending_eyes_));
  }
  lost_frames_ = 0;
  last_ = frame;
  return frame;
}

ExpressionFrame ExpressionTracker::update_lost(double time_s) {
  if (lost_frames_ == 0) relax_from_ = last_.weights;
  ++lost_frames_;
  ExpressionFrame frame = last_;
  frame.tracked = false;
  frame.calibrating = false;
  frame.rms_px = 0.0;
  const double keep = std::max(0.0, 1.0 - static_cast<double>(lost_frames_) / options_.relax_frames);
  frame.weights = keep * relax_from_;
  warm_ = WeightsSolution{};  // the face may come back anywhere
  last_ = frame;
  return frame;
}

}  // namespace toonface
