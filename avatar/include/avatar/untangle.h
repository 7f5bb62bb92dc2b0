#pragma once
/// \file untangle.h
/// \brief Local untangling of a mesh fitted onto a target surface: the triangles turned over against a
/// reference orientation (and a few rings around them) are moved until none is, keeping the fit.

#include <avatar/mesh.h>

#include <vector>

namespace toonface {

/// \brief Weights and limits of untangle_mesh().
struct UntangleOptions {
  bool enabled = true;
  /// The region moved in a round: the vertices of the turned triangles plus this many rings; it grows by
  /// one ring whenever a round does not lower the count for stall_rounds rounds.
  int rings = 1;
  int stall_rounds = 3;
  int max_rounds = 60;
  int sweeps = 10;                ///< Gauss-Seidel sweeps over the region per round
  int correspondence_sweeps = 5;  ///< target samples are matched to the mesh again every this many sweeps
  /// Energy per vertex (lengths relative to the mean edge length l, areas to the mean vertex area):
  /// fold_weight * sum over its triangles of max(0, min_area * l - s_t)^2, s_t = n_ref . ((b-a)x(c-a)) / 2l
  /// the triangle's area seen along its reference normal (negative when turned over),
  /// + fit_weight * (the mesh optimization's two distance terms: the vertex to its closest target point,
  /// target samples to their closest points on the vertex's triangles) + smooth_weight |x - mean of
  /// neighbours|^2.
  double fold_weight = 10.0;
  double fit_weight = 1.0;
  /// Target-to-mesh term against the mesh-to-target one; boy -> ICT: 1 gave hausdorff 1.96%, 2 gave 1.87%.
  double target_weight = 2.0;
  double smooth_weight = 0.02;
  double min_area = 0.02;
  /// Correspondences whose normals differ by more than this are not used (they'd pull onto another sheet).
  double max_normal_angle_deg = 60.0;
  /// After this many rounds the target-to-mesh term is dropped: it can hold a fold open, and the
  /// remaining turned triangles are few by then.
  int coverage_rounds = 20;
  /// A connected patch of turned triangles covering more than this fraction of the mesh's area is a whole
  /// sheet turned over to cover the target (measured: an animal's shoulder plate on ICT's chest, 11-14% of
  /// the area; the boy's folds on ICT are each under 0.3%): it is left as it is, since moving it gives up
  /// the fit it carries (kangaroo -> ICT: rms target->result 0.38% -> 1.96%).
  double max_sheet_area = 0.02;
};

/// \brief What untangle_mesh() did.
struct UntangleReport {
  int flipped_before = 0;
  int flipped_after = 0;
  int rounds = 0;
  int moved_vertices = 0;  ///< vertices in any round's region
  int sheets_left = 0;     ///< turned sheets left alone (see UntangleOptions::max_sheet_area)
};

/// \brief Triangles whose normal on \p positions points against (dot < 0) their normal on \p reference.
std::vector<int> turned_triangles(const Points& reference, const Points& positions,
                                  const Triangles& triangles);

/// \brief Moves the vertices around the triangles turned over against \p reference until none is,
/// keeping them on \p target (both distance terms of the mesh optimization) and the mesh smooth.
///
/// Each round takes the turned triangles' vertices plus some rings (minus \p fixed) and runs
/// Gauss-Seidel sweeps: each vertex goes to the minimizer of its convex piecewise-quadratic energy
/// (see UntangleOptions; the orientation term is linear in one vertex, so each step is a 3x3 solve with
/// an active set). Vertices outside the regions do not move, nor do turned sheets (max_sheet_area); a
/// mesh without turned triangles is returned unchanged.
/// \param positions in: the fitted mesh; out: untangled (as far as max_rounds allowed).
/// \param reference the orientation each triangle should keep (e.g. the G-RBF result), same rows.
/// \param fixed vertices that must not move (the features).
/// \pre reference.rows() == positions.rows(); triangles index into them.
UntangleReport untangle_mesh(Points& positions, const Points& reference, const Triangles& triangles,
                             const std::vector<int>& fixed, const Mesh& target,
                             const UntangleOptions& options = {});

}  // namespace toonface
