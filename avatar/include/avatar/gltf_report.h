#pragma once
/// \file gltf_report.h
/// \brief What `toonface avatar-info` reports about a glTF / VRM avatar.

#include <avatar/gltf_drive.h>
#include <avatar/gltf_scene.h>

#include <nlohmann/json.hpp>

namespace toonface {

/// \brief The scene as JSON: file, generator, vrm, extensions (used, required), meshes (name,
/// primitives, vertices, triangles, skinned, morph targets by name), materials (name, alpha mode,
/// texture, double-sided, unlit, mtoon), images (count, bytes, types), skins (joints), bones (head,
/// neck, eyes as node names and the source), expressions (name, preset, binary, binds, overrides),
/// look_at, drive (mode, per ARKit shape the "mesh/target" names it drives, the VRM presets used, the
/// undriven morph targets), warnings.
nlohmann::json gltf_scene_report(const GltfScene& scene, const GltfDriveMap& drive);

}  // namespace toonface
