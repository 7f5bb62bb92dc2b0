#include <avatar/geodesic_heat.h>
#include <avatar/laplacian.h>

#include <algorithm>
#include <limits>
#include <map>
#include <stdexcept>

namespace toonface {

namespace {
// Vertices on an edge that only one triangle uses.
std::vector<char> boundary_vertices(Eigen::Index n, const Triangles& triangles) {
  std::map<std::pair<int, int>, int> edge_use;
  for (Eigen::Index f = 0; f < triangles.rows(); ++f)
    for (int k = 0; k < 3; ++k) ++edge_use[std::minmax(triangles(f, k), triangles(f, (k + 1) % 3))];
  std::vector<char> boundary(n, 0);
  for (const auto& [e, count] : edge_use)
    if (count == 1) boundary[e.first] = boundary[e.second] = 1;
  return boundary;
}
}  // namespace

HeatGeodesicSolver::HeatGeodesicSolver(const Points& positions, const Triangles& triangles, double t_factor)
    : positions_(positions), triangles_(triangles) {
  Mesh mesh;
  mesh.positions = positions;
  mesh.triangles = triangles;
  validate(mesh, "geodesic mesh");
  const Eigen::Index n = positions.rows();
  component_ = connected_components(mesh);

  Eigen::SparseMatrix<double> L = cotan_laplacian(positions, triangles);
  Eigen::VectorXd mass = lumped_mass(positions, triangles);
  const double h = mean_edge_length(positions, triangles);
  const double t = t_factor * h * h;
  // Isolated vertices or zero-area fans would make the mass matrix singular: give them a tiny mass.
  const double min_mass = 1e-12 * h * h;
  Eigen::SparseMatrix<double> M(n, n);
  M.reserve(Eigen::VectorXi::Constant(n, 1));
  for (Eigen::Index i = 0; i < n; ++i) M.insert(i, i) = std::max(mass[i], min_mass);

  const Eigen::SparseMatrix<double> A = M - t * L;
  heat_.compute(A);
  if (heat_.info() != Eigen::Success)
    throw std::runtime_error("heat method: factorizing the heat flow failed");

  boundary_ = boundary_vertices(n, triangles);
  has_boundary_ = std::find(boundary_.begin(), boundary_.end(), 1) != boundary_.end();
  if (has_boundary_) {
    // Dirichlet: boundary rows and columns replaced by the identity (u = rhs = 0 there).
    std::vector<Eigen::Triplet<double>> trip;
    for (int c = 0; c < A.outerSize(); ++c)
      for (Eigen::SparseMatrix<double>::InnerIterator it(A, c); it; ++it)
        if (!boundary_[it.row()] && !boundary_[it.col()]) trip.emplace_back(it.row(), it.col(), it.value());
    for (Eigen::Index i = 0; i < n; ++i)
      if (boundary_[i]) trip.emplace_back(i, i, 1.0);
    Eigen::SparseMatrix<double> D(n, n);
    D.setFromTriplets(trip.begin(), trip.end());
    heat_dirichlet_.compute(D);
    if (heat_dirichlet_.info() != Eigen::Success)
      throw std::runtime_error("heat method: factorizing the Dirichlet heat flow failed");
  }
  // -L is singular (constants per component): a small mass shift makes it definite without moving
  // the solution measurably; each component's offset is fixed afterwards at its sources.
  poisson_.compute(-L + 1e-10 * M);
  if (poisson_.info() != Eigen::Success)
    throw std::runtime_error("heat method: factorizing the Poisson system failed");

  cot_.resize(triangles.rows(), 3);
  for (Eigen::Index f = 0; f < triangles.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d p = positions.row(triangles(f, k));
      Eigen::Vector3d a = Eigen::Vector3d(positions.row(triangles(f, (k + 1) % 3))) - p;
      Eigen::Vector3d b = Eigen::Vector3d(positions.row(triangles(f, (k + 2) % 3))) - p;
      double s = a.cross(b).norm();
      cot_(f, k) = s > 1e-300 ? std::clamp(a.dot(b) / s, -1e3, 1e3) : 0.0;
    }
}

Eigen::VectorXd HeatGeodesicSolver::compute_distance(const std::vector<int>& sources) const {
  return solve_columns({sources}).col(0);
}

Eigen::MatrixXd HeatGeodesicSolver::compute_distances(const std::vector<int>& sources) const {
  std::vector<std::vector<int>> sets;
  sets.reserve(sources.size());
  for (int s : sources) sets.push_back({s});
  return solve_columns(sets);
}

Eigen::MatrixXd HeatGeodesicSolver::solve_columns(const std::vector<std::vector<int>>& source_sets) const {
  const Eigen::Index n = positions_.rows();
  const auto cols = static_cast<Eigen::Index>(source_sets.size());
  Eigen::MatrixXd delta = Eigen::MatrixXd::Zero(n, cols);
  for (Eigen::Index c = 0; c < cols; ++c) {
    if (source_sets[c].empty()) throw std::invalid_argument("geodesic distance: no source vertex given");
    for (int s : source_sets[c]) {
      if (s < 0 || s >= n)
        throw std::invalid_argument("geodesic distance: source vertex " + std::to_string(s) +
                                    " out of range");
      delta(s, c) = 1.0;
    }
  }
  Eigen::MatrixXd u = heat_.solve(delta);
  if (has_boundary_) {
    // Average with the Dirichlet solution, except for columns with a source on the boundary (there
    // the Dirichlet condition would erase the source itself; Neumann alone is right for them).
    Eigen::MatrixXd interior = delta;
    for (Eigen::Index v = 0; v < n; ++v)
      if (boundary_[v]) interior.row(v).setZero();
    Eigen::MatrixXd ud = heat_dirichlet_.solve(interior);
    for (Eigen::Index c = 0; c < cols; ++c) {
      bool on_boundary = false;
      for (int s : source_sets[c]) on_boundary = on_boundary || boundary_[s];
      if (!on_boundary) u.col(c) = 0.5 * (u.col(c) + ud.col(c));
    }
  }

  // Per triangle: X = -grad u / |grad u|, accumulated into the integrated divergence per vertex.
  Eigen::MatrixXd div = Eigen::MatrixXd::Zero(n, cols);
  for (Eigen::Index f = 0; f < triangles_.rows(); ++f) {
    const int i0 = triangles_(f, 0), i1 = triangles_(f, 1), i2 = triangles_(f, 2);
    const Eigen::Vector3d p0 = positions_.row(i0), p1 = positions_.row(i1), p2 = positions_.row(i2);
    Eigen::Vector3d nrm = (p1 - p0).cross(p2 - p0);
    const double area2 = nrm.norm();
    if (area2 < 1e-300) continue;
    nrm /= area2;
    // Edge vectors opposite each corner, rotated in-plane: grad u = sum u_i (N x e_i) / (2A).
    const Eigen::Vector3d e0 = p2 - p1, e1 = p0 - p2, e2 = p1 - p0;
    const Eigen::Vector3d g0 = nrm.cross(e0), g1 = nrm.cross(e1), g2 = nrm.cross(e2);
    for (Eigen::Index c = 0; c < cols; ++c) {
      Eigen::Vector3d grad = (u(i0, c) * g0 + u(i1, c) * g1 + u(i2, c) * g2) / area2;
      double len = grad.norm();
      if (len < 1e-300) continue;
      Eigen::Vector3d X = -grad / len;
      // div at corner k: 1/2 (cot_a (e1 . X) + cot_b (e2 . X)), e1/e2 the edges leaving corner k.
      const Eigen::Vector3d ps[3] = {p0, p1, p2};
      const int ids[3] = {i0, i1, i2};
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d& p = ps[k];
        const Eigen::Vector3d& a = ps[(k + 1) % 3];
        const Eigen::Vector3d& b = ps[(k + 2) % 3];
        div(ids[k], c) +=
            0.5 * (cot_(f, (k + 2) % 3) * (a - p).dot(X) + cot_(f, (k + 1) % 3) * (b - p).dot(X));
      }
    }
  }
  // L phi = div  ->  (-L) phi = -div
  Eigen::MatrixXd phi = poisson_.solve(-div);

  // Fix each component's constant: the distance is 0 at the sources in it; +inf where it has none.
  const int ncomp = component_.empty() ? 0 : *std::max_element(component_.begin(), component_.end()) + 1;
  const double inf = std::numeric_limits<double>::infinity();
  for (Eigen::Index c = 0; c < cols; ++c) {
    std::vector<double> offset(ncomp, inf);
    for (int s : source_sets[c]) offset[component_[s]] = std::min(offset[component_[s]], phi(s, c));
    for (Eigen::Index v = 0; v < n; ++v) {
      double o = offset[component_[v]];
      phi(v, c) = std::isinf(o) ? inf : std::max(0.0, phi(v, c) - o);
    }
  }
  return phi;
}

}  // namespace toonface
