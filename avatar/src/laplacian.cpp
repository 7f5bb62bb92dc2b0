#include <avatar/laplacian.h>

#include <algorithm>

namespace toonface {

namespace {
double clamped_cot(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  double s = a.cross(b).norm();
  double c = a.dot(b);
  if (s < 1e-300) return c >= 0 ? 1e3 : -1e3;
  return std::clamp(c / s, -1e3, 1e3);
}
}  // namespace

Eigen::SparseMatrix<double> cotan_laplacian(const Points& positions, const Triangles& triangles) {
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(static_cast<size_t>(triangles.rows()) * 12);
  for (Eigen::Index t = 0; t < triangles.rows(); ++t) {
    for (int k = 0; k < 3; ++k) {
      int i = triangles(t, k), j = triangles(t, (k + 1) % 3), o = triangles(t, (k + 2) % 3);
      Eigen::Vector3d po = positions.row(o);
      double w =
          0.5 * clamped_cot(Eigen::Vector3d(positions.row(i)) - po, Eigen::Vector3d(positions.row(j)) - po);
      trip.emplace_back(i, j, w);
      trip.emplace_back(j, i, w);
      trip.emplace_back(i, i, -w);
      trip.emplace_back(j, j, -w);
    }
  }
  Eigen::SparseMatrix<double> L(positions.rows(), positions.rows());
  L.setFromTriplets(trip.begin(), trip.end());
  return L;
}

Eigen::VectorXd lumped_mass(const Points& positions, const Triangles& triangles) {
  Eigen::VectorXd mass = Eigen::VectorXd::Zero(positions.rows());
  Eigen::VectorXd areas = triangle_areas(positions, triangles);
  for (Eigen::Index t = 0; t < triangles.rows(); ++t)
    for (int k = 0; k < 3; ++k) mass[triangles(t, k)] += areas[t] / 3.0;
  return mass;
}

Eigen::SparseMatrix<double> uniform_laplacian(int vertex_count, const Triangles& triangles) {
  std::vector<Eigen::Triplet<double>> trip;
  for (Eigen::Index t = 0; t < triangles.rows(); ++t)
    for (int k = 0; k < 3; ++k) {
      int i = triangles(t, k), j = triangles(t, (k + 1) % 3);
      trip.emplace_back(i, j, 1.0);
      trip.emplace_back(j, i, 1.0);
    }
  Eigen::SparseMatrix<double> A(vertex_count, vertex_count);
  A.setFromTriplets(trip.begin(), trip.end());
  // Interior edges were added twice (once per triangle): keep adjacency as 0/1.
  for (int c = 0; c < A.outerSize(); ++c)
    for (Eigen::SparseMatrix<double>::InnerIterator it(A, c); it; ++it) it.valueRef() = 1.0;
  Eigen::VectorXd degree = A * Eigen::VectorXd::Ones(vertex_count);
  Eigen::SparseMatrix<double> D(vertex_count, vertex_count);
  D.setIdentity();
  for (int i = 0; i < vertex_count; ++i) D.coeffRef(i, i) = degree[i];
  return A - D;
}

double mean_edge_length(const Points& positions, const Triangles& triangles) {
  double sum = 0;
  for (Eigen::Index t = 0; t < triangles.rows(); ++t)
    for (int k = 0; k < 3; ++k)
      sum += (positions.row(triangles(t, k)) - positions.row(triangles(t, (k + 1) % 3))).norm();
  return triangles.rows() ? sum / (3.0 * static_cast<double>(triangles.rows())) : 0.0;
}

}  // namespace toonface
