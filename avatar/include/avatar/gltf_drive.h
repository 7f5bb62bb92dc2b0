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

/// \brief How an avatar's expressions are driven: arkit (perfect sync: >= 10 ARKit shapes), vrm (its VRM
/// presets) or pose (no expressions: the head pose only).
enum class GltfDriveMode { arkit, vrm, pose };

/// \brief "arkit", "vrm" or "pose".
const char* to_string(GltfDriveMode mode);

/// \brief Where each tracker output goes on an avatar.
///
/// Represents: per ARKit shape, every morph target named as that shape in any spelling
/// (arkit_index_any_spelling()) on every mesh (a name on the head, teeth and eyes drives all three); the
/// VRM preset expressions that stand in for ARKit shapes on avatars without them; the head, neck and eye
/// bones; and the morph targets nothing drives.
struct GltfDriveMap {
  std::array<std::vector<GltfMorphRef>, kArkitCount> arkit;
  int arkit_shapes_found = 0;  ///< ARKit shapes with at least one morph target
  GltfDriveMode mode = GltfDriveMode::pose;
  std::vector<int> vrm_presets;    ///< indices in GltfScene::expressions driven in "vrm" mode
  std::vector<int> vrm_preset_of;  ///< per vrm_presets entry, its index in vrm_preset_names()
  std::vector<GltfMorphRef> undriven;
};

/// \brief The drive map of \p scene (see GltfDriveMap).
GltfDriveMap map_tracker_outputs(const GltfScene& scene);

/// \brief In "vrm" mode, each expression's weight (GltfScene::expressions order) for the tracker's ARKit
/// weights: the presets of vrm_from_arkit(), as vrm1_preset_name() calls them; other expressions 0.
std::vector<double> vrm_expression_weights(const GltfScene& scene, const GltfDriveMap& map,
                                           const ArkitWeights& arkit);

/// \brief Each mesh's morph target weights (GltfPoser::pose()'s input) for the tracker's ARKit weights.
/// "arkit": every morph target of a shape gets its weight; "vrm": vrm_expression_weights() evaluated by
/// evaluate_vrm_expressions() (isBinary, overrides, binds); "pose": zeros.
/// Ensures: one vector per mesh, one weight per morph target, each in [0, 1].
std::vector<Eigen::VectorXd> morph_weights(const GltfScene& scene, const GltfDriveMap& map,
                                           const ArkitWeights& arkit);

}  // namespace toonface
