#pragma once
/// \file aabb_tree.h
/// \brief Closest-point and ray queries on a triangle mesh through a bounding-volume hierarchy.

#include <avatar/mesh.h>

#include <limits>
#include <vector>

namespace toonface {

/// \brief Where a query landed on the surface.
struct SurfacePoint {
  int triangle = -1;                                      ///< -1 when nothing was found
  Eigen::Vector3d barycentric = Eigen::Vector3d::Zero();  ///< weights of the triangle's 3 corners
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  double distance = std::numeric_limits<double>::infinity();  ///< to the query point / along the ray
  bool found() const { return triangle >= 0; }
};

/// \brief A static AABB tree over the triangles of one mesh.
///
/// Represents: a median-split bounding-volume hierarchy built once from positions and triangles
/// (both copied, so the tree stays valid when the caller's mesh changes).
/// Ensures: closest_point() returns the exact nearest point on the surface; intersect() the first hit.
class AabbTree {
 public:
  AabbTree() = default;
  /// \pre triangles index into positions.
  AabbTree(const Points& positions, const Triangles& triangles);

  /// \brief The nearest surface point to \p query (searching no farther than \p max_distance).
  SurfacePoint closest_point(const Eigen::Vector3d& query,
                             double max_distance = std::numeric_limits<double>::infinity()) const;

  /// \brief The first triangle hit by the ray origin + s * direction, s > 0 (direction need not be unit;
  /// distance is in units of s).
  SurfacePoint intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction) const;

  bool empty() const { return nodes_.empty(); }

 private:
  struct Node {
    Eigen::Vector3d lo, hi;
    int left = -1, right = -1;  // children, or -1 for a leaf
    int first = 0, count = 0;   // leaf range in order_
  };
  int build(int first, int count);
  void closest(int node, const Eigen::Vector3d& q, SurfacePoint& best) const;

  Points positions_;
  Triangles triangles_;
  std::vector<int> order_;  // triangle ids, leaves are contiguous ranges
  std::vector<Node> nodes_;
  std::vector<Eigen::Vector3d> centroids_;
};

/// \brief Per triangle, bit k set when edge (t[k], t[k+1]) is used by this triangle only.
std::vector<unsigned char> boundary_edge_flags(const Triangles& triangles);

/// \brief True if \p point lies on a boundary edge (\p flags from boundary_edge_flags()).
bool on_boundary(const SurfacePoint& point, const std::vector<unsigned char>& flags);

/// \brief The closest point on triangle (a, b, c) to p, with its barycentric coordinates.
Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                          const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                                          Eigen::Vector3d* barycentric = nullptr);

}  // namespace toonface
