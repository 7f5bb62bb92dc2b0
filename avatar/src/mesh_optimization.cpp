#include <avatar/aabb_tree.h>
#include <avatar/laplacian.h>
#include <avatar/mesh_optimization.h>

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <stdexcept>

namespace toonface {

namespace {

struct Sample {
  Eigen::Vector3d point;
  Eigen::Vector3d normal;
  double weight;
};

// The target's vertices plus area-weighted random points on its triangles.
std::vector<Sample> sample_target(const Mesh& target, double extra_per_vertex, unsigned seed) {
  const Points normals = vertex_normals(target.positions, target.triangles);
  const Eigen::VectorXd mass = lumped_mass(target.positions, target.triangles);
  std::vector<Sample> samples;
  double total = mass.sum();
  const Eigen::VectorXd areas = triangle_areas(target.positions, target.triangles);
  const auto extra = static_cast<long>(extra_per_vertex * target.vertex_count());
  const double vertex_share = extra > 0 ? 0.5 : 1.0;  // half the weight on vertices, half on random points
  for (int v = 0; v < target.vertex_count(); ++v)
    if (mass[v] > 0)
      samples.push_back({target.positions.row(v), normals.row(v), vertex_share * mass[v] / total});
  if (extra > 0) {
    std::mt19937 rng(seed);
    std::discrete_distribution<int> pick(areas.data(), areas.data() + areas.size());
    std::uniform_real_distribution<double> uni(0, 1);
    for (long s = 0; s < extra; ++s) {
      int t = pick(rng);
      double r1 = std::sqrt(uni(rng)), r2 = uni(rng);
      Eigen::Vector3d a = target.positions.row(target.triangles(t, 0)),
                      b = target.positions.row(target.triangles(t, 1)),
                      c = target.positions.row(target.triangles(t, 2));
      Eigen::Vector3d n = (b - a).cross(c - a).normalized();
      samples.push_back(
          {(1 - r1) * a + r1 * (1 - r2) * b + r1 * r2 * c, n, 0.5 / static_cast<double>(extra)});
    }
  }
  return samples;
}

}  // namespace

std::vector<OptimizationStep> optimize_mesh(Points& X, const Triangles& triangles,
                                            const std::vector<int>& features, const Points& target_features,
                                            const Mesh& target, const OptimizationOptions& opt) {
  const auto n = static_cast<int>(X.rows());
  if (static_cast<Eigen::Index>(features.size()) != target_features.rows())
    throw std::invalid_argument("mesh optimization: feature counts differ");
  const double diag = bounding_box(target.positions).diagonal();
  const double max_dist = opt.max_distance * diag;
  const double cos_max = std::cos(opt.max_normal_angle_deg * M_PI / 180.0);

  const AabbTree target_tree(target.positions, target.triangles);
  const std::vector<unsigned char> target_boundary = boundary_edge_flags(target.triangles);
  const std::vector<unsigned char> source_boundary = boundary_edge_flags(triangles);
  const std::vector<Sample> samples = sample_target(target, opt.extra_samples_per_vertex, opt.seed);
  const Points target_normals_tri = [&] {
    Points nt(target.triangle_count(), 3);
    for (int t = 0; t < target.triangle_count(); ++t) {
      Eigen::Vector3d a = target.positions.row(target.triangles(t, 0)),
                      b = target.positions.row(target.triangles(t, 1)),
                      c = target.positions.row(target.triangles(t, 2));
      nt.row(t) = (b - a).cross(c - a).normalized().transpose();
    }
    return nt;
  }();

  const Points X0 = X;
  const Eigen::SparseMatrix<double> L = uniform_laplacian(n, triangles);
  const Eigen::SparseMatrix<double> Lt = L.transpose();
  const Eigen::SparseMatrix<double> S = (Lt * L) / static_cast<double>(n);
  const Eigen::MatrixXd SX0 = S * X0;
  auto normal_of = [&](const Points& P, Eigen::Index t) {
    const Eigen::Vector3d a = P.row(triangles(t, 0)), b = P.row(triangles(t, 1)), c = P.row(triangles(t, 2));
    return Eigen::Vector3d((b - a).cross(c - a));
  };
  auto flipped = [&](const Points& P) {
    std::vector<Eigen::Index> out;
    for (Eigen::Index t = 0; t < triangles.rows(); ++t)
      if (normal_of(P, t).dot(normal_of(X0, t)) < 0) out.push_back(t);
    return out;
  };
  const double feature_w = features.empty() ? 0.0 : opt.gamma / static_cast<double>(features.size());

  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver;
  bool analyzed = false;
  std::vector<OptimizationStep> steps;
  double beta = opt.beta_start;

  for (int it = 0; it < opt.max_iterations; ++it) {
    OptimizationStep step;
    step.beta = beta;
    const Eigen::VectorXd mass = lumped_mass(X, triangles);
    const double mass_total = mass.sum();
    const Points normals = vertex_normals(X, triangles);

    // Source -> target: each vertex to its closest target point.
    std::vector<Eigen::Triplet<double>> trip;
    Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n, 3);
    Eigen::VectorXd diag_w = Eigen::VectorXd::Zero(n);
    double e_dist = 0;
    for (int v = 0; v < n; ++v) {
      if (mass[v] <= 0) continue;
      const Eigen::Vector3d x = X.row(v);
      SurfacePoint c = target_tree.closest_point(x, max_dist);
      // A vertex whose closest target point is on the target's boundary overhangs it (the target was
      // cut there, e.g. at the neck): pulling it would fold the mesh onto the cut.
      if (!c.found() || Eigen::Vector3d(normals.row(v)).dot(target_normals_tri.row(c.triangle)) < cos_max ||
          on_boundary(c, target_boundary)) {
        ++step.dropped;
        continue;
      }
      const double w = mass[v] / mass_total;
      diag_w[v] += w;
      rhs.row(v) += w * c.point.transpose();
      e_dist += w * (x - c.point).squaredNorm();
    }
    // Target -> source: each target sample to its closest point on the current mesh.
    const AabbTree source_tree(X, triangles);
    for (const Sample& s : samples) {
      SurfacePoint c = source_tree.closest_point(s.point, max_dist);
      if (!c.found() || on_boundary(c, source_boundary)) {
        ++step.dropped;
        continue;
      }
      const int t0 = triangles(c.triangle, 0), t1 = triangles(c.triangle, 1), t2 = triangles(c.triangle, 2);
      Eigen::Vector3d face_n = (Eigen::Vector3d(X.row(t1)) - Eigen::Vector3d(X.row(t0)))
                                   .cross(Eigen::Vector3d(X.row(t2)) - Eigen::Vector3d(X.row(t0)));
      if (face_n.norm() == 0 || face_n.normalized().dot(s.normal) < cos_max) {
        ++step.dropped;
        continue;
      }
      const double w = opt.target_weight * s.weight;
      const int ids[3] = {t0, t1, t2};
      for (int a = 0; a < 3; ++a) {
        rhs.row(ids[a]) += w * c.barycentric[a] * s.point.transpose();
        for (int b = 0; b < 3; ++b)
          trip.emplace_back(ids[a], ids[b], w * c.barycentric[a] * c.barycentric[b]);
      }
      e_dist += w * (s.point - c.point).squaredNorm();
    }
    double e_feat = 0;
    for (size_t f = 0; f < features.size(); ++f) {
      diag_w[features[f]] += feature_w;
      rhs.row(features[f]) += feature_w * target_features.row(static_cast<Eigen::Index>(f));
      e_feat += (X.row(features[f]) - target_features.row(static_cast<Eigen::Index>(f))).squaredNorm();
    }
    for (int v = 0; v < n; ++v) trip.emplace_back(v, v, diag_w[v] + 1e-12);
    Eigen::SparseMatrix<double> data(n, n);
    data.setFromTriplets(trip.begin(), trip.end());

    const Eigen::SparseMatrix<double> A = data + beta * S;
    const Eigen::MatrixXd b = rhs + beta * SX0;
    // The sparsity of A is that of LtL (the barycentric blocks couple vertices of one triangle, a subset
    // of LtL's 2-rings), so the symbolic analysis is done once.
    Points Xnew(n, 3);
    if (n > opt.conjugate_gradient_above) {
      // Warm-started from X, conjugate gradients lower the (convex, quadratic) energy from the first
      // iteration on, so an inexact solve still never raises it; a few dozen products replace a
      // factorization, which dominates on large sources (the ICT head as a cloning source).
      Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper> cg(A);
      cg.setTolerance(opt.cg_tolerance);
      cg.setMaxIterations(opt.cg_max_iterations);
      for (int k = 0; k < 3; ++k) {
        const Eigen::VectorXd x0 = X.col(k);
        Xnew.col(k) = cg.solveWithGuess(b.col(k), x0);
      }
    } else {
      if (!analyzed) {
        solver.analyzePattern(A);
        analyzed = true;
      }
      solver.factorize(A);
      if (solver.info() != Eigen::Success)
        throw std::runtime_error("mesh optimization: factorization failed");
      Xnew = solver.solve(b);
    }
    step.flipped = static_cast<int>(flipped(Xnew).size());
    const double e_smooth = (L * (X - X0)).squaredNorm() / n;
    step.energy_before = e_dist + beta * e_smooth + feature_w * e_feat;

    // Energy after the solve with the same correspondences and weights: E is quadratic, evaluate via
    // the system. E(X) = sum_cols (x^T A x - 2 b^T x) + const; the constant is the same before and after.
    auto quad = [&](const Points& P) {
      double e = 0;
      for (int k = 0; k < 3; ++k) {
        Eigen::VectorXd x = P.col(k);
        e += x.dot(A * x) - 2 * b.col(k).dot(x);
      }
      return e;
    };
    step.energy_after = step.energy_before + quad(Xnew) - quad(X);
    step.max_move = (Xnew - X).rowwise().norm().maxCoeff() / diag;
    X = Xnew;
    steps.push_back(step);
    if (it + 1 >= opt.min_iterations && step.max_move < opt.tolerance && beta <= opt.beta_end) break;
    beta = std::max(opt.beta_end, beta * opt.beta_decay);
  }
  return steps;
}

}  // namespace toonface
