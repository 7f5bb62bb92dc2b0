#pragma once
/// \file avatar_format.h
/// \brief The avatar rig format the app loads: a folder with avatar.glb (glTF 2.0 binary: the neutral
/// mesh, UVs, normals, the texture, one morph target per blendshape named with ARKit names) and
/// avatar.json (landmark vertices, where it came from, the parameters that made it).
///
/// A folder made from a user's glTF / VRM file (`toonface clone --target HEAD.glb`) holds that file with
/// the expressions added (avatar.glb, or avatar.vrm for a VRM) and an avatar.json with "kind": "gltf",
/// naming the file, its face mesh ("face_mesh": index, "face_mesh_name") and the landmarks as vertices
/// of the face mesh at rest (gltf_face.h). It plays as that glTF avatar; as a rig it is its face mesh.

#include <avatar/gltf_edit.h>
#include <avatar/gltf_face.h>
#include <avatar/gltf_scene.h>
#include <avatar/rig.h>

#include <map>
#include <string>

namespace toonface {

/// \brief What avatar.json says besides the landmarks.
struct AvatarInfo {
  std::string name;                               ///< the rig's name
  std::string source;                             ///< e.g. "clone ict -> jeeliz:boy (grbf)"
  std::map<std::string, std::string> parameters;  ///< free-form key/value pairs (method, options)
};

/// \brief Options of save_avatar().
struct AvatarSaveOptions {
  bool write_obj = false;  ///< also write obj/neutral.obj and obj/<shape>.obj (one per blendshape)
};

/// \brief The glTF morph target name of each expression: its ARKit name (arkit_from_ict) where that
/// is known and unique in the rig (browInnerUp_L and _R both map to browInnerUp, so they keep their
/// names), else the rig's own name.
std::vector<std::string> export_shape_names(const ShapeSet& expressions);

/// \brief The expressions as morph targets for a user's glTF file, where only names reach the tracker
/// (gltf_drive.h): each under its ARKit name; expressions that share one (ICT's browInnerUp_L and _R,
/// cheekPuff_L and _R) summed into one target of that name, as our own rigs drive both halves by the one
/// weight; the others under their own names. Order: first appearance.
ShapeSet gltf_export_shapes(const ShapeSet& expressions);

/// \brief True if \p folder holds avatar.json.
bool is_avatar_folder(const std::string& folder);

/// \brief Writes the rig's neutral and expressions (identities are not written) as a glTF 2.0 binary.
/// Positions are stored as float32; UVs flipped to glTF's top-left origin; the texture as PNG.
/// \throw std::invalid_argument for an invalid rig; std::runtime_error if the file cannot be written.
void write_glb(const BlendshapeRig& rig, const std::string& path);

/// \brief Reads the first mesh primitive of a .glb/.gltf with its morph targets (names from
/// mesh.extras.targetNames, else target_K) and its base colour texture.
/// \throw std::runtime_error naming the file and the problem (unreadable, no triangles, bad accessors).
BlendshapeRig read_glb(const std::string& path);

/// \brief Writes \p folder/avatar.glb and \p folder/avatar.json (creating the folder).
/// \throw as write_glb, and std::runtime_error if the folder cannot be made.
void save_avatar(const BlendshapeRig& rig, const std::string& folder, const AvatarInfo& info = {},
                 const AvatarSaveOptions& options = {});

/// \brief Writes \p folder/avatar.glb (avatar.vrm when \p input ends in .vrm): the user's file \p input
/// (loaded as \p scene, its face \p face) with \p rig's expressions, displacements of face.rest, as morph
/// targets of the face mesh as gltf_export_shapes() names them (write_gltf_targets()); and avatar.json
/// ("kind": "gltf", the landmarks rig.neutral.features).
/// \pre rig.neutral has face.rest's vertices.
/// \throw std::invalid_argument for a rig of another vertex count; as write_gltf_targets();
/// std::runtime_error if the folder or avatar.json cannot be written.
GltfEditResult save_gltf_avatar(const BlendshapeRig& rig, const GltfScene& scene, const GltfFace& face,
                                const std::string& input, const std::string& folder,
                                const AvatarInfo& info = {});

/// \brief The glTF / VRM file of an avatar folder written by save_gltf_avatar() (its path), or "" for any
/// other folder.
/// \throw std::runtime_error naming avatar.json if it says "kind": "gltf" but names no file.
std::string gltf_avatar_file(const std::string& folder);

/// \brief The face mesh index and landmarks avatar.json gives for a folder of save_gltf_avatar().
struct GltfAvatarFace {
  int mesh = -1;
  std::vector<int> landmarks;
};
/// \throw std::runtime_error naming avatar.json if it is not such a folder or the entries are malformed.
GltfAvatarFace gltf_avatar_face(const std::string& folder);

/// \brief Reads an avatar folder written by save_avatar() (or save_gltf_avatar(): its face mesh at rest
/// with the file's morph targets on it, gltf_face_rig()); landmarks go to neutral.features.
/// \param info if given, receives avatar.json's name, source and parameters.
/// \throw std::runtime_error naming the file and the problem (missing, malformed, vertex counts).
BlendshapeRig load_avatar(const std::string& folder, AvatarInfo* info = nullptr);

}  // namespace toonface
