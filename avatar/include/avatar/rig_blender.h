#pragma once
/// \file rig_blender.h
/// \brief Per-frame blending of a BlendshapeRig in single precision: sparse deltas, seam-smooth normals.

#include <avatar/mesh.h>
#include <avatar/rig.h>
#include <avatar/welded_normals.h>

#include <string>
#include <vector>

namespace toonface {

/// \brief Evaluates a BlendshapeRig frame after frame, V = V0 + sum_k alpha_k I_k + sum_i w_i dV_i (as
/// BlendshapeRig::evaluate), in float, with vertex normals recomputed across UV seams.
///
/// Represents: the rig's expression and identity deltas as sparse float offsets (the vertices a shape
/// moves by more than sparsity times the neutral's bounding-box diagonal, any coordinate), its weld map
/// (weld_map() at tolerance 0: the copies a UV seam splits a vertex into), the base the expressions add
/// to (neutral + identity) and the positions and normals of the last blend().
/// Requires: the rig passes validate(const BlendshapeRig&).
/// Ensures: blend() reads only the shapes whose weight is non-zero in float (a shape with weight 0 costs
/// nothing) and costs O(vertices + triangles + the vertices those shapes move); its positions equal
/// evaluate(identity, weights) up to the dropped offsets (sparsity * diagonal * |weight| per shape) and
/// float rounding; the vertices of a weld group get one normal (WeldedNormals). The same
/// input gives the same bits.
class RigBlender {
 public:
  /// \brief Precomputes the sparse deltas and the weld map of \p rig (it may be destroyed afterwards);
  /// positions() and normals() start as the neutral's.
  /// \throw std::invalid_argument if the rig breaks its invariants (validate()) or sparsity < 0.
  explicit RigBlender(const BlendshapeRig& rig, double sparsity = 1e-6);

  /// \brief Sets the identity coefficients alpha (the rest are 0) for the next blend().
  /// \throw std::invalid_argument if more coefficients than the rig has identity modes, or not finite.
  void set_identity(const Eigen::VectorXd& identity);

  /// \brief The faces whose normals blend() sums, in the order it sums them (the default is the rig's
  /// triangles; the same faces in another order give the same normals up to float rounding).
  /// \throw std::invalid_argument if an index is outside [0, vertex_count()).
  void set_triangles(Triangles triangles);

  /// \brief Blends \p weights (one per expression, any finite value) into positions() and normals().
  /// \throw std::invalid_argument if weights.size() != expression_count() or a weight is not finite.
  void blend(const Eigen::VectorXd& weights);

  /// \brief The last blend's positions and unit normals (vertex_count() x 3 each).
  const PointsF& positions() const { return positions_; }
  const PointsF& normals() const { return normals_; }
  /// \brief Each vertex's weld group representative (weld_map() at tolerance 0 of the neutral).
  const std::vector<int>& weld() const { return welded_normals_.weld(); }
  const Triangles& triangles() const { return triangles_; }

  int vertex_count() const { return static_cast<int>(positions_.rows()); }
  int expression_count() const { return static_cast<int>(shapes_.size()); }
  int identity_count() const { return static_cast<int>(identities_.size()); }
  /// \brief The vertices expression \p i moves (its sparse support). \pre 0 <= i < expression_count().
  int moved_vertex_count(int i) const { return static_cast<int>(shapes_[size_t(i)].vertices.size()); }
  /// \brief The offsets the last blend() added: the sum of moved_vertex_count() over the expressions it
  /// applied (its work beyond copying the base and the normals).
  long last_applied_offsets() const { return last_applied_offsets_; }

 private:
  struct SparseShape {
    std::vector<int> vertices;   // vertices the shape moves
    std::vector<float> offsets;  // 3 per vertex
  };
  static SparseShape sparsify(const Points& delta, double tolerance);

  std::string rig_name_;
  PointsF neutral_;  // the rig's neutral
  PointsF base_;     // neutral + identity, what the expressions add to
  PointsF positions_;
  PointsF normals_;
  std::vector<SparseShape> shapes_;  // expressions
  std::vector<SparseShape> identities_;
  Triangles triangles_;
  WeldedNormals welded_normals_;  // of triangles_ and the weld map (it owns the map)
  long last_applied_offsets_ = 0;
};

}  // namespace toonface
