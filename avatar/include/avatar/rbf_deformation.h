#pragma once
/// \file rbf_deformation.h
/// \brief G-RBF (paper Eq. 6-7): a Hardy multiquadric RBF over geodesic distances from feature points.

#include <avatar/geodesic_heat.h>
#include <avatar/mesh.h>

#include <Eigen/LU>
#include <Eigen/QR>

#include <vector>

namespace toonface {

/// How distances between a vertex and a feature are measured.
enum class RbfDistance {
  geodesic,   ///< on the source surface (the paper's G-RBF), by the heat method
  euclidean,  ///< straight-line (the classic RBF, for comparison)
};

/// The radial function.
enum class RbfKernel {
  multiquadric,          ///< Hardy: sqrt(r^2 + s^2) (the paper)
  inverse_multiquadric,  ///< 1 / sqrt(r^2 + s^2): decays, so far from the features only the affine part acts
};

/// \brief Options of the RBF deformation.
struct RbfOptions {
  RbfDistance distance = RbfDistance::geodesic;
  /// Add an affine term (a 3x4 matrix solved with the weights) so that a rigid or scaled pose of the
  /// target is reproduced exactly and the RBF only models the non-linear rest.
  bool affine = true;
  /// Inverse multiquadrics by default: over heat-method distances on a coarse head with eye and mouth
  /// holes, Hardy's growing kernel makes the system ill-conditioned (condition ~5e5 on the jeeliz boy,
  /// thousands of triangle-inequality violations among the feature distances) and folds the back of the
  /// head; the decaying kernel leaves the far field to the affine term.
  RbfKernel kernel = RbfKernel::inverse_multiquadric;
  /// Heat time of the geodesic solver, in units of the squared mean edge length (see geodesic_heat.h).
  double heat_time_factor = 1.0;
};

/// \brief Maps a source mesh so that its m feature vertices land exactly on given target positions.
///
/// Represents: f(v) = v + sum_j w_j phi_j(d(v, p_j)) + A [v; 1], phi_j(r) = sqrt(r^2 + s_j^2), s_j the
/// distance from feature j to its nearest other feature (Hardy multiquadrics, paper Eq. 6-7). We
/// interpolate the displacement (target - source feature) rather than absolute positions, so that
/// away from the features the mesh keeps its shape instead of collapsing towards the RBF's mean.
/// Construction precomputes the n x m kernel matrix and factorizes the (m + 4) system; deform() then
/// costs one solve and one matrix product, so many target configurations are cheap.
/// Requires: distinct features, at least 4 of them (5 with the affine term) not all coplanar, all in
/// one connected component when geodesic (vertices of other components keep their positions).
/// Ensures: deform() maps each source feature exactly (to round-off) onto its target.
class RbfDeformation {
 public:
  /// \throw std::invalid_argument for bad features; std::runtime_error if the system is singular.
  RbfDeformation(const Points& positions, const Triangles& triangles, const std::vector<int>& features,
                 const RbfOptions& options = {});

  /// \brief The deformed positions of every source vertex for these target feature positions (m x 3).
  Points deform(const Points& target_features) const;

  /// \brief The kernel matrix: row v holds phi_j(d(v, p_j)) for each feature j (n x m).
  const Eigen::MatrixXd& kernel() const { return kernel_; }
  /// \brief Distances from every vertex to each feature (n x m), +inf where unreachable.
  const Eigen::MatrixXd& distances() const { return distances_; }
  const std::vector<int>& features() const { return features_; }

 private:
  Points positions_;
  std::vector<int> features_;
  RbfOptions options_;
  Eigen::MatrixXd distances_;
  Eigen::MatrixXd kernel_;
  Eigen::VectorXd scales_;
  Eigen::FullPivLU<Eigen::MatrixXd> system_;
  std::vector<char> reachable_;  // per vertex: finite distance to every feature
};

}  // namespace toonface
