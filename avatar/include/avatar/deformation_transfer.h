#pragma once
/// \file deformation_transfer.h
/// \brief Deformation transfer (Sumner and Popovic 2004) between two meshes with the same triangles,
/// in its gradient-domain form: the comparison method of expression cloning.

#include <avatar/mesh.h>

#include <Eigen/SparseCholesky>

#include <memory>

namespace toonface {

/// \brief Transfers deformations of a source mesh onto a target mesh of the same connectivity.
///
/// Represents: per triangle, the source's deformation gradient Q_t = [e1' e2' n'] [e1 e2 n]^-1 (with
/// Sumner and Popovic's fourth vertex along the scaled normal); the target's deformed vertices x
/// minimise sum_t A_t |grad_t x - Q_t P_t|^2 (P_t the target triangle's tangent projector), which is
/// their least-squares problem with the fourth vertices eliminated: a Poisson system K x = b with the
/// target's cotangent matrix K, factorised once. Each connected part has a free translation; a small
/// mass-weighted pull towards a guess displacement (e.g. the scaled source displacement) fixes it.
/// Requires: source and target have the same vertex count and the triangles index both.
/// Ensures: an undeformed source (deformed == neutral) gives the guess's per-part mean translation
/// only, i.e. zero for a zero guess.
class DeformationTransfer {
 public:
  /// \param regularization weight of the pull towards the guess, relative to the mean diagonal of K.
  /// \throw std::invalid_argument if the sizes differ; std::runtime_error if the factorization fails.
  DeformationTransfer(const Points& source_neutral, const Points& target_neutral, const Triangles& triangles,
                      double regularization = 1e-4);

  /// \brief The target displacement (n x 3) for the source displaced by \p source_delta.
  /// \param guess a displacement the solution is weakly pulled to (n x 3), or empty for zero.
  /// \throw std::invalid_argument if the sizes differ.
  Points transfer(const Points& source_delta, const Points& guess = Points()) const;

 private:
  Points source_, target_;
  Triangles triangles_;
  std::vector<Eigen::Matrix3d> source_frames_inv_;  // per triangle [e1 e2 n]^-1 of the source
  std::vector<Eigen::Matrix3d> gradients_;          // per triangle: columns are grad phi_1..3 on the target
  std::vector<Eigen::Matrix3d> projectors_;         // per triangle tangent projector of the target
  Eigen::VectorXd areas_;                           // target triangle areas (0: skipped triangle)
  Eigen::VectorXd mass_;                            // lumped mass times the regularization weight
  std::shared_ptr<Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>>> solver_;
};

}  // namespace toonface
