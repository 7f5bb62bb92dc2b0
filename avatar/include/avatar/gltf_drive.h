#pragma once
/// \file gltf_drive.h
/// \brief How the tracker's outputs (52 ARKit weights, head pose, gaze) reach a glTF / VRM avatar.

#include <avatar/arkit.h>
#include <avatar/gltf_scene.h>

#include <Eigen/Core>

#include <array>
#include <string>
#include <vector>

namespace toonface {

/// \brief One morph target of one mesh.
struct GltfMorphRef {
  int mesh = -1;
  int target = -1;
  bool operator==(const GltfMorphRef&) const = default;
};

/// \brief One term of a weighted sum of the tracker's ARKit weights: gain * arkit[shape].
struct ArkitTerm {
  int shape = -1;  ///< index in arkit_names()
  double gain = 1.0;
  bool operator==(const ArkitTerm&) const = default;
};

/// \brief A morph target driven directly: its weight is the sum of its terms clamped to [0, 1] (no
/// terms: held at 0, whatever the expressions' binds would give it).
struct GltfMorphDrive {
  GltfMorphRef target;
  std::vector<ArkitTerm> terms;
};

/// \brief A VRM expression driven: by VRM 0 preset \c preset of vrm_from_arkit() (an index in
/// vrm_preset_names()) when >= 0, else by the sum of its terms clamped to [0, 1] (no terms: held at 0).
struct GltfExpressionDrive {
  int expression = -1;  ///< index in GltfScene::expressions
  int preset = -1;
  std::vector<ArkitTerm> terms;
};

/// \brief One entry of a user's drive map (gltf_drive_map.h) as resolved on the avatar, for reports.
struct GltfDriveOverride {
  std::string key;  ///< as written in the file ("jawOpen", "Wolf3D_Teeth/jawOpen", "vrm:aa")
  std::vector<GltfMorphRef> targets;  ///< the morph targets it sets (none for an expression key)
  std::vector<int> expressions;       ///< the expressions it sets (indices in GltfScene::expressions)
  std::vector<ArkitTerm> terms;       ///< what drives them; empty: undriven
};

/// \brief How an avatar's expressions are driven: arkit (perfect sync: >= 10 ARKit shapes), vrm (its VRM
/// presets) or pose (no expressions: the head pose only).
enum class GltfDriveMode { arkit, vrm, pose };

/// \brief "arkit", "vrm" or "pose".
const char* to_string(GltfDriveMode mode);

/// \brief Where each of the tracker's ARKit weights goes on an avatar.
///
/// Represents: what the avatar offers (\c arkit, \c arkit_shapes_found, and the automatic route \c mode
/// chosen from them) and the drive in effect: the morph targets driven directly (\c morphs, each at most
/// once), the VRM expressions driven (\c expressions, each at most once), the user's overrides that
/// changed them (\c overrides, from \c user_map) and the morph targets that nothing moves (\c undriven).
/// A morph target in \c morphs takes its own weight; the driven expressions' binds reach the others.
/// Requires: every index valid for the scene it was made for.
struct GltfDriveMap {
  /// Per ARKit shape, every morph target named as that shape in any spelling (arkit_index_any_spelling())
  /// on every mesh (a name on the head, teeth and eyes finds all three); overrides do not change it.
  std::array<std::vector<GltfMorphRef>, kArkitCount> arkit;
  int arkit_shapes_found = 0;  ///< ARKit shapes with at least one morph target
  GltfDriveMode mode = GltfDriveMode::pose;
  std::vector<GltfMorphDrive> morphs;
  std::vector<GltfExpressionDrive> expressions;
  std::string user_map;  ///< the drive map file the overrides come from, "" for none
  std::vector<GltfDriveOverride> overrides;
  std::vector<GltfMorphRef> undriven;
};

/// \brief The automatic drive map of \p scene: "arkit" drives every morph target named as an ARKit shape
/// by that shape (gain 1); "vrm" drives the VRM preset expressions by the presets of vrm_from_arkit(), as
/// vrm1_preset_name() calls them; "pose" drives nothing.
GltfDriveMap map_tracker_outputs(const GltfScene& scene);

/// \brief The morph targets of \p scene that \p map leaves still: not in map.morphs with terms and not
/// bound by a driven expression (or held at 0 in map.morphs), in mesh then target order.
std::vector<GltfMorphRef> undriven_targets(const GltfScene& scene, const GltfDriveMap& map);

/// \brief Each expression's weight (GltfScene::expressions order) for the tracker's ARKit weights, as
/// map.expressions says; other expressions 0. Ensures: each in [0, 1].
std::vector<double> vrm_expression_weights(const GltfScene& scene, const GltfDriveMap& map,
                                           const ArkitWeights& arkit);

/// \brief Each mesh's morph target weights (GltfPoser::pose()'s input) for the tracker's ARKit weights:
/// the driven expressions (vrm_expression_weights()) evaluated by evaluate_vrm_expressions() (isBinary,
/// overrides, binds), then each morph target of map.morphs set to its own weight.
/// Ensures: one vector per mesh, one weight per morph target, each in [0, 1].
std::vector<Eigen::VectorXd> morph_weights(const GltfScene& scene, const GltfDriveMap& map,
                                           const ArkitWeights& arkit);

}  // namespace toonface
