#pragma once
/// \file gltf_preview.h
/// \brief Quick pictures of a glTF / VRM avatar posed by the tracker's outputs, without GL: each
/// primitive ray-cast by avatar/preview and composited by depth. For `avatar-info --preview` (does the
/// face drive this avatar?), not a replacement for the renderer: alpha, lighting and materials beyond the
/// base colour texture or factor are ignored.

#include <avatar/arkit.h>
#include <avatar/gltf_drive.h>
#include <avatar/gltf_scene.h>
#include <avatar/preview.h>
#include <avatar/rig.h>
#include <avatar/vrm_expressions.h>

#include <vector>

namespace toonface {

/// \brief One picture of \p scene with each primitive at \p positions (GltfPoser::positions()), textured
/// by \p textures (one per scene image, decoded; an empty one draws the material's base colour), with the
/// materials' UV transforms of \p expressions (VRM texture transform binds) or, without, their own.
/// \pre positions.size() == scene.primitives.size(), textures.size() == scene.images.size().
Image preview_gltf(const GltfScene& scene, const std::vector<Points>& positions,
                   const std::vector<Image>& textures, const PreviewView& view,
                   const VrmExpressionEffect* expressions = nullptr);

/// \brief A face to show: ARKit weights and a head rotation (radians, gltf_head_rotation()'s convention).
struct PreviewFace {
  ArkitWeights weights{};
  double yaw = 0, pitch = 0, roll = 0;
};

/// \brief Side-by-side pictures of \p faces on \p scene (driven through map_tracker_outputs() and
/// morph_weights(), posed by GltfPoser), each width x height, framed on the head (GltfPoser::head_box(),
/// else the whole rest pose). Textures that do not decode are drawn without and named in \p warnings.
Image preview_gltf_faces(const GltfScene& scene, const std::vector<PreviewFace>& faces, int width, int height,
                         std::vector<std::string>* warnings = nullptr);

/// \brief As preview_gltf_faces() above, driven through \p map (e.g. a user's drive map) instead.
/// \pre \p map is a drive map of \p scene.
Image preview_gltf_faces(const GltfScene& scene, const GltfDriveMap& map,
                         const std::vector<PreviewFace>& faces, int width, int height,
                         std::vector<std::string>* warnings = nullptr);

}  // namespace toonface
