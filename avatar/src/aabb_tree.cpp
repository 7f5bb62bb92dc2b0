#include <avatar/aabb_tree.h>

#include <algorithm>
#include <map>
#include <numeric>

namespace toonface {

// Ericson, Real-Time Collision Detection, 5.1.5: region tests on the triangle's Voronoi regions.
Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                          const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                                          Eigen::Vector3d* bary) {
  auto out = [&](double u, double v, double w) {
    if (bary) *bary = Eigen::Vector3d(u, v, w);
    return Eigen::Vector3d(u * a + v * b + w * c);
  };
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return out(1, 0, 0);
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return out(0, 1, 0);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    return out(1 - v, v, 0);
  }
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return out(0, 0, 1);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    return out(1 - w, 0, w);
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return out(0, 1 - w, w);
  }
  const double denom = va + vb + vc;
  if (std::abs(denom) < 1e-300) return out(1, 0, 0);  // degenerate triangle
  const double v = vb / denom, w = vc / denom;
  return out(1 - v - w, v, w);
}

AabbTree::AabbTree(const Points& positions, const Triangles& triangles)
    : positions_(positions), triangles_(triangles) {
  const int m = static_cast<int>(triangles.rows());
  if (m == 0) return;
  order_.resize(m);
  std::iota(order_.begin(), order_.end(), 0);
  centroids_.resize(m);
  for (int t = 0; t < m; ++t)
    centroids_[t] =
        (positions.row(triangles(t, 0)) + positions.row(triangles(t, 1)) + positions.row(triangles(t, 2)))
            .transpose() /
        3.0;
  nodes_.reserve(2 * m / 4 + 8);
  build(0, m);
}

int AabbTree::build(int first, int count) {
  Node node;
  node.lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  node.hi = -node.lo;
  for (int i = first; i < first + count; ++i)
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d p = positions_.row(triangles_(order_[i], k));
      node.lo = node.lo.cwiseMin(p);
      node.hi = node.hi.cwiseMax(p);
    }
  const int id = static_cast<int>(nodes_.size());
  nodes_.push_back(node);
  if (count <= 4) {
    nodes_[id].first = first;
    nodes_[id].count = count;
    return id;
  }
  int axis;
  (node.hi - node.lo).maxCoeff(&axis);
  const int mid = first + count / 2;
  std::nth_element(order_.begin() + first, order_.begin() + mid, order_.begin() + first + count,
                   [&](int a, int b) { return centroids_[a][axis] < centroids_[b][axis]; });
  const int left = build(first, mid - first);
  const int right = build(mid, first + count - mid);
  nodes_[id].left = left;
  nodes_[id].right = right;
  return id;
}

namespace {
double box_distance2(const Eigen::Vector3d& q, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  return (lo - q).cwiseMax(q - hi).cwiseMax(0.0).squaredNorm();
}
}  // namespace

void AabbTree::closest(int id, const Eigen::Vector3d& q, SurfacePoint& best) const {
  const Node& node = nodes_[id];
  if (node.left < 0) {
    for (int i = node.first; i < node.first + node.count; ++i) {
      const int t = order_[i];
      Eigen::Vector3d bary;
      Eigen::Vector3d p =
          closest_point_on_triangle(q, positions_.row(triangles_(t, 0)), positions_.row(triangles_(t, 1)),
                                    positions_.row(triangles_(t, 2)), &bary);
      const double d2 = (p - q).squaredNorm();
      if (d2 < best.distance) {  // best.distance holds the squared distance during the search
        best.distance = d2;
        best.triangle = t;
        best.barycentric = bary;
        best.point = p;
      }
    }
    return;
  }
  const double dl = box_distance2(q, nodes_[node.left].lo, nodes_[node.left].hi);
  const double dr = box_distance2(q, nodes_[node.right].lo, nodes_[node.right].hi);
  const int near = dl <= dr ? node.left : node.right, far = dl <= dr ? node.right : node.left;
  if (std::min(dl, dr) < best.distance) closest(near, q, best);
  if (std::max(dl, dr) < best.distance) closest(far, q, best);
}

