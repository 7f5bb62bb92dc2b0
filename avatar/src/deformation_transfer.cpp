#include <avatar/deformation_transfer.h>
#include <avatar/laplacian.h>

#include <Eigen/LU>

#include <stdexcept>
#include <string>
#include <vector>

namespace toonface {

namespace {

/// [e1 e2 n / sqrt|n|]: Sumner and Popovic's frame with the fourth vertex along the scaled normal.
Eigen::Matrix3d frame(const Points& p, const Triangles& t, Eigen::Index f) {
  const Eigen::Vector3d a = p.row(t(f, 0)), b = p.row(t(f, 1)), c = p.row(t(f, 2));
  const Eigen::Vector3d e1 = b - a, e2 = c - a, n = e1.cross(e2);
  Eigen::Matrix3d m;
  m.col(0) = e1;
  m.col(1) = e2;
  const double len = n.norm();
  m.col(2) = len > 0 ? Eigen::Vector3d(n / std::sqrt(len)) : Eigen::Vector3d::Zero();
  return m;
}

}  // namespace

DeformationTransfer::DeformationTransfer(const Points& source_neutral, const Points& target_neutral,
                                         const Triangles& triangles, double regularization)
    : source_(source_neutral), target_(target_neutral), triangles_(triangles) {
  if (source_.rows() != target_.rows())
    throw std::invalid_argument("deformation transfer: source has " + std::to_string(source_.rows()) +
                                " vertices, target " + std::to_string(target_.rows()));
  const Eigen::Index n = target_.rows(), m = triangles_.rows();
  if (n == 0 || m == 0) throw std::invalid_argument("deformation transfer: empty mesh");
  if (triangles_.minCoeff() < 0 || triangles_.maxCoeff() >= n)
    throw std::invalid_argument("deformation transfer: triangle index out of range");
  areas_ = triangle_areas(target_, triangles_);
  const double mean_area = areas_.mean();
  source_frames_inv_.resize(m);
  gradients_.resize(m);
  projectors_.resize(m);
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(9 * m + n);
  for (Eigen::Index f = 0; f < m; ++f) {
    const Eigen::Matrix3d s = frame(source_, triangles_, f);
    // Degenerate triangles (on either mesh) carry no gradient: leave them out of the energy.
    if (areas_[f] <= 1e-12 * mean_area || std::abs(s.determinant()) < 1e-300) {
      areas_[f] = 0;
      continue;
    }
    source_frames_inv_[f] = s.inverse();
    const Eigen::Vector3d w[3] = {target_.row(triangles_(f, 0)), target_.row(triangles_(f, 1)),
                                  target_.row(triangles_(f, 2))};
    const Eigen::Vector3d normal = (w[1] - w[0]).cross(w[2] - w[0]).normalized();
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3d opposite = w[(i + 2) % 3] - w[(i + 1) % 3];
      gradients_[f].col(i) = normal.cross(opposite) / (2.0 * areas_[f]);
    }
    projectors_[f] = Eigen::Matrix3d::Identity() - normal * normal.transpose();
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        entries.emplace_back(triangles_(f, i), triangles_(f, j),
                             areas_[f] * gradients_[f].col(i).dot(gradients_[f].col(j)));
  }
  Eigen::SparseMatrix<double> K(n, n);
  K.setFromTriplets(entries.begin(), entries.end());
  double mean_diagonal = K.diagonal().mean();
  if (!(mean_diagonal > 0)) mean_diagonal = 1.0;
  mass_ = lumped_mass(target_, triangles_);
  const double mean_mass = mass_.mean() > 0 ? mass_.mean() : 1.0;
  // Vertices on no triangle get the mean mass so the system stays definite.
  for (Eigen::Index v = 0; v < n; ++v)
    if (!(mass_[v] > 0)) mass_[v] = mean_mass;
  mass_ *= regularization * mean_diagonal / mean_mass;
  for (Eigen::Index v = 0; v < n; ++v) K.coeffRef(v, v) += mass_[v];
  solver_ = std::make_shared<Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>>>(K);
  if (solver_->info() != Eigen::Success)
    throw std::runtime_error("deformation transfer: the Poisson system could not be factorized");
}

Points DeformationTransfer::transfer(const Points& source_delta, const Points& guess) const {
  const Eigen::Index n = target_.rows();
  if (source_delta.rows() != n)
    throw std::invalid_argument("deformation transfer: displacement has " +
                                std::to_string(source_delta.rows()) + " rows, the mesh has " +
                                std::to_string(n) + " vertices");
  if (guess.rows() != 0 && guess.rows() != n)
    throw std::invalid_argument("deformation transfer: guess has " + std::to_string(guess.rows()) +
                                " rows, the mesh has " + std::to_string(n) + " vertices");
  const Points deformed = source_ + source_delta;
  // Solve for the displacement d = x - target: grad(target) = P, so grad d should be (Q - I) P.
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n, 3);
  for (Eigen::Index f = 0; f < triangles_.rows(); ++f) {
    if (areas_[f] == 0) continue;
    const Eigen::Matrix3d Q = frame(deformed, triangles_, f) * source_frames_inv_[f];
    const Eigen::Matrix3d B = (Q - Eigen::Matrix3d::Identity()) * projectors_[f];
    for (int i = 0; i < 3; ++i)
      rhs.row(triangles_(f, i)) += areas_[f] * (B * gradients_[f].col(i)).transpose();
  }
  if (guess.rows() == n) rhs += mass_.asDiagonal() * Eigen::MatrixXd(guess);
  const Eigen::MatrixXd d = solver_->solve(rhs);
  if (solver_->info() != Eigen::Success || !d.allFinite())
    throw std::runtime_error("deformation transfer: solve failed");
  return Points(d);
}

}  // namespace toonface
