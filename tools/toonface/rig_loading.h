#pragma once
// Rig and target arguments of the cloning commands: a named rig (ict, a jeeliz name, builtin-human,
// builtin-cartoon), a folder (avatar, ICT pack, jeeliz set) or a mesh file, with its landmarks.
#include <avatar/gltf_face.h>
#include <avatar/gltf_scene.h>
#include <avatar/rig.h>

#include <memory>
#include <optional>
#include <string>

namespace toonface::cli {

/// \brief Loads a rig argument and gives its neutral the 68 landmarks (ICT's own list, the avatar's,
/// or the project's annotation of the mesh).
/// \throw std::runtime_error if \p arg is none of the above or no landmarks are known for it.
BlendshapeRig load_rig_argument(const std::string& arg, const std::optional<std::string>& data);

/// A target of cloning: its mesh with landmarks in features, its texture, where it came from.
struct CloneTarget {
  Mesh mesh;
  Image texture;
  std::string path;
  std::string name;
  /// A user's glTF / VRM file (or a folder clone wrote from one): its scene and face mesh (mesh is
  /// face.rest); the cloned expressions go into a copy of gltf_file.
  std::shared_ptr<const GltfScene> gltf;
  GltfFace face;
  std::string gltf_file;
  std::string landmarks_from;  ///< where the landmarks came from, one line for the user
};

/// \brief Loads a target argument: an avatar folder, a jeeliz name or folder, an ICT folder, a mesh
/// file, or a glTF / VRM file (.glb, .gltf, .vrm; its face mesh: \p target_mesh or find_gltf_face()).
/// Landmarks: \p landmarks_flag if given (for a glTF, vertices of the face mesh at rest, its primitives
/// in turn), else the avatar's or the project's annotation; a glTF file's are found as `toonface annotate`
/// does, dlib on its front view (gltf_face_view()), cast onto the face mesh; \p picture, if given, receives
/// that view with the landmarks (or without, when none are found).
/// \throw std::runtime_error if it cannot be read or has no landmarks (naming how to make them).
CloneTarget load_clone_target(const std::string& arg, const std::optional<std::string>& data,
                              const std::string& landmarks_flag = "", const std::string& target_mesh = "",
                              const std::string& picture = "");

/// A cartoon set for build-avatar: its rig (neutral with the 68 landmarks, expressions, texture) and where it
/// came from.
struct Cartoon {
  std::string name;
  BlendshapeRig rig;
};

/// \brief build-avatar's --cartoon: default (the jeeliz boy if the data has it, else the built-in cartoon),
/// builtin/cartoon/builtin-cartoon, a folder or mesh file, or a jeeliz name.
/// \throw std::invalid_argument for an unknown name; std::runtime_error for a cartoon without landmarks.
Cartoon load_cartoon_argument(const std::string& which, const std::optional<std::string>& data);

}  // namespace toonface::cli
