#pragma once
/// \file expression_tracker.h
/// \brief Per-frame weights for a video stream: the weights solver plus what a live stream needs around
/// it: identity and neutral calibration, EAR blinks, One Euro filtering, a smooth relax to neutral when
/// the face is lost.

#include "tracking/blink.h"
#include "tracking/one_euro_filter.h"
#include "tracking/weights_solver.h"

#include <avatar/arkit.h>

#include <optional>
#include <vector>

namespace toonface {

/// Options of ExpressionTracker.
struct ExpressionTrackerOptions {
  WeightsSolverOptions solver;
  /// Frames collected at the start (and after start_calibration()) for calibration; 0 = none.
  int calibration_frames = 10;
  bool fit_identity = true;         ///< fit identity coefficients when the rig has identity modes
  bool neutral_offset = true;       ///< subtract the per-user neutral weights
  double max_neutral_offset = 0.8;  ///< an offset above this is clipped (keeps some range)
  /// eyeBlink_L/R from the eye aspect ratio (robust on real trackers) instead of the solver's fit.
  bool ear_blink = false;
  BlinkOptions blink;
  std::optional<OneEuroParams> landmark_filter;  ///< on the 136 landmark coordinates (pixels)
  std::optional<OneEuroParams> weights_filter;   ///< on the output weights
  int relax_frames = 6;  ///< a lost face relaxes to neutral linearly over this many frames
};

/// \brief One output frame.
struct ExpressionFrame {
  HeadPose pose;
  Eigen::VectorXd weights;   ///< per ExpressionTracker::expression_names(), in [0, 1]
  double rms_px = 0.0;       ///< reprojection RMS of the solve (0 when lost)
  bool tracked = false;      ///< false while the face is lost (weights relaxing)
  bool calibrating = false;  ///< this frame was collected for calibration
};

/// \brief Turns a stream of 68-landmark frames into weights and head pose.
///
/// Represents: the state of one stream: solver, warm start, calibration, filters.
/// Requires: a rig WeightsSolver accepts. Ensures: weights in [0, 1]; after calibration a relaxed face
/// gives weights near 0; update_lost() never jumps (each weight falls by at most 1/relax_frames of its
/// last tracked value per frame). Not thread-safe.
class ExpressionTracker {
 public:
  /// \throw std::invalid_argument as WeightsSolver, or for relax_frames < 1.
  ExpressionTracker(const BlendshapeRig& rig, ExpressionTrackerOptions options = {});

  /// \brief Solves the next frame with landmarks at \p time_s seconds. \p eyes, when given, is the
  /// eye openness measured in the frame (measure_eye_openness()): with ear_blink, a lid the landmarks
  /// did not close still counts as closed (a wink).
  /// \throw std::invalid_argument for non-finite landmarks (naming the point).
  ExpressionFrame update(const PixelLandmarks& landmarks, double time_s, const EyeOpenness* eyes = nullptr);
  /// \brief The next frame when the tracker lost the face: the last pose, weights relaxing to 0.
  ExpressionFrame update_lost(double time_s);

  /// \brief Collects the next calibration_frames frames for a new calibration (e.g. on a key press).
  void start_calibration();
  /// \brief Calibrates now from frames of a relaxed face: identity, neutral offset, open-eye EAR.
  /// \throw std::invalid_argument for no frames or non-finite landmarks.
  /// \p eyes: the frames' eye openness (one per frame), or empty.
  void calibrate(const std::vector<PixelLandmarks>& neutral_frames,
                 const std::vector<EyeOpenness>& eyes = {});
  bool calibrated() const { return calibrated_; }
  /// \brief Uses known identity coefficients (see WeightsSolver::set_identity()).
  void set_identity(const Eigen::VectorXd& coefficients) { solver_.set_identity(coefficients); }
  const Eigen::VectorXd& neutral_offset() const { return offset_; }

  const WeightsSolver& solver() const { return solver_; }
  const std::vector<std::string>& expression_names() const { return solver_.expression_names(); }
  /// \brief The ARKit view of \p frame's weights (to_arkit of the rig names).
  ArkitWeights arkit(const ExpressionFrame& frame) const {
    return to_arkit(expression_names(), frame.weights);
  }

 private:
  Eigen::VectorXd apply_offset(const Eigen::VectorXd& raw) const;

  ExpressionTrackerOptions options_;
  WeightsSolver solver_;
  BlinkEstimator blink_;
  std::optional<OneEuroFilter> landmark_filter_;
  std::optional<OneEuroFilter> weights_filter_;
  WeightsSolution warm_;
  Eigen::VectorXd offset_;
  std::vector<PixelLandmarks> pending_;    ///< frames collected for calibration
  std::vector<EyeOpenness> pending_eyes_;  ///< their eye openness, when every frame had one
  bool collecting_ = false;
  bool calibrated_ = false;
  ExpressionFrame last_;        ///< last output
  Eigen::VectorXd relax_from_;  ///< weights when the face was lost
  int lost_frames_ = 0;
  int blink_left_ = -1, blink_right_ = -1;
};

}  // namespace toonface
