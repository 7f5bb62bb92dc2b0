#pragma once
/// \file laplacian.h
/// \brief Discrete Laplace-Beltrami pieces shared by geodesics and mesh optimization.

#include <avatar/mesh.h>

#include <Eigen/SparseCore>

namespace toonface {

/// \brief The cotangent Laplacian L (symmetric, negative semi-definite, rows sum to 0).
/// Cotangents are clamped to [-1e3, 1e3] so that near-degenerate triangles cannot blow it up.
Eigen::SparseMatrix<double> cotan_laplacian(const Points& positions, const Triangles& triangles);

/// \brief The lumped (barycentric) mass matrix as a vector: a third of the incident triangle areas.
Eigen::VectorXd lumped_mass(const Points& positions, const Triangles& triangles);

/// \brief The uniform graph Laplacian (L_ii = -degree, L_ij = 1 for each edge ij).
Eigen::SparseMatrix<double> uniform_laplacian(int vertex_count, const Triangles& triangles);

/// \brief The mean edge length.
double mean_edge_length(const Points& positions, const Triangles& triangles);

}  // namespace toonface
