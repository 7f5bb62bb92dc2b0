#pragma once
/// \file mesh_optimization.h
/// \brief Mesh optimization (paper Eq. 8, after Hoppe et al. 1993): move the vertices of a mesh onto a
/// target surface while keeping it smooth and its features on the target's features.

#include <avatar/mesh.h>

#include <vector>

namespace toonface {

/// \brief Weights and schedule of the optimization.
struct OptimizationOptions {
  int max_iterations = 40;
  int min_iterations = 5;
  double beta_start = 10.0;    ///< smoothness weight of the first iteration (stiff: a smooth fit first)
  double beta_end = 1e-3;      ///< ... lowered geometrically to this
  double beta_decay = 0.7;     ///< factor per iteration
  double gamma = 100.0;        ///< feature weight
  double target_weight = 1.0;  ///< weight of the target-to-source term against the source-to-target one
  /// Correspondences farther than this (relative to the target's bounding-box diagonal) or whose
  /// normals differ by more than max_normal_angle are dropped (they'd pull onto the wrong sheet).
  double max_distance = 0.1;
  double max_normal_angle_deg = 60.0;
  /// Stop when no vertex moves more than this (relative to the diagonal) in one iteration.
  double tolerance = 2e-5;
  /// Target samples: the target's vertices plus this many area-weighted random points per vertex.
  double extra_samples_per_vertex = 1.0;
  unsigned seed = 1;
  /// Sources with more vertices than this solve each step by conjugate gradients warm-started from the
  /// current positions (inexact, but the energy still never rises) instead of a sparse Cholesky
  /// factorization per step: measured on ICT -> boy (11k vertices) 1.9 s instead of 6.4 s, same rms.
  int conjugate_gradient_above = 5000;
  double cg_tolerance = 1e-6;
  int cg_max_iterations = 200;
};

/// \brief What one iteration did.
struct OptimizationStep {
  double beta = 0;
  double energy_before = 0;  ///< E at the start of the iteration (new correspondences, old positions)
  double energy_after = 0;   ///< E after the solve (same correspondences, same beta)
  double max_move = 0;       ///< relative to the target's diagonal
  int dropped = 0;           ///< correspondences dropped by the distance/normal tests
  int flipped = 0;           ///< triangles turned over against the start after the step
};

/// \brief Minimizes E_dist + beta E_smooth + gamma E_feature over the vertex positions only.
///
/// E_dist = sum over source vertices of a_v |x_v - c(x_v)|^2 (c the closest target point) + target_weight
/// * sum over target samples of a_k |q_k - b(q_k)|^2 (b the closest point on the current mesh, as a
/// barycentric combination of its vertices), areas normalized to sum 1 on each side, so the target
/// is covered too; E_smooth = |L (X - X0)|^2 / n with L the uniform Laplacian and X0 the start positions
/// (penalizes a non-smooth displacement, which keeps triangles from flipping); E_feature = sum_f
/// |x_f - t_f|^2 / m. Each iteration fixes the correspondences, then solves the sparse linear least
/// squares exactly. Correspondences that land on the other surface's boundary are dropped (the parts
/// overhang each other there, e.g. a source with shoulders on a target cut at the neck; Turk and Levoy's
/// rule), as are those too far or with opposed normals. The least squares are solved exactly (one Cholesky
/// factorization, symbolic analysis shared by all iterations); beta is lowered geometrically. \param
/// positions in: the start (e.g. the G-RBF result); out: the optimized positions. \param fixed vertices that
/// must not move (may be empty), e.g. none for a shell. \pre features.size() == target_features.rows().
/// \return one entry per iteration.
std::vector<OptimizationStep> optimize_mesh(Points& positions, const Triangles& triangles,
                                            const std::vector<int>& features, const Points& target_features,
                                            const Mesh& target, const OptimizationOptions& options = {});

}  // namespace toonface
