#include <avatar/rbf_deformation.h>

#include <Eigen/LU>

#include <cmath>
#include <stdexcept>

namespace toonface {

RbfDeformation::RbfDeformation(const Points& positions, const Triangles& triangles,
                               const std::vector<int>& features, const RbfOptions& options)
    : positions_(positions), features_(features), options_(options) {
  const Eigen::Index n = positions.rows();
  const auto m = static_cast<Eigen::Index>(features.size());
  const int min_features = options.affine ? 5 : 1;
  if (m < min_features)
    throw std::invalid_argument("RBF deformation needs at least " + std::to_string(min_features) +
                                " feature points, got " + std::to_string(m));
  std::vector<char> seen(n, 0);
  for (int f : features) {
    if (f < 0 || f >= n)
      throw std::invalid_argument("RBF feature vertex " + std::to_string(f) + " out of range");
    if (seen[f]) throw std::invalid_argument("RBF feature vertex " + std::to_string(f) + " listed twice");
    seen[f] = 1;
  }

  if (options.distance == RbfDistance::geodesic) {
    HeatGeodesicSolver solver(positions, triangles, options.heat_time_factor);
    distances_ = solver.compute_distances(features);
  } else {
    distances_.resize(n, m);
    for (Eigen::Index j = 0; j < m; ++j)
      distances_.col(j) = (positions.rowwise() - positions.row(features[j])).rowwise().norm();
  }
  // Feature-to-feature distances, symmetrized (the heat method is not exactly symmetric).
  Eigen::MatrixXd dff(m, m);
  for (Eigen::Index i = 0; i < m; ++i)
    for (Eigen::Index j = 0; j < m; ++j) dff(i, j) = distances_(features[i], j);
  for (Eigen::Index i = 0; i < m; ++i)
    for (Eigen::Index j = 0; j < m; ++j)
      if (!std::isfinite(dff(i, j)))
        throw std::invalid_argument("RBF features " + std::to_string(features[i]) + " and " +
                                    std::to_string(features[j]) +
                                    " lie on different connected parts of the mesh");
  dff = 0.5 * (dff + dff.transpose()).eval();
  dff.diagonal().setZero();

  scales_.resize(m);
  for (Eigen::Index j = 0; j < m; ++j) {
    double s = std::numeric_limits<double>::infinity();
    for (Eigen::Index i = 0; i < m; ++i)
      if (i != j) s = std::min(s, dff(i, j));
    scales_[j] = std::isfinite(s) && s > 0 ? s : 1.0;
  }
  const bool inverse = options.kernel == RbfKernel::inverse_multiquadric;
  auto phi = [&](double r, Eigen::Index j) {
    const double q = std::sqrt(r * r + scales_[j] * scales_[j]);
    return inverse ? scales_[j] / q : q;
  };

  reachable_.assign(n, 1);
  kernel_.resize(n, m);
  for (Eigen::Index v = 0; v < n; ++v)
    for (Eigen::Index j = 0; j < m; ++j) {
      double d = distances_(v, j);
      if (!std::isfinite(d)) {
        reachable_[v] = 0;
        kernel_(v, j) = 0;
      } else {
        kernel_(v, j) = phi(d, j);
      }
    }

  // [Phi P; P^T 0] [w; a] = [D; 0] with P = [p_i^T 1].
  const Eigen::Index k = options.affine ? 4 : 0;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(m + k, m + k);
  for (Eigen::Index i = 0; i < m; ++i)
    for (Eigen::Index j = 0; j < m; ++j) A(i, j) = phi(dff(i, j), j);
  if (options.affine)
    for (Eigen::Index i = 0; i < m; ++i) {
      Eigen::RowVector4d p;
      p << positions.row(features[i]), 1.0;
      A.block(i, m, 1, 4) = p;
      A.block(m, i, 4, 1) = p.transpose();
    }
  // Feature rows of the kernel use the symmetrized distances of the system, so that the features are
  // interpolated exactly.
  for (Eigen::Index i = 0; i < m; ++i) kernel_.row(features[i]) = A.block(i, 0, 1, m);
  system_.compute(A);
  if (!system_.isInvertible())
    throw std::runtime_error("RBF system is singular (features coplanar or repeated?)");
}

Points RbfDeformation::deform(const Points& target_features) const {
  const auto m = static_cast<Eigen::Index>(features_.size());
  if (target_features.rows() != m)
    throw std::invalid_argument("RBF deformation: " + std::to_string(target_features.rows()) +
                                " target features for " + std::to_string(m) + " source features");
  const Eigen::Index k = options_.affine ? 4 : 0;
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(m + k, 3);
  for (Eigen::Index i = 0; i < m; ++i) rhs.row(i) = target_features.row(i) - positions_.row(features_[i]);
  const Eigen::MatrixXd coeff = system_.solve(rhs);
  Points out = positions_;
  Eigen::MatrixXd displacement = kernel_ * coeff.topRows(m);
  if (options_.affine) {
    Eigen::MatrixXd homogeneous(positions_.rows(), 4);
    homogeneous << positions_, Eigen::VectorXd::Ones(positions_.rows());
    displacement += homogeneous * coeff.bottomRows(4);
  }
  for (Eigen::Index v = 0; v < out.rows(); ++v)
    if (reachable_[v]) out.row(v) += displacement.row(v);
  return out;
}

}  // namespace toonface