SurfacePoint AabbTree::closest_point(const Eigen::Vector3d& query, double max_distance) const {
  SurfacePoint best;
  if (nodes_.empty()) return best;
  best.distance = std::isfinite(max_distance) ? max_distance * max_distance : max_distance;
  closest(0, query, best);
  if (best.found())
    best.distance = std::sqrt(best.distance);
  else
    best.distance = std::numeric_limits<double>::infinity();
  return best;
}

SurfacePoint AabbTree::intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction) const {
  SurfacePoint best;
  if (nodes_.empty()) return best;
  const Eigen::Vector3d inv = direction.cwiseInverse();
  std::vector<int> stack = {0};
  while (!stack.empty()) {
    const Node& node = nodes_[stack.back()];
    stack.pop_back();
    // Slab test.
    double tmin = 1e-12, tmax = best.distance;
    bool miss = false;
    for (int k = 0; k < 3 && !miss; ++k) {
      double t1 = (node.lo[k] - origin[k]) * inv[k], t2 = (node.hi[k] - origin[k]) * inv[k];
      if (std::isnan(t1) || std::isnan(t2)) {  // ray parallel to the slab, origin on its plane
        if (origin[k] < node.lo[k] || origin[k] > node.hi[k]) miss = true;
        continue;
      }
      tmin = std::max(tmin, std::min(t1, t2));
      tmax = std::min(tmax, std::max(t1, t2));
      if (tmin > tmax) miss = true;
    }
    if (miss) continue;
    if (node.left >= 0) {
      stack.push_back(node.left);
      stack.push_back(node.right);
      continue;
    }
    for (int i = node.first; i < node.first + node.count; ++i) {
      const int t = order_[i];
      // Moeller-Trumbore.
      const Eigen::Vector3d a = positions_.row(triangles_(t, 0)), b = positions_.row(triangles_(t, 1)),
                            c = positions_.row(triangles_(t, 2));
      const Eigen::Vector3d e1 = b - a, e2 = c - a, p = direction.cross(e2);
      const double det = e1.dot(p);
      if (std::abs(det) < 1e-300) continue;
      const Eigen::Vector3d s = origin - a;
      const double u = s.dot(p) / det;
      if (u < 0 || u > 1) continue;
      const Eigen::Vector3d qv = s.cross(e1);
      const double v = direction.dot(qv) / det;
      if (v < 0 || u + v > 1) continue;
      const double dist = e2.dot(qv) / det;
      if (dist > 1e-12 && dist < best.distance) {
        best.distance = dist;
        best.triangle = t;
        best.barycentric = Eigen::Vector3d(1 - u - v, u, v);
        best.point = origin + dist * direction;
      }
    }
  }
  return best;
}

std::vector<unsigned char> boundary_edge_flags(const Triangles& T) {
  std::map<std::pair<int, int>, int> use;
  for (Eigen::Index t = 0; t < T.rows(); ++t)
    for (int k = 0; k < 3; ++k) ++use[std::minmax(T(t, k), T(t, (k + 1) % 3))];
  std::vector<unsigned char> flags(T.rows(), 0);
  for (Eigen::Index t = 0; t < T.rows(); ++t)
    for (int k = 0; k < 3; ++k)
      if (use[std::minmax(T(t, k), T(t, (k + 1) % 3))] == 1) flags[t] |= static_cast<unsigned char>(1u << k);
  return flags;
}

bool on_boundary(const SurfacePoint& p, const std::vector<unsigned char>& flags) {
  if (!p.found()) return false;
  // Edge k is opposite corner k + 2: the point is on it when that barycentric weight vanishes.
  for (int k = 0; k < 3; ++k)
    if ((flags[p.triangle] >> k & 1u) && p.barycentric[(k + 2) % 3] < 1e-6) return true;
  return false;
}

}  // namespace toonface
