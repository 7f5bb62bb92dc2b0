#include <avatar/aabb_tree.h>
#include <avatar/laplacian.h>
#include <avatar/untangle.h>

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <unordered_map>

namespace toonface {

namespace {

Eigen::Vector3d triangle_normal(const Points& X, const Triangles& T, Eigen::Index t) {
  const Eigen::Vector3d a = X.row(T(t, 0)), b = X.row(T(t, 1)), c = X.row(T(t, 2));
  return (b - a).cross(c - a);
}

// A point of the target with the area it stands for: the target-to-mesh term.
struct TargetSample {
  Eigen::Vector3d point, normal;
  double area;
};

// Target vertices (half their lumped area) and triangle centroids (half the triangle area).
std::vector<TargetSample> sample_target(const Mesh& target, const Points& face_normals) {
  std::vector<TargetSample> samples;
  const Eigen::VectorXd mass = lumped_mass(target.positions, target.triangles);
  const Points normals = vertex_normals(target.positions, target.triangles);
  for (int v = 0; v < target.vertex_count(); ++v)
    if (mass[v] > 0) samples.push_back({target.positions.row(v), normals.row(v), 0.5 * mass[v]});
  const Eigen::VectorXd areas = triangle_areas(target.positions, target.triangles);
  for (int t = 0; t < target.triangle_count(); ++t) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) c += Eigen::Vector3d(target.positions.row(target.triangles(t, k)));
    if (areas[t] > 0) samples.push_back({c / 3.0, face_normals.row(t), 0.5 * areas[t]});
  }
  return samples;
}

// Samples hashed on a uniform grid, to find those near a region quickly.
class SampleGrid {
 public:
  SampleGrid(const std::vector<TargetSample>& samples, double cell) : cell_(cell) {
    for (size_t i = 0; i < samples.size(); ++i) cells_[key(samples[i].point)].push_back(static_cast<int>(i));
  }
  // Appends (once, by stamp) the samples in the 27 cells around p.
  void gather(const Eigen::Vector3d& p, std::vector<int>& stamp, int round, std::vector<int>& out) const {
    const Eigen::Vector3i c = (p / cell_).array().floor().cast<int>();
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          auto it = cells_.find(cell_key(c + Eigen::Vector3i(dx, dy, dz)));
          if (it == cells_.end()) continue;
          for (int s : it->second)
            if (stamp[s] != round) {
              stamp[s] = round;
              out.push_back(s);
            }
        }
  }

 private:
  long long key(const Eigen::Vector3d& p) const {
    return cell_key(Eigen::Vector3i((p / cell_).array().floor().cast<int>()));
  }
  static long long cell_key(const Eigen::Vector3i& c) {
    return (static_cast<long long>(c.x()) * 73856093LL) ^ (static_cast<long long>(c.y()) * 19349663LL) ^
           (static_cast<long long>(c.z()) * 83492791LL);
  }
  double cell_;
  std::unordered_map<long long, std::vector<int>> cells_;
};

// Turned triangles in patches (sharing vertices) whose area is over max_fraction of the mesh's: whole
// sheets turned over to cover the target (an animal's shoulder plate wrapped onto a human chest), not
// local folds. Moving them would give up the fit they carry, so they are left alone.
std::vector<char> turned_sheets(const Points& X, const Triangles& T, const std::vector<int>& turned,
                                double max_fraction, int* count) {
  const Eigen::VectorXd area = triangle_areas(X, T);
  const double limit = max_fraction * area.sum();
  std::vector<std::vector<int>> at_vertex(static_cast<size_t>(X.rows()));
  for (int t : turned)
    for (int a = 0; a < 3; ++a) at_vertex[T(t, a)].push_back(t);
  std::vector<int> patch(static_cast<size_t>(T.rows()), -1);
  std::vector<char> sheet(static_cast<size_t>(T.rows()), 0);
  *count = 0;
  for (int seed : turned) {
    if (patch[seed] >= 0) continue;
    std::vector<int> members, stack{seed};
    patch[seed] = seed;
    double patch_area = 0;
    while (!stack.empty()) {
      const int t = stack.back();
      stack.pop_back();
      members.push_back(t);
      patch_area += area[t];
      for (int a = 0; a < 3; ++a)
        for (int u : at_vertex[T(t, a)])
          if (patch[u] < 0) {
            patch[u] = seed;
            stack.push_back(u);
          }
    }
    if (patch_area > limit) {
      ++*count;
      for (int t : members) sheet[t] = 1;
    }
  }
  return sheet;
}

}  // namespace

