#pragma once
/// \file mesh_check.h
/// \brief Sanity checks of a triangle mesh's geometry and topology (used to test generated assets).

#include <avatar/mesh.h>

#include <utility>
#include <vector>

namespace toonface {

/// \brief What check_mesh() found. A clean, cleanly bounded 2-manifold has all counts 0 except
/// boundary_edges (0 when closed).
struct MeshReport {
  int boundary_edges = 0;                     ///< edges used by exactly one triangle
  int nonmanifold_edges = 0;                  ///< edges used by three or more triangles
  int misoriented_edges = 0;                  ///< interior edges whose two triangles traverse it the same way
  int degenerate_triangles = 0;               ///< repeated vertex, or area below the tolerance
  int unused_vertices = 0;                    ///< vertices no triangle uses
  int intersecting_pairs = 0;                 ///< pairs of triangles sharing no vertex that intersect
  std::vector<std::pair<int, int>> examples;  ///< up to 10 intersecting pairs, for messages
};

/// \brief Checks edges (manifoldness, orientation), degenerate triangles (area < \p min_area
/// relative to the squared bounding-box diagonal) and, if \p intersections, triangle-triangle
/// intersections between triangles that share no vertex (uniform grid broad phase, exact-ish
/// segment/triangle narrow phase). \pre triangle indices in range.
MeshReport check_mesh(const Points& positions, const Triangles& triangles, bool intersections = true,
                      double min_area = 1e-12);

}  // namespace toonface
