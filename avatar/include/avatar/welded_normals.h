#pragma once
/// \file welded_normals.h
/// \brief Vertex normals that stay smooth across UV seams, for many poses of one mesh.

#include <avatar/mesh.h>

#include <vector>

namespace toonface {

/// \brief Per-vertex unit normals of one triangle list, smooth across seams, in single precision.
///
/// Represents: the faces (in their order) and a weld map (weld_map(): each vertex's group
/// representative, the group's first vertex), precomputed once so that compute() does no checks, no
/// allocation and no weld look-ups in its face loop.
/// Ensures: compute() gives each vertex the normalised sum of the area-weighted face normals of its weld
/// group (faces summed in their order, corners a b c, in float), zero where that sum is zero. The same
/// positions give the same bits.
class WeldedNormals {
 public:
  WeldedNormals() = default;
  /// \throw std::invalid_argument if an index is outside [0, weld.size()) or weld breaks weld_map()'s
  /// ensures (an entry that is not the first vertex of its group).
  WeldedNormals(const Triangles& triangles, std::vector<int> weld);

  /// \brief The normals of \p positions into \p normals (resized to vertex_count() x 3; no allocation
  /// when it has that size already).
  /// \pre positions.rows() == vertex_count().
  void compute(const PointsF& positions, PointsF& normals) const;

  int vertex_count() const { return static_cast<int>(weld_.size()); }
  const std::vector<int>& weld() const { return weld_; }

 private:
  std::vector<int> corners_;  // 3 per face: its vertices, then their representatives: a b c ra rb rc
  std::vector<int> weld_;
};

}  // namespace toonface
