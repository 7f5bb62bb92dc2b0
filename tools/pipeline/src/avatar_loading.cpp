// Choosing the avatar by name and driving it (see avatar_loading.h).
#include "pipeline/avatar_loading.h"

#include <avatar/asset_names.h>
#include <avatar/avatar_format.h>
#include <avatar/builtin.h>
#include <avatar/gltf_drive_map.h>

#include <algorithm>
#include <filesystem>
#include <stdexcept>

namespace toonface {

namespace fs = std::filesystem;

void drive_by_name(Avatar& avatar) {
  avatar.drives.assign(avatar.rig.expressions.size(), {});
  for (int i = 0; i < avatar.rig.expressions.size(); ++i) {
    const int k = arkit_index(arkit_from_ict(avatar.rig.expressions.names[i]));
    if (k >= 0) avatar.drives[i].push_back({k, 1.0});
  }
}

void drive_jeeliz(Avatar& avatar) {
  avatar.drives.assign(avatar.rig.expressions.size(), {});
  for (const ArkitDrive& d : jeeliz_from_arkit()) {
    const int i = avatar.rig.expressions.find(jeeliz_names().at(d.jeeliz_index));
    const int k = arkit_index(d.arkit_name);
    if (k < 0)
      throw std::logic_error("jeeliz drive names '" + d.arkit_name + "', which is not an ARKit shape");
    if (i >= 0) avatar.drives[i].push_back({k, d.gain});
  }
}

int Avatar::expression_count() const {
  if (!gltf) return rig.expressions.size();
  int n = 0;
  for (const GltfMesh& m : gltf->meshes) n += int(m.target_names.size());
  return n;
}

std::vector<Eigen::VectorXd> mesh_weights(const GltfScene& scene, const Eigen::VectorXd& weights) {
  std::vector<Eigen::VectorXd> out;
  Eigen::Index at = 0;
  for (const GltfMesh& m : scene.meshes) {
    const Eigen::Index n = Eigen::Index(m.target_names.size());
    out.push_back(at + n <= weights.size() ? Eigen::VectorXd(weights.segment(at, n))
                                           : Eigen::VectorXd::Zero(n));
    at += n;
  }
  return out;
}

Avatar load_gltf_avatar(const std::string& path) {
  Avatar avatar;
  auto scene = std::make_shared<GltfScene>(load_gltf_scene(path));
  avatar.rig.name = fs::path(path).filename().string();
  avatar.gltf_map = map_tracker_outputs(*scene);
  avatar.gltf = std::move(scene);
  return avatar;
}

void apply_drive_map(Avatar& avatar, const std::string& path) {
  if (!avatar.gltf)
    throw std::invalid_argument("--drive-map " + path + ": only glTF / VRM avatars take a drive map, not '" +
                                avatar.name() + "'");
  avatar.gltf_map = load_drive_map(path, *avatar.gltf, avatar.gltf_map);
}

Eigen::VectorXd drive_weights(const Avatar& avatar, const ArkitWeights& arkit) {
  if (avatar.gltf) {
    Eigen::VectorXd out(avatar.expression_count());
    Eigen::Index at = 0;
    for (const Eigen::VectorXd& w : morph_weights(*avatar.gltf, avatar.gltf_map, arkit)) {
      out.segment(at, w.size()) = w;
      at += w.size();
    }
    return out;
  }
  Eigen::VectorXd out(avatar.rig.expressions.size());
  for (Eigen::Index i = 0; i < out.size(); ++i) {
    double w = 0;
    for (const auto& [k, gain] : avatar.drives[size_t(i)]) w += gain * arkit[size_t(k)];
    out[i] = std::clamp(w, 0.0, 1.0);
  }
  return out;
}

const char* avatar_choices_help() {
  return "default (jeeliz boy, else built-in cartoon), cartoon, human, ict, a jeeliz name (boy, lapin, ...), "
         "a folder (avatar folder from `toonface clone`/`build-avatar`, jeeliz set, ICT pack) or a glTF / "
         "VRM "
         "file (.glb, .gltf, .vrm)";
}

namespace {

bool uses_jeeliz_names(const BlendshapeRig& rig) {
  return std::any_of(rig.expressions.names.begin(), rig.expressions.names.end(), [](const std::string& n) {
    return std::count(jeeliz_names().begin(), jeeliz_names().end(), n) > 0;
  });
}

}  // namespace

Avatar load_named_avatar(const std::string& which, const std::optional<std::string>& data) {
  Avatar avatar;
  auto named = [&](BlendshapeRig rig) {
    avatar.rig = std::move(rig);
    drive_by_name(avatar);
  };
  auto jeeliz = [&](const std::string& folder) {
    avatar.rig = load_jeeliz_set(folder);
    drive_jeeliz(avatar);
  };
  const NamedAsset asset = named_asset(which);
  const std::string data_folder =
      data_asset_folder(which.empty() || which == "default" ? "boy" : which, data);
  if (which.empty() || which == "default") {
    if (!data_folder.empty())
      jeeliz(data_folder);
    else
      named(builtin_cartoon_rig());
  } else if (asset == NamedAsset::builtin_cartoon) {
    named(builtin_cartoon_rig());
  } else if (asset == NamedAsset::builtin_human) {
    named(builtin_human_rig(0));
  } else if (asset == NamedAsset::ict) {
    if (data_folder.empty())
      throw std::runtime_error("--avatar ict needs <data>/meshes/ict-facekit (--data or $TOONFACE_DATA)");
    named(load_ict_pack(data_folder));
  } else if (is_avatar_folder(which)) {
    // An avatar folder from `toonface clone`: a user's glTF file with the cloned expressions plays as that
    // glTF avatar; one of our rigs drives jeeliz-named shapes by the jeeliz map.
    if (const std::string file = gltf_avatar_file(which); !file.empty()) {
      Avatar gltf = load_gltf_avatar(file);
      const fs::path folder = fs::absolute(which).lexically_normal();
      gltf.rig.name = (folder.has_filename() ? folder.filename() : folder.parent_path().filename()).string() +
                      "/" + gltf.rig.name;
      return gltf;
    }
    avatar.rig = toonface::load_avatar(which);
    if (uses_jeeliz_names(avatar.rig))
      drive_jeeliz(avatar);
    else
      drive_by_name(avatar);
  } else if (const std::string ext = fs::path(which).extension().string();
             fs::is_regular_file(which) && (ext == ".glb" || ext == ".gltf" || ext == ".vrm")) {
    return load_gltf_avatar(which);
  } else if (fs::is_regular_file(fs::path(which) / "base.obj")) {
    jeeliz(which);
  } else if (fs::is_regular_file(fs::path(which) / "head_skin.obj")) {
    named(load_ict_pack(which));
  } else if (!data_folder.empty()) {
    jeeliz(data_folder);
  } else {
    throw std::invalid_argument("unknown avatar '" + which + "': use " + avatar_choices_help());
  }
  return avatar;
}

BlendshapeRig load_face_rig(const std::optional<std::string>& data) {
  if (data && fs::is_directory(*data + "/meshes/ict-facekit"))
    return load_ict_pack(*data + "/meshes/ict-facekit");
  return builtin_human_rig(0);
}

}  // namespace toonface
