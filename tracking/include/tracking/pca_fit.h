#pragma once
/// \file pca_fit.h
/// \brief A 3D face from 68 photo landmarks (paper Eq. 10): the camera pose and the coefficients of a
/// PCA head model by regularized least squares, alternating a few times; then the G-RBF targets that
/// make the model's feature points project exactly onto the image points.

#include "tracking/head_pose.h"

#include <avatar/mesh.h>
#include <avatar/pca_model.h>
#include <avatar/rbf_deformation.h>

#include <Eigen/Core>

namespace toonface {

/// Options of PcaFitter. Residual weights are relative (1 = an ordinary landmark).
struct PcaFitOptions {
  Camera camera;              ///< the (pinhole) camera that took the photo
  int modes = 0;              ///< PCA modes fitted (0 = all of the model's)
  double sigma_px = 1.0;      ///< landmark noise: objective sum w r^2 / sigma^2 + sum a_k^2 (a_k ~ N(0, 1))
  int rounds = 6;             ///< alternations of camera pose and coefficients
  int pose_steps = 3;         ///< perspective Gauss-Newton pose steps per round
  int coefficient_steps = 1;  ///< linearized regularized least-squares steps for alpha per round
  int joint_steps = 5;        ///< then joint Levenberg-Marquardt steps on pose and alpha (same objective)
  /// The jaw contour as in the weights solver (weights_solver.h): points 0-16 count half (they slide
  /// along the silhouette), and the far side's 8 jaw points fade out between these |yaw| values.
  double jaw_weight = 0.5;
  double jaw_fade_start_deg = 15.0;
  double jaw_fade_end_deg = 35.0;
};

/// \brief The result of one fit: the head pose and the model coefficients (in the model's units, ready
/// for reconstruct()).
struct PcaFit {
  HeadPose pose;
  Eigen::VectorXd coefficients;  ///< options.modes values (model units: c_k = sqrt(lambda_k) a_k)
  double rms_px = 0.0;           ///< RMS distance of the projected model landmarks to the image ones
};

/// \brief Fits a PCA head model to 68 image landmarks.
///
/// Represents: the model's 68 landmark rows (mean and modes scaled to N(0, 1) coefficients),
/// precomputed once. Requires: a model with 68 landmark vertices and at least one mode.
/// Ensures: fit() is const and thread-safe; with noise-free landmarks of a head in the model's span
/// and a weak prior it recovers that head's coefficients and pose.
class PcaFitter {
 public:
  /// \throw std::invalid_argument if the model has not 68 landmarks or no modes, or options are bad.
  explicit PcaFitter(const PcaModel& model, PcaFitOptions options = {});

  /// \brief Camera pose and coefficients for \p landmarks (pixels, iBUG order).
  /// \throw std::invalid_argument if a landmark is not finite, naming it.
  PcaFit fit(const PixelLandmarks& landmarks) const;

  /// \brief The 68 model landmarks (model frame) for coefficients \p c (model units).
  RigLandmarks landmarks_3d(const Eigen::VectorXd& c) const;
  /// \brief The 68 model landmarks in pixels for a fit.
  PixelLandmarks project(const PcaFit& fit) const;

  /// \brief Where the model's landmarks must move (model frame) to project exactly onto \p landmarks:
  /// each fitted landmark slides parallel to the image plane at its own depth until its ray passes
  /// through the image point. These are the G-RBF targets.
  RigLandmarks exact_targets(const PcaFit& fit, const PixelLandmarks& landmarks) const;

  /// Per-landmark weights used for \p pose (the jaw fade applied).
  Eigen::Matrix<double, 68, 1> landmark_weights(const HeadPose& pose) const;
  const PcaFitOptions& options() const { return options_; }
  int mode_count() const { return static_cast<int>(bx_.cols()); }

 private:
  HeadPose initial_pose(const PixelLandmarks& u, const RigLandmarks& x) const;
  void pose_steps(const PixelLandmarks& u, const RigLandmarks& x, const Eigen::Matrix<double, 68, 1>& w,
                  HeadPose& pose) const;

  PcaFitOptions options_;
  RigLandmarks mean_;                                       ///< mean landmarks
  Eigen::Matrix<double, 68, Eigen::Dynamic> bx_, by_, bz_;  ///< mode rows scaled by sqrt(lambda)
  Eigen::VectorXd scale_;                                   ///< sqrt(lambda_k)
};

/// \brief The reconstructed head of a fit, exactly aligned with the photo: the model head for
/// \p fit.coefficients, G-RBF-deformed so that its landmark vertices project onto \p landmarks.
/// \throw std::invalid_argument if the model has no triangles; as RbfDeformation otherwise.
Mesh aligned_head(const PcaModel& model, const PcaFitter& fitter, const PcaFit& fit,
                  const PixelLandmarks& landmarks, const RbfOptions& rbf = {});

}  // namespace toonface
