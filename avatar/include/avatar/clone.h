#pragma once
/// \file clone.h
/// \brief Expression cloning (paper Section 3B): a source rig's key expressions made on a target face,
/// through compatible remeshing M0' = CR(M0, Mt) and V_i' = V0' + f_G-RBF(V_i) - f_G-RBF(V0) (Eq. 15),
/// then transferred onto the target's own connectivity so that it keeps its UVs, texture and parts.

#include <avatar/deformation_transfer.h>
#include <avatar/remesh.h>
#include <avatar/rig.h>

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace toonface {

/// How a source displacement becomes a displacement of the remeshed neutral M0'.
enum class CloneMethod {
  grbf,                  ///< the paper (Eq. 15), through the local Jacobian of the G-RBF map
  deformation_transfer,  ///< Sumner and Popovic 2004 over the same correspondence
  naive,                 ///< the source displacement scaled by the ratio of face sizes
};

/// \brief "grbf", "deformation_transfer", "naive".
std::string to_string(CloneMethod method);

/// \brief Parses "grbf", "deformation-transfer" / "deformation_transfer", "naive".
/// \throw std::invalid_argument for anything else.
CloneMethod parse_clone_method(const std::string& name);

/// \brief Options of expression cloning.
struct CloneOptions {
  CloneMethod method = CloneMethod::grbf;
  RemeshOptions remesh;
  /// A target part (welded component other than the shell) whose vertices all lie within this distance
  /// (relative to the target's diagonal) of the remeshed source takes the displacement found there
  /// vertex by vertex; other parts (eyeballs, teeth inside the head) follow the shell by a similarity.
  double part_match_tolerance = 0.002;
  /// Rounds of one-ring averaging of the G-RBF Jacobian field (0: raw one-ring estimates).
  int jacobian_smoothing = 30;
  /// Each singular value of a Jacobian is kept within [scale / max_stretch, scale * max_stretch].
  double max_stretch = 3.0;
};

/// \brief The correspondence between a source neutral and a target mesh, and the three ways to carry
/// a source displacement across it.
///
/// Represents: M0' = CR(source, target) (source connectivity, target shape), the G-RBF stage f, per
/// source vertex the 3x3 Jacobian J_v of f, and per target vertex where it lies on M0'.
/// Requires: landmarks as for compatible_remesh (same count, distinct, in range, each set on one part).
/// Ensures: clone(d, m) is linear in d and zero for d = 0; transfer() of a zero displacement is zero.
class ExpressionCloner {
 public:
  /// \throw std::invalid_argument for bad landmarks (see compatible_remesh); std::runtime_error if a
  /// solve fails.
  ExpressionCloner(const Mesh& source, const std::vector<int>& source_features, const Mesh& target,
                   const std::vector<int>& target_features, const CloneOptions& options = {});
  ~ExpressionCloner();
  ExpressionCloner(const ExpressionCloner&) = delete;
  ExpressionCloner& operator=(const ExpressionCloner&) = delete;

  /// \brief The remeshed neutral M0' (source connectivity, target shape) and its stages.
  const RemeshResult& remesh() const;

  /// \brief V_i' - V0' on the source connectivity for a source displacement V_i - V0 (n_source x 3).
  /// \throw std::invalid_argument if \p source_delta has the wrong row count.
  Points clone(const Points& source_delta, CloneMethod method) const;

  /// \brief Each target vertex's displacement (n_target x 3) taken from a displacement of M0'.
  /// \throw std::invalid_argument if \p cloned_delta has the wrong row count.
  Points transfer(const Points& cloned_delta) const;

  /// \brief The ratio of the target's face size to the source's (RMS landmark spread), the naive
  /// method's scale.
  double scale() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// \brief A cloned rig on both connectivities, with timings.
struct ClonedRig {
  BlendshapeRig on_source;  ///< M0' and its cloned expressions (Eq. 15), source connectivity
  BlendshapeRig on_target;  ///< the target mesh (UVs, parts, texture) and transferred expressions
  double seconds_remesh = 0, seconds_setup = 0, seconds_clone = 0, seconds_total = 0;
};

/// \brief Called after each cloned expression with (done, total).
using CloneProgress = std::function<void(int, int)>;

/// \brief Clones every expression of \p source onto \p target.
/// \pre source.neutral.features and target.features hold corresponding landmarks.
/// \throw std::invalid_argument naming the problem: an invalid rig (shapes with other vertex counts), a
/// rig without expressions, missing or mismatched landmarks.
ClonedRig clone_rig(const BlendshapeRig& source, const Mesh& target, const Image& target_texture = {},
                    const CloneOptions& options = {}, const CloneProgress& progress = {});

}  // namespace toonface
