#pragma once
/// \file remesh.h
/// \brief Compatible remeshing CR(Ms, Mt) = F_OPT(F_G-RBF(Ms, Mt), Mt): the source's connectivity with
/// the target's shape (paper Section 2).

#include <avatar/mesh.h>
#include <avatar/mesh_optimization.h>
#include <avatar/rbf_deformation.h>
#include <avatar/untangle.h>

#include <vector>

namespace toonface {

/// \brief Options of compatible remeshing.
struct RemeshOptions {
  RbfOptions rbf;
  bool optimize = true;  ///< false: the G-RBF result only
  OptimizationOptions optimization;
  /// After the optimization: the triangles it turned over against the G-RBF result (where the
  /// closest-point terms crush detail: ears, lips, nostrils) are untangled locally, keeping the fit.
  UntangleOptions untangle;
  /// Welding tolerance for the source (relative to its diagonal): UV seams split vertices, and the
  /// geodesics and the optimization need the welded surface.
  double weld_tolerance = 1e-6;
};

/// \brief The result of compatible remeshing with what the report needs.
struct RemeshResult {
  Mesh result;             ///< source connectivity (unwelded, UVs kept), target shape
  Mesh grbf;               ///< the G-RBF stage only, same connectivity
  std::vector<int> shell;  ///< source vertices on the shell (the welded component holding the features)
  Mesh target_shell;       ///< the target's welded components holding its features (what was fitted)
  std::vector<OptimizationStep> steps;
  UntangleReport untangle;  ///< flipped before / after the untangling (on the welded shell)
  double seconds_geodesic = 0, seconds_grbf = 0, seconds_optimize = 0, seconds_untangle = 0,
         seconds_total = 0;
};

/// \brief Remeshes \p source onto \p target.
///
/// The source is welded, its shell is the connected part that holds the features; the shell is
/// G-RBF-deformed so its features land on the target's, then optimized onto the target surface.
/// Every other part (eyes, brows, teeth) is not pulled onto the target: it follows the shell by the
/// similarity transform (rotation, uniform scale, translation) that best maps the shell vertices
/// around it from their source to their remeshed positions, so it keeps its shape.
/// \pre source_features and target_features have the same length (>= 5), distinct, in range.
/// \throw std::invalid_argument naming the problem (lengths, ranges, duplicates, features on separate
/// parts); std::runtime_error if a solve fails.
RemeshResult compatible_remesh(const Mesh& source, const std::vector<int>& source_features,
                               const Mesh& target, const std::vector<int>& target_features,
                               const RemeshOptions& options = {});

/// \brief Surface-to-surface distances from dense area-weighted sampling, both ways.
/// Samples whose closest point lies on the other surface's boundary overhang it (the surfaces were cut
/// at different places, e.g. shoulders against a neck cut): they are counted apart, not in the
/// distances, when overlap_only is set.
struct SurfaceDistance {
  double rms_a_to_b = 0;  ///< RMS distance of samples on A to surface B
  double rms_b_to_a = 0;
  double hausdorff = 0;   ///< max over both directions
  double overhang_a = 0;  ///< fraction of A's samples that overhang B
  double overhang_b = 0;
};

/// \brief Samples \p samples points on each surface (and their vertices) and measures distances.
SurfaceDistance surface_distance(const Mesh& a, const Mesh& b, int samples = 100000, unsigned seed = 7,
                                 bool overlap_only = true);

/// \brief Triangle quality 2r/R (1 for equilateral, 0 for degenerate) of each triangle.
Eigen::VectorXd triangle_quality(const Points& positions, const Triangles& triangles);

/// \brief Triangles whose normal turned by more than 90 degrees from \p reference to \p positions.
int flipped_triangles(const Points& reference, const Points& positions, const Triangles& triangles);

}  // namespace toonface
