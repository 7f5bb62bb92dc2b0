// Mesh sanity checks: edge manifoldness and orientation, degenerate triangles, self-intersections.
#include <avatar/mesh_check.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <unordered_map>

namespace toonface {
namespace {

using V3 = Eigen::Vector3d;

/// Does the closed segment pq cross triangle abc (proper or touching, non-coplanar)?
bool segment_hits_triangle(const V3& p, const V3& q, const V3& a, const V3& b, const V3& c) {
  const V3 n = (b - a).cross(c - a);
  const double dp = n.dot(p - a), dq = n.dot(q - a);
  if ((dp > 0 && dq > 0) || (dp < 0 && dq < 0)) return false;
  if (dp == 0 && dq == 0) return false;  // coplanar: ignored (does not occur in smooth sampled surfaces)
  const V3 x = p + (q - p) * (dp / (dp - dq));
  const double s1 = n.dot((b - a).cross(x - a)), s2 = n.dot((c - b).cross(x - b)),
               s3 = n.dot((a - c).cross(x - c));
  return (s1 >= 0 && s2 >= 0 && s3 >= 0) || (s1 <= 0 && s2 <= 0 && s3 <= 0);
}

bool triangles_intersect(const V3 t[3], const V3 u[3]) {
  for (int k = 0; k < 3; ++k) {
    if (segment_hits_triangle(t[k], t[(k + 1) % 3], u[0], u[1], u[2])) return true;
    if (segment_hits_triangle(u[k], u[(k + 1) % 3], t[0], t[1], t[2])) return true;
  }
  return false;
}

}  // namespace

MeshReport check_mesh(const Points& positions, const Triangles& triangles, bool intersections,
                      double min_area) {
  MeshReport r;
  const int n = static_cast<int>(positions.rows()), m = static_cast<int>(triangles.rows());
  // Edges: count uses and directions.
  std::map<std::pair<int, int>, std::pair<int, int>> edges;  // (lo, hi) -> (uses lo->hi, uses hi->lo)
  std::vector<char> used(n, 0);
  const BoundingBox box = bounding_box(positions);
  const double area_tol = min_area * box.diagonal() * box.diagonal();
  for (int t = 0; t < m; ++t) {
    int v[3] = {triangles(t, 0), triangles(t, 1), triangles(t, 2)};
    for (int k = 0; k < 3; ++k) {
      used[v[k]] = 1;
      int a = v[k], b = v[(k + 1) % 3];
      auto& e = edges[{std::min(a, b), std::max(a, b)}];
      (a < b ? e.first : e.second)++;
    }
    V3 p0 = positions.row(v[0]), p1 = positions.row(v[1]), p2 = positions.row(v[2]);
    if (v[0] == v[1] || v[1] == v[2] || v[0] == v[2] || 0.5 * (p1 - p0).cross(p2 - p0).norm() <= area_tol)
      ++r.degenerate_triangles;
  }
  for (const auto& [key, e] : edges) {
    int uses = e.first + e.second;
    if (uses == 1) ++r.boundary_edges;
    if (uses >= 3) ++r.nonmanifold_edges;
    if (uses == 2 && (e.first != 1 || e.second != 1)) ++r.misoriented_edges;
  }
  r.unused_vertices = static_cast<int>(std::count(used.begin(), used.end(), 0));
  if (!intersections || m == 0) return r;
  // Broad phase: a uniform grid with cells about the mean triangle size.
  std::vector<Eigen::AlignedBox3d> boxes(m);
  double mean_extent = 0;
  for (int t = 0; t < m; ++t) {
    for (int k = 0; k < 3; ++k) boxes[t].extend(V3(positions.row(triangles(t, k))));
    mean_extent += (boxes[t].max() - boxes[t].min()).maxCoeff();
  }
  const double cell = std::max(2.0 * mean_extent / m, 1e-9 * box.diagonal());
  auto cell_of = [&](const V3& p) {
    return Eigen::Vector3i(static_cast<int>(std::floor((p.x() - box.min.x()) / cell)),
                           static_cast<int>(std::floor((p.y() - box.min.y()) / cell)),
                           static_cast<int>(std::floor((p.z() - box.min.z()) / cell)));
  };
  std::unordered_map<long long, std::vector<int>> grid;
  auto key = [](int x, int y, int z) {
    return (static_cast<long long>(x) * 73856093LL) ^ (static_cast<long long>(y) * 19349663LL) ^
           (static_cast<long long>(z) * 83492791LL);
  };
  for (int t = 0; t < m; ++t) {
    Eigen::Vector3i lo = cell_of(boxes[t].min()), hi = cell_of(boxes[t].max());
    for (int x = lo.x(); x <= hi.x(); ++x)
      for (int y = lo.y(); y <= hi.y(); ++y)
        for (int z = lo.z(); z <= hi.z(); ++z) grid[key(x, y, z)].push_back(t);
  }
  std::vector<std::pair<int, int>> candidates;
  for (auto& [k, list] : grid)
    for (size_t i = 0; i < list.size(); ++i)
      for (size_t j = i + 1; j < list.size(); ++j) {
        int a = std::min(list[i], list[j]), b = std::max(list[i], list[j]);
        if (boxes[a].intersects(boxes[b])) candidates.emplace_back(a, b);
      }
  std::sort(candidates.begin(), candidates.end());
  candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
  for (auto [a, b] : candidates) {
    bool share = false;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) share |= triangles(a, i) == triangles(b, j);
    if (share) continue;
    V3 ta[3], tb[3];
    for (int k = 0; k < 3; ++k)
      ta[k] = positions.row(triangles(a, k)), tb[k] = positions.row(triangles(b, k));
    if (triangles_intersect(ta, tb)) {
      ++r.intersecting_pairs;
      if (r.examples.size() < 10) r.examples.emplace_back(a, b);
    }
  }
  return r;
}

}  // namespace toonface