std::vector<int> turned_triangles(const Points& reference, const Points& positions,
                                  const Triangles& triangles) {
  std::vector<int> out;
  for (Eigen::Index t = 0; t < triangles.rows(); ++t)
    if (triangle_normal(reference, triangles, t).dot(triangle_normal(positions, triangles, t)) < 0)
      out.push_back(static_cast<int>(t));
  return out;
}

UntangleReport untangle_mesh(Points& X, const Points& reference, const Triangles& T,
                             const std::vector<int>& fixed, const Mesh& target, const UntangleOptions& opt) {
  UntangleReport report;
  if (reference.rows() != X.rows())
    throw std::invalid_argument("untangle: reference and positions differ in size");
  std::vector<int> turned = turned_triangles(reference, X, T);
  report.flipped_before = report.flipped_after = static_cast<int>(turned.size());
  if (turned.empty() || !opt.enabled || target.triangle_count() == 0) return report;

  const auto n = static_cast<int>(X.rows());
  const std::vector<char> sheet = turned_sheets(X, T, turned, opt.max_sheet_area, &report.sheets_left);
  std::vector<char> is_fixed(n, 0);
  for (int f : fixed) is_fixed[f] = 1;
  for (int t : turned)
    if (sheet[t])
      for (int a = 0; a < 3; ++a) is_fixed[T(t, a)] = 1;
  // What is left to untangle: the turned triangles outside the sheets.
  auto local_folds = [&](const std::vector<int>& all) {
    std::vector<int> out;
    for (int t : all)
      if (!sheet[t]) out.push_back(t);
    return out;
  };
  std::vector<int> folds = local_folds(turned);
  if (folds.empty()) return report;
  std::vector<std::vector<int>> neighbours(n), star(n);
  for (Eigen::Index t = 0; t < T.rows(); ++t)
    for (int a = 0; a < 3; ++a) {
      star[T(t, a)].push_back(static_cast<int>(t));
      neighbours[T(t, a)].push_back(T(t, (a + 1) % 3));
      neighbours[T(t, a)].push_back(T(t, (a + 2) % 3));
    }
  for (auto& v : neighbours) {
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
  }

  const AabbTree target_tree(target.positions, target.triangles);
  const std::vector<unsigned char> target_boundary = boundary_edge_flags(target.triangles);
  const std::vector<unsigned char> mesh_boundary = boundary_edge_flags(T);
  Points target_normals(target.triangle_count(), 3);
  for (int t = 0; t < target.triangle_count(); ++t)
    target_normals.row(t) = triangle_normal(target.positions, target.triangles, t).normalized().transpose();
  const std::vector<TargetSample> samples = sample_target(target, target_normals);
  const double l = mean_edge_length(X, T);
  const SampleGrid grid(samples, l);
  std::vector<int> stamp(samples.size(), -1);
  std::vector<Eigen::Vector3d> ref_normal(static_cast<size_t>(T.rows()));
  for (Eigen::Index t = 0; t < T.rows(); ++t) {
    const Eigen::Vector3d nt = triangle_normal(reference, T, t);
    // A degenerate reference triangle has no orientation to keep: zero gives it no orientation term.
    ref_normal[t] = nt.norm() > 0 ? Eigen::Vector3d(nt / nt.norm()) : Eigen::Vector3d::Zero();
  }
  const double cos_max = std::cos(opt.max_normal_angle_deg * M_PI / 180.0);
  const double min_area = opt.min_area * l;  // s_t is an area over 2l, so this asks for ~ min_area l^2
  std::vector<char> moved(n, 0);

  int rings = opt.rings, stall = 0, escalations = 0;
  double fold_weight = opt.fold_weight;
  size_t best = folds.size();
  for (int round = 0; round < opt.max_rounds && !folds.empty(); ++round) {
    report.rounds = round + 1;
    if (round == opt.coverage_rounds) {
      // Without the coverage term, start small again: only the last folds' neighbourhoods move.
      rings = opt.rings;
      fold_weight = opt.fold_weight;
      stall = 0;
    }
    const double coverage = round < opt.coverage_rounds ? opt.target_weight : 0.0;
    std::vector<char> in(n, 0);
    for (int t : folds)
      for (int a = 0; a < 3; ++a) in[T(t, a)] = 1;
    for (int g = 0; g < rings; ++g) {
      const std::vector<char> ring = in;
      for (int v = 0; v < n; ++v)
        if (ring[v])
          for (int w : neighbours[v]) in[w] = 1;
    }
    std::vector<int> region;
    for (int v = 0; v < n; ++v)
      if (in[v] && !is_fixed[v] && !neighbours[v].empty()) region.push_back(v);
    for (int v : region) moved[v] = 1;
    const Eigen::VectorXd mass = lumped_mass(X, T);
    const double mean_mass = mass.sum() / n;
    std::vector<int> candidates;
    if (coverage > 0)
      for (int v : region) grid.gather(X.row(v), stamp, round, candidates);

    std::unordered_map<int, std::vector<int>> on_triangle;
    for (int sweep = 0; sweep < opt.sweeps; ++sweep) {
      // Target samples near the region -> their closest points on the current mesh, by triangle.
      if (!candidates.empty() && sweep % opt.correspondence_sweeps == 0) {
        on_triangle.clear();
        const AabbTree mesh_tree(X, T);
        for (int s : candidates) {
          const SurfacePoint c = mesh_tree.closest_point(samples[s].point, 4 * l);
          if (!c.found() || on_boundary(c, mesh_boundary)) continue;
          const Eigen::Vector3d fn = triangle_normal(X, T, c.triangle);
          if (fn.norm() == 0 || fn.normalized().dot(samples[s].normal) < cos_max) continue;
          on_triangle[c.triangle].push_back(s);
        }
      }
      for (int v : region) {
        Eigen::Vector3d x = X.row(v);
        Eigen::Vector3d mean = Eigen::Vector3d::Zero();
        for (int w : neighbours[v]) mean += Eigen::Vector3d(X.row(w));
        mean /= static_cast<double>(neighbours[v].size());
        Eigen::Matrix3d A0 = opt.smooth_weight * Eigen::Matrix3d::Identity();
        Eigen::Vector3d b0 = opt.smooth_weight * mean;
        // The vertex to its closest target point (unless it lands on the target's cut or another sheet).
        Eigen::Vector3d vertex_normal = Eigen::Vector3d::Zero();
        for (int t : star[v]) vertex_normal += triangle_normal(X, T, t);
        const SurfacePoint c = target_tree.closest_point(x, 4 * l);
        if (c.found() && !on_boundary(c, target_boundary) && vertex_normal.norm() > 0 &&
            vertex_normal.normalized().dot(target_normals.row(c.triangle)) >= cos_max) {
          const double w = opt.fit_weight * mass[v] / mean_mass;
          A0.diagonal().array() += w;
          b0 += w * c.point;
        }
        // Orientation terms s_t(x) = g . x + h, and the target samples on the vertex's triangles.
        std::vector<std::pair<Eigen::Vector3d, double>> orientation;
        for (int t : star[v]) {
          int a = 0;
          while (T(t, a) != v) ++a;
          const Eigen::Vector3d p = X.row(T(t, (a + 1) % 3)), q = X.row(T(t, (a + 2) % 3));
          orientation.emplace_back(ref_normal[t].cross(q - p) / (2 * l),
                                   ref_normal[t].dot(p.cross(q)) / (2 * l));
          auto it = on_triangle.find(t);
          if (it == on_triangle.end()) continue;
          for (int s : it->second) {
            Eigen::Vector3d bary;
            closest_point_on_triangle(samples[s].point, X.row(T(t, 0)), X.row(T(t, 1)), X.row(T(t, 2)),
                                      &bary);
            const double bv = bary[a];
            if (bv < 1e-3) continue;
            const Eigen::Vector3d rest = bary[(a + 1) % 3] * p + bary[(a + 2) % 3] * q;
            const double w = coverage * opt.fit_weight * samples[s].area / mean_mass;
            A0.diagonal().array() += w * bv * bv;
            b0 += w * bv * (samples[s].point - rest);
          }
        }
        // Active set: the orientation penalties that are on at x; a few passes settle it.
        for (int pass = 0; pass < 8; ++pass) {
          Eigen::Matrix3d A = A0;
          Eigen::Vector3d b = b0;
          for (const auto& [g, h] : orientation)
            if (min_area - g.dot(x) - h > 0) {
              A += fold_weight * g * g.transpose();
              b += fold_weight * (min_area - h) * g;
            }
          const Eigen::Vector3d next = A.ldlt().solve(b);
          const bool settled = (next - x).norm() < 1e-9 * l;
          x = next;
          if (settled) break;
        }
        X.row(v) = x.transpose();
      }
    }
    turned = turned_triangles(reference, X, T);
    folds = local_folds(turned);
    if (folds.size() < best) {
      best = folds.size();
      stall = 0;
    } else if (++stall >= opt.stall_rounds) {
      // A fold the fit holds open: press harder, and give it more room every other time.
      fold_weight *= 4;
      if (++escalations % 2 == 0) ++rings;
      stall = 0;
    }
  }
  report.flipped_after = static_cast<int>(turned.size());
  report.moved_vertices = static_cast<int>(std::count(moved.begin(), moved.end(), 1));
  return report;
}

}  // namespace toonface
