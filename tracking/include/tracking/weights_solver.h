#pragma once
/// \file weights_solver.h
/// \brief Head pose and blendshape weights from 68 image landmarks (paper Eq. 14: V = V0 + sum beta_i dV_i,
/// 0 <= beta_i <= 1): a closed-form weak-perspective pose start, then joint Gauss-Newton steps on the
/// perspective reprojection error in which the pose is eliminated (Schur complement) and the weights
/// step is a bounded least-squares problem (projected Newton).

#include "tracking/head_pose.h"

#include <avatar/rig.h>

#include <Eigen/Core>

#include <string>
#include <vector>

namespace toonface {

/// Options of WeightsSolver. Weights of residuals are relative (1 = an ordinary landmark).
struct WeightsSolverOptions {
  Camera camera;  ///< the camera that saw the landmarks
  /// Expressions to solve for (rig names). Empty = every rig expression with an ARKit counterpart.
  std::vector<std::string> expressions;
  int iterations = 3;      ///< joint pose + weights Gauss-Newton steps per frame
  int qp_iterations = 30;  ///< max active-set iterations of each bounded weights step
  double l2 = 2.0;         ///< L2 prior on the weights, in px^2 per unit weight^2
  /// L1 prior (sum of the weights, which are >= 0), px^2 per unit weight. 53 ICT shapes are not all
  /// separable from 68 points: without it noise spreads over look-alike shapes (eval-weights: 10 halves
  /// the error of predicting 0; 0.5 is worse than 0).
  double l1 = 10.0;
  double jaw_weight = 0.5;  ///< jaw contour points 0-16 (they slide along the silhouette)
  double eye_weight = 1.5;  ///< eyelid points 36-47 (small motions that carry blinks)
  /// The far side's jaw points (0-7 or 9-16) fade out linearly between these |yaw| values (degrees):
  /// there the tracked contour is the silhouette, not the rig's fixed vertices.
  double jaw_fade_start_deg = 15.0;
  double jaw_fade_end_deg = 35.0;
  /// Re-initialise the pose from scratch when the warm start reprojects worse than this fraction of
  /// the face size (RMS).
  double reinit_rms_fraction = 0.05;
  /// Identity fitting (calibration): modes used and the prior on their N(0, 1) coefficients, as
  /// landmark noise sigma in pixels (objective sum r^2 / sigma^2 + |alpha|^2).
  int identity_modes = 100;
  double identity_sigma_px = 1.5;
  int identity_rounds = 6;
};

/// \brief One frame's solution.
struct WeightsSolution {
  HeadPose pose;
  Eigen::VectorXd weights;  ///< one per WeightsSolver::expression_names(), each in [0, 1]
  double rms_px = 0.0;      ///< weighted RMS reprojection error of the landmarks, pixels
  bool valid() const { return weights.size() > 0; }
};

/// \brief Estimates head pose and expression weights of one rig from 68 landmarks.
///
/// Represents: the rig's 68 landmark rows (neutral, expression and identity deltas), precomputed once,
/// plus the current identity (set by fit_identity() or set_identity()).
/// Requires: a rig whose neutral.features are 68 landmark vertices and at least one solvable expression.
/// Ensures: solve() returns weights in [0, 1]; it is const and thread-safe (warm start is passed in).
class WeightsSolver {
 public:
  /// \brief Precomputes the landmark rows of \p rig.
  /// \throw std::invalid_argument if the rig has no 68 landmark vertices, an expression named in the
  /// options is absent, or no expression is left to solve for.
  explicit WeightsSolver(const BlendshapeRig& rig, WeightsSolverOptions options = {});

  /// \brief Head pose and weights for \p landmarks; \p warm (the previous frame's solution, optional)
  /// starts the iteration.
  /// \throw std::invalid_argument if a landmark is not finite (NaN/inf), naming it, or if \p warm has
  /// the wrong number of weights.
  WeightsSolution solve(const PixelLandmarks& landmarks, const WeightsSolution* warm = nullptr) const;

  /// \brief The rigid pose alone for fixed weights (closed-form weak-perspective start, then
  /// Gauss-Newton on the perspective reprojection). \throw as solve().
  HeadPose solve_pose(const PixelLandmarks& landmarks, const Eigen::VectorXd& weights) const;

  /// \brief Fits identity coefficients to frames of a relaxed face (weights 0, any poses) with the
  /// N(0, 1) prior, and uses them from now on. Returns the coefficients (identity_count() values).
  /// \throw std::invalid_argument for no frames or non-finite landmarks; std::logic_error if the rig
  /// has no identity modes.
  Eigen::VectorXd fit_identity(const std::vector<PixelLandmarks>& neutral_frames);
  /// \brief Uses \p coefficients (identity_count() values, or empty = the rig's mean face).
  /// \throw std::invalid_argument for the wrong size.
  void set_identity(const Eigen::VectorXd& coefficients);
  const Eigen::VectorXd& identity() const { return identity_; }
  int identity_count() const { return static_cast<int>(ix_.cols()); }

  /// The solved expressions' names (rig names) and their indices in rig.expressions.
  const std::vector<std::string>& expression_names() const { return names_; }
  const std::vector<int>& rig_indices() const { return rig_indices_; }
  int expression_count() const { return static_cast<int>(names_.size()); }
  /// Index of \p name among expression_names(), or -1.
  int find(const std::string& name) const;

  /// \brief The 68 landmarks in the rig frame for \p weights (current identity).
  RigLandmarks landmarks_3d(const Eigen::VectorXd& weights) const;
  /// \brief The 68 landmarks in pixels for \p pose and \p weights (current identity).
  PixelLandmarks project(const HeadPose& pose, const Eigen::VectorXd& weights) const;

  const WeightsSolverOptions& options() const { return options_; }
  /// Per-landmark residual weights before the yaw-dependent jaw fade.
  const Eigen::Matrix<double, 68, 1>& landmark_weights() const { return point_weight_; }

 private:
  void pose_steps(const PixelLandmarks& u, const RigLandmarks& x, const Eigen::Matrix<double, 68, 1>& w,
                  HeadPose& pose, int steps) const;
  HeadPose initial_pose(const PixelLandmarks& u, const RigLandmarks& x) const;
  struct Linearization;
  void joint_step(const PixelLandmarks& u, const RigLandmarks& x, const Eigen::Matrix<double, 68, 1>& w,
                  HeadPose& pose, Eigen::VectorXd& beta, Linearization& lin) const;
  Eigen::Matrix<double, 68, 1> frame_weights(const HeadPose& pose) const;

  WeightsSolverOptions options_;
  std::vector<std::string> names_;
  std::vector<int> rig_indices_;
  RigLandmarks rig_neutral_;  ///< the rig's neutral landmarks
  RigLandmarks neutral_;      ///< rig_neutral_ + identity
  // Expression deltas at the landmarks: row j, column k = coordinate of landmark j in expression k.
  Eigen::Matrix<double, 68, Eigen::Dynamic> bx_, by_, bz_;
  Eigen::Matrix<double, 68, Eigen::Dynamic> ix_, iy_, iz_;  ///< identity deltas likewise
  Eigen::VectorXd identity_;
  Eigen::Matrix<double, 68, 1> point_weight_;
};

}  // namespace toonface
