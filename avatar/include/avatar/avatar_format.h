#pragma once
/// \file avatar_format.h
/// \brief The avatar rig format the app loads: a folder with avatar.glb (glTF 2.0 binary: the neutral
/// mesh, UVs, normals, the texture, one morph target per blendshape named with ARKit names) and
/// avatar.json (landmark vertices, where it came from, the parameters that made it).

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

/// \brief Reads an avatar folder written by save_avatar(); landmarks go to neutral.features.
/// \param info if given, receives avatar.json's name, source and parameters.
/// \throw std::runtime_error naming the file and the problem (missing, malformed, vertex counts).
BlendshapeRig load_avatar(const std::string& folder, AvatarInfo* info = nullptr);

}  // namespace toonface
