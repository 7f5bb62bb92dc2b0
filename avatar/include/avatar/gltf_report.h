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
/// look_at, drive (the automatic mode, arkit_shapes_found; the drive in effect: per ARKit shape the
/// "mesh/target" and "vrm:NAME" names it drives, the expressions driven by VRM presets, "map" with every
/// other driven or held target and expression in the drive map file's format (gltf_drive_map.h), the
/// user's drive_map file and its overrides (key, the names it sets, its drive), the undriven morph
/// targets), warnings.
nlohmann::json gltf_scene_report(const GltfScene& scene, const GltfDriveMap& drive);

}  // namespace toonface
