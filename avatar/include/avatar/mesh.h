#pragma once
/// \file mesh.h
/// \brief The triangle mesh every toonface algorithm works on.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace toonface {

/// One 3D point per row (row-major so a vertex is contiguous, as GL buffers want it).
using Points = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
/// One triangle per row: three 0-based vertex indices, counter-clockwise seen from outside.
using Triangles = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;
/// One 2D texture coordinate per row.
using TexCoords = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;
/// One 3D point per row in single precision (per-frame blending and drawing, see RigBlender).
using PointsF = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;

/// \brief A triangle mesh: positions, triangles, optional per-vertex UVs and feature vertices.
///
/// Represents: a surface given as an indexed triangle list (libigl style: plain data, free
/// functions operate on it; topology queries go through OpenMesh inside avatar/).
/// Requires (checked by validate()): every triangle index in [0, vertices), finite positions,
/// uvs empty or one row per vertex, features in range and distinct.
struct Mesh {
  Points positions;           ///< n x 3
  Triangles triangles;        ///< m x 3
  TexCoords uvs;              ///< empty, or n x 2
  std::vector<int> features;  ///< feature (landmark) vertices, e.g. the 68 iBUG points; may be empty

  int vertex_count() const { return static_cast<int>(positions.rows()); }
  int triangle_count() const { return static_cast<int>(triangles.rows()); }
  bool has_uvs() const { return uvs.rows() > 0; }
};

/// \brief Axis-aligned bounding box.
struct BoundingBox {
  Eigen::Vector3d min = Eigen::Vector3d::Zero();
  Eigen::Vector3d max = Eigen::Vector3d::Zero();
  double diagonal() const { return (max - min).norm(); }
  Eigen::Vector3d center() const { return 0.5 * (min + max); }
};

/// \brief The bounding box of the positions.  \pre at least one vertex.
BoundingBox bounding_box(const Points& positions);

/// \brief Checks the invariants of Mesh.
/// \throw std::invalid_argument naming the first broken one (\p what names the mesh in the message).
void validate(const Mesh& mesh, const std::string& what = "mesh");

/// \brief Merges vertices whose positions are equal within \p tolerance (relative to the bounding-box
/// diagonal), drops triangles that become degenerate, keeps the first vertex's UV.
/// \param old_to_new if given, receives for each input vertex its index in the result.
Mesh weld(const Mesh& mesh, double tolerance = 1e-7, std::vector<int>* old_to_new = nullptr);

/// \brief The weld groups of weld() without building the welded mesh: for each vertex its group's
/// representative, the first vertex (in index order) of the group. A vertex joins the group of an
/// earlier representative within \p tolerance (relative to the bounding-box diagonal); tolerance 0
/// welds exactly equal positions only (+0 and -0 alike), e.g. the copies a UV seam splits a vertex into.
/// Ensures: map[v] <= v and map[map[v]] == map[v]; weld() keeps exactly the vertices with map[v] == v.
/// \throw std::invalid_argument if tolerance < 0, or tolerance > 0 and there are no positions.
std::vector<int> weld_map(const Points& positions, double tolerance = 1e-7);

/// \brief Connected components by shared vertices: component id per vertex (0..k-1, the largest
/// component by triangle count is 0) and the count k. Isolated vertices form their own components.
std::vector<int> connected_components(const Mesh& mesh, int* count = nullptr);

/// \brief The sub-mesh made of the given vertices and the triangles that use only them.
/// \param new_to_old if given, receives for each result vertex its index in \p mesh.
Mesh submesh(const Mesh& mesh, const std::vector<int>& vertices, std::vector<int>* new_to_old = nullptr);

/// \brief Per-vertex unit normals (area-weighted face normals); zero for isolated vertices.
Points vertex_normals(const Points& positions, const Triangles& triangles);

/// \brief Triangle areas.
Eigen::VectorXd triangle_areas(const Points& positions, const Triangles& triangles);

/// \brief A 64-bit hash of the vertex positions (rounded to 1e-5 of the bounding-box diagonal),
/// so the same asset is recognised at any path. Independent of triangles and UVs.
std::string position_hash(const Points& positions);

}  // namespace toonface
