#pragma once
/// \file geodesic_heat.h
/// \brief Geodesic distance by the heat method (Crane, Weischedel, Wardetzky 2013).

#include <avatar/mesh.h>

#include <Eigen/SparseCholesky>

#include <memory>
#include <vector>

namespace toonface {

/// \brief Answers geodesic-distance queries on one triangle mesh.
///
/// Represents: the two factorized systems of the heat method, (M - t L) for the heat flow and L for
/// the Poisson step, built once per mesh (geometry-central's HeatMethodDistanceSolver pattern).
/// Requires: a valid mesh; works with boundaries and several components. On meshes with a boundary the
/// heat flow is the average of the Neumann and Dirichlet solutions (Crane et al. Sec. 3.2.1), which keeps
/// level sets from bending to meet the boundary at right angles.
/// Ensures: compute_distance() is 0 at the sources, finite on every vertex connected to a source, and
/// +infinity on vertices of components that hold no source (unreachable), never NaN.
class HeatGeodesicSolver {
 public:
  /// \param t_factor the heat time is t_factor * h^2 with h the mean edge length (Crane et al.: 1).
  /// \throw std::invalid_argument for an invalid mesh, std::runtime_error if factorization fails.
  HeatGeodesicSolver(const Points& positions, const Triangles& triangles, double t_factor = 1.0);

  /// \brief Distance from the nearest of \p sources to every vertex.
  /// \throw std::invalid_argument if \p sources is empty or holds an out-of-range vertex.
  Eigen::VectorXd compute_distance(const std::vector<int>& sources) const;

  /// \brief One column per source: column j is the distance from sources[j] alone (one batched solve).
  Eigen::MatrixXd compute_distances(const std::vector<int>& sources) const;

  int vertex_count() const { return static_cast<int>(positions_.rows()); }

 private:
  Eigen::MatrixXd solve_columns(const std::vector<std::vector<int>>& source_sets) const;

  Points positions_;
  Triangles triangles_;
  std::vector<int> component_;                                         // component id per vertex
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> heat_;            // Neumann boundary
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> heat_dirichlet_;  // u = 0 on the boundary
  std::vector<char> boundary_;                                         // per vertex
  bool has_boundary_ = false;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> poisson_;
  Eigen::MatrixXd cot_;  // per triangle: cotangent of the angle at each corner (for the divergence)
};

}  // namespace toonface
