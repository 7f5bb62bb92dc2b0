#pragma once
/// \file avatar_loading.h
/// \brief The avatar a command puppeteers, chosen by name, and how the solver's ARKit weights drive it;
/// the face rig the solver fits. The one place that resolves --avatar for replay, live and play.
#include <avatar/arkit.h>
#include <avatar/gltf_drive.h>
#include <avatar/gltf_scene.h>
#include <avatar/rig.h>

#include <Eigen/Core>

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace toonface {

/// \brief An avatar and how the solver's weights drive it.
///
/// Represents: either one of our rigs and, for each of its expressions, the (ARKit index, gain) pairs
/// whose weighted sum (clamped to [0, 1]) is that expression's weight (an expression without pairs never
/// moves); or a user's glTF / VRM avatar (gltf set; rig holds only its name) and its drive map.
struct Avatar {
  BlendshapeRig rig;
  std::vector<std::vector<std::pair<int, double>>> drives;
  std::shared_ptr<const GltfScene> gltf;
  GltfDriveMap gltf_map;
  const std::string& name() const { return rig.name; }
  /// \brief One weight per expression: the rig's, or every morph target of the glTF meshes in turn.
  int expression_count() const;
};

/// \brief Drives each avatar shape by its ARKit counterpart (ARKit or ICT spelling, gain 1).
void drive_by_name(Avatar& avatar);

/// \brief Drives a jeeliz set through the fixed ARKit-to-jeeliz map (avatar/arkit.h).
/// \throw std::logic_error if the map names a shape ARKit does not have (it would never move).
void drive_jeeliz(Avatar& avatar);

/// \brief The avatar's weights (expression_count(), in [0, 1]) for the ARKit weights \p arkit.
Eigen::VectorXd drive_weights(const Avatar& avatar, const ArkitWeights& arkit);

/// \brief A glTF avatar's weights (drive_weights()) split per mesh, as GltfPoser takes them.
std::vector<Eigen::VectorXd> mesh_weights(const GltfScene& scene, const Eigen::VectorXd& weights);

/// \brief The user's glTF / VRM avatar in \p path, driven by map_tracker_outputs().
/// \throw std::runtime_error naming the file and the part (see load_gltf_scene()).
Avatar load_gltf_avatar(const std::string& path);

/// \brief Applies the user's drive map \p path (gltf_drive_map.h) to a glTF / VRM avatar.
/// \throw std::invalid_argument if \p avatar is not one; std::runtime_error for a bad map (one line).
void apply_drive_map(Avatar& avatar, const std::string& path);

/// \brief The avatar named by \p which: "" or "default" (the jeeliz boy from \p data, else the built-in
/// cartoon), "cartoon"/"builtin-cartoon", "human"/"builtin-human", "ict", a jeeliz set name (boy, lapin,
/// ...), a folder, or a glTF / VRM file (.glb, .gltf, .vrm: load_gltf_avatar()).
/// Folders, in this order: an avatar folder (avatar.json; one that `toonface clone --target HEAD.glb`
/// wrote, "kind": "gltf", plays its glTF / VRM file as load_gltf_avatar() does, named FOLDER/FILE; any other
/// is one of our rigs, load_avatar()), a jeeliz set (base.obj), an ICT pack (head_skin.obj).
/// \throw std::invalid_argument for an unknown name (listing the accepted ones), std::runtime_error
/// when its files are missing or broken.
Avatar load_named_avatar(const std::string& which, const std::optional<std::string>& data);

/// \brief What --avatar accepts, for help texts.
const char* avatar_choices_help();

/// \brief The rig the solver fits: ICT-FaceKit from \p data if present, else the built-in human head.
BlendshapeRig load_face_rig(const std::optional<std::string>& data);

}  // namespace toonface
