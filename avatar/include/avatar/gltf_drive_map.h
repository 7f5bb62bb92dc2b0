#pragma once
/// \file gltf_drive_map.h
/// \brief A user's drive map (`--drive-map FILE.json`): which of the tracker's 52 ARKit weights move
/// which morph targets and VRM expressions of a glTF / VRM avatar, over the automatic map.
///
/// The file is one JSON object. Each key names what to drive on the avatar:
/// - a morph target name ("mouthOpen"): that target on every mesh that has it;
/// - "MESH/TARGET" ("Wolf3D_Teeth/jawOpen"; "mesh N/TARGET" for an unnamed mesh): that mesh's only;
///   it wins over a bare name for that mesh, in any order;
/// - "vrm:NAME" ("vrm:aa", "vrm:happy", a custom expression; VRM 0 names such as "vrm:Joy" too): a VRM
///   expression, evaluated with its binds, isBinary and overrides (vrm_expressions.h);
/// - a key starting with "//": a comment, ignored.
/// Each value says what drives it: an ARKit shape in any spelling ("jawOpen", "JawOpen", "jaw_open"),
/// an object of ARKit shapes and gains ({"jawOpen": 1.0, "mouthFunnel": 0.5}: the weighted sum, clamped
/// to [0, 1]), or null, "" or {} to leave it still. What the file does not name keeps the automatic
/// drive; a morph target named in the file takes only the file's weight, whatever the expressions'
/// binds would add to it.

#include <avatar/gltf_drive.h>
#include <avatar/gltf_scene.h>

#include <string>

namespace toonface {

/// \brief \p automatic (usually map_tracker_outputs(scene)) with the drive map file \p path applied.
/// \pre \p automatic is a drive map of \p scene.
/// Ensures: map.user_map = path, one GltfDriveOverride per key (comments aside), map.undriven updated.
/// \throw std::runtime_error (one line naming the file, the key and what is wrong, with close names
/// where there are some): no such file, not JSON, not an object, a key given twice, no such morph
/// target, mesh or expression on this avatar, not an ARKit shape, a gain that is not a finite number,
/// a value of another type.
GltfDriveMap load_drive_map(const std::string& path, const GltfScene& scene, GltfDriveMap automatic);

/// \brief As load_drive_map(), from the file's text; \p name names it in errors and in map.user_map.
GltfDriveMap parse_drive_map(const std::string& text, const std::string& name, const GltfScene& scene,
                             GltfDriveMap automatic);

}  // namespace toonface
