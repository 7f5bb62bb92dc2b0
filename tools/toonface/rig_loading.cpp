#include "rig_loading.h"

#include <avatar/annotations.h>
#include <avatar/asset_names.h>
#include <avatar/avatar_format.h>
#include <avatar/builtin.h>
#include <avatar/landmark_casting.h>
#include <avatar/mesh_io.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "face_photos.h"
#include "mesh_loading.h"

namespace fs = std::filesystem;

namespace toonface::cli {

namespace {

std::vector<int> required_landmarks(const Mesh& mesh, const std::string& path) {
  if (auto known = known_landmarks(mesh, path, annotations_folder())) return *known;
  throw std::runtime_error(
      "no landmarks for '" + path + "': the project has no annotation of it (position hash " +
      position_hash(mesh.positions) + "); make one with `toonface annotate` or give --target-landmarks FILE");
}

bool is_gltf_file(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return fs::is_regular_file(path) && (ext == ".glb" || ext == ".gltf" || ext == ".vrm");
}

/// The 68 landmarks of a glTF face as `toonface annotate` finds them: dlib on the front view, cast onto
/// the face mesh.
std::vector<int> front_view_landmarks(const CloneTarget& t, const std::string& picture) {
  std::vector<std::string> warnings;
  const GltfFaceView front = gltf_face_view(*t.gltf, t.face, 640, &warnings);
  for (const std::string& w : warnings) std::printf("clone: %s\n", w.c_str());
  Image shown = front.picture;
  const std::string ask = ": give its 68 landmarks with --target-landmarks FILE (vertices of mesh '" +
                          t.face.name + "' at rest, one index per line)";
  const std::string wrote = picture.empty() ? "" : " (front view written to " + picture + ")";
  PicturePoints points;
  try {
    cv::Mat rgba(shown.height, shown.width, CV_8UC4, shown.rgba.data()), bgr;
    cv::cvtColor(rgba, bgr, cv::COLOR_RGBA2BGR);
    points = photo_landmarks(bgr, "the front view of " + t.gltf_file, "", "dlib").cast<double>();
  } catch (const std::runtime_error& e) {
    if (!picture.empty()) write_png(shown, picture);
    throw std::runtime_error("no face found on the front view of '" + t.gltf_file + "'" + wrote + ask);
  }
  std::vector<int> landmarks;
  try {
    landmarks = cast_landmarks(front.seen, front.view, front.face, points);
  } catch (const std::runtime_error& e) {
    if (!picture.empty()) write_png(shown, picture);
    throw std::runtime_error(t.gltf_file + ": the face found on its front view" + wrote +
                             " is not on mesh '" + t.face.name + "' (" + e.what() + ")" + ask);
  }
  if (!picture.empty()) {  // dlib's points green, the vertices they were cast onto red
    for (int k = 0; k < 68; ++k) draw_dot(shown, points(k, 0), points(k, 1), 1.5, {40, 200, 40});
    for (int v : landmarks) {
      const Eigen::Vector3d p = front.view.project(t.face.rest.positions.row(v).transpose());
      draw_dot(shown, p.x(), p.y(), 2.5, {230, 30, 30});
    }
    write_png(shown, picture);
  }
  return landmarks;
}

CloneTarget load_gltf_target(const std::string& file, const std::string& target_mesh,
                             std::vector<int> landmarks, const std::string& picture) {
  CloneTarget t;
  t.gltf = std::make_shared<GltfScene>(load_gltf_scene(file));
  t.gltf_file = file;
  t.face = find_gltf_face(*t.gltf, target_mesh);
  std::printf("clone: face mesh '%s' of %s (%d vertices): %s\n", t.face.name.c_str(), file.c_str(),
              t.face.rest.vertex_count(), t.face.reason.c_str());
  t.mesh = t.face.rest;
  t.path = file;
  t.name = fs::path(file).stem().string();
  std::vector<std::string> warnings;
  t.texture = gltf_face_rig(*t.gltf, t.face, &warnings).texture;
  if (landmarks.empty()) {
    landmarks = front_view_landmarks(t, picture);
    t.landmarks_from = "found by dlib on the front view, cast onto the mesh";
  }
  t.mesh.features = std::move(landmarks);
  return t;
}

}  // namespace

BlendshapeRig load_rig_argument(const std::string& arg, const std::optional<std::string>& data) {
  if (named_asset(arg) == NamedAsset::builtin_human) return builtin_human_rig(0);
  if (named_asset(arg) == NamedAsset::builtin_cartoon) return builtin_cartoon_rig();
  std::string folder = data_asset_folder(arg, data);
  if (folder.empty()) folder = arg;
  if (is_avatar_folder(folder)) return load_avatar(folder);
  if (fs::is_regular_file(fs::path(folder) / "head_skin.obj")) return load_ict_pack(folder);
  if (fs::is_regular_file(fs::path(folder) / "base.obj")) {
    BlendshapeRig rig = load_jeeliz_set(folder);
    const std::string base = (fs::path(folder) / "base.obj").string();
    if (auto known = known_landmarks(rig.neutral, base, annotations_folder())) {
      rig.neutral.features = *known;
    } else {
      throw std::runtime_error("no landmarks for the rig '" + folder +
                               "': the project has no annotation of its base.obj (position hash " +
                               position_hash(rig.neutral.positions) + "); make one with `toonface annotate`");
    }
    check_landmarks(rig.neutral.features, rig.vertex_count(), "landmarks of " + base);
    return rig;
  }
  throw std::runtime_error("unknown rig '" + arg +
                           "': use ict, builtin-human, builtin-cartoon, a jeeliz name (boy, ...), an avatar "
                           "folder (avatar.json), an ICT pack folder or a jeeliz set folder");
}

CloneTarget load_clone_target(const std::string& arg, const std::optional<std::string>& data,
                              const std::string& landmarks_flag, const std::string& target_mesh,
                              const std::string& picture) {
  CloneTarget t;
  std::string where = data_asset_folder(arg, data);
  if (where.empty()) where = arg;
  const NamedAsset asset = named_asset(arg);
  const bool builtin =
      asset == NamedAsset::builtin_human || asset == NamedAsset::builtin_cartoon;  // know their landmarks
  if (!builtin && !fs::exists(where)) throw std::runtime_error("target '" + arg + "' does not exist");
  const std::vector<int> given = landmarks_flag.empty() ? std::vector<int>{} : read_landmarks(landmarks_flag);
  const std::string gltf_folder_file = gltf_avatar_file(where);
  if (is_gltf_file(where) || !gltf_folder_file.empty()) {
    std::vector<int> landmarks = given;
    std::string mesh = target_mesh;
    if (!gltf_folder_file.empty()) {  // cloned before: its face mesh and landmarks
      const GltfAvatarFace entry = gltf_avatar_face(where);
      if (mesh.empty()) mesh = "mesh " + std::to_string(entry.mesh);
      if (landmarks.empty() && target_mesh.empty()) landmarks = entry.landmarks;
    }
    t = load_gltf_target(gltf_folder_file.empty() ? where : gltf_folder_file, mesh, landmarks, picture);
    if (t.landmarks_from.empty())
      t.landmarks_from = given.empty() ? "from avatar.json" : "from " + landmarks_flag;
    check_landmarks(t.mesh.features, t.mesh.vertex_count(), "target landmarks");
    return t;
  }
  if (!target_mesh.empty())
    throw std::runtime_error("--target-mesh " + target_mesh + ": only for a glTF / VRM target, not '" + arg +
                             "'");
  if (is_avatar_folder(where)) {
    BlendshapeRig rig = load_avatar(where);
    t.mesh = rig.neutral;
    t.texture = rig.texture;
    t.path = where;
    t.name = rig.name;
  } else if (fs::is_regular_file(fs::path(where) / "avatar.obj")) {
    // A `toonface build-avatar` folder: avatar.obj, avatar_landmarks.txt, texture.png.
    const fs::path dir(where);
    t.path = (dir / "avatar.obj").string();
    t.mesh = read_mesh(t.path);
    if (fs::is_regular_file(dir / "avatar_landmarks.txt"))
      t.mesh.features = read_landmarks((dir / "avatar_landmarks.txt").string());
    if (fs::is_regular_file(dir / "texture.png"))
      t.texture = toonface::read_image((dir / "texture.png").string());
    t.name = fs::absolute(dir).lexically_normal().filename().string();
    if (t.name.empty()) t.name = "avatar";
  } else {
    LoadedMesh m = load_mesh_argument(where);
    t.mesh = std::move(m.mesh);
    t.texture = std::move(m.texture);
    t.path = m.path;
    const fs::path p(m.path);
    t.name = p.filename() == "base.obj" || p.filename() == "head_skin.obj"
                 ? p.parent_path().filename().string()
                 : p.stem().string();
    if (!builtin) t.mesh.features.clear();
  }
  if (!given.empty()) t.mesh.features = given;
  if (t.mesh.features.empty()) t.mesh.features = required_landmarks(t.mesh, t.path);
  check_landmarks(t.mesh.features, t.mesh.vertex_count(), "target landmarks");
  return t;
}

Cartoon load_cartoon_argument(const std::string& which, const std::optional<std::string>& data) {
  Cartoon c;
  auto builtin = [&] {
    c.rig = builtin_cartoon_rig();
    c.name = c.rig.name;
  };
  auto from_path = [&](const std::string& path) {
    std::string mesh_path = path;
    if (fs::is_regular_file(fs::path(path) / "base.obj")) {
      c.rig = load_jeeliz_set(path);
      mesh_path = (fs::path(path) / "base.obj").string();
    } else {
      LoadedMesh m = load_mesh_argument(path);
      c.rig.name = path;
      c.rig.neutral = m.mesh;
      c.rig.texture = m.texture;
      mesh_path = m.path;
    }
    c.name = path;
    if (c.rig.neutral.features.size() != 68) {
      std::optional<std::vector<int>> known = known_landmarks(c.rig.neutral, mesh_path, annotations_folder());
      if (!known || known->size() != 68)
        throw std::runtime_error("cartoon '" + path +
                                 "' has no 68-point landmarks: the project has no annotation " +
                                 "of it (position hash " + position_hash(c.rig.neutral.positions) +
                                 "); make one with `toonface annotate`");
      c.rig.neutral.features = *known;
    }
  };
  if (which == "default") {
    if (data && fs::is_regular_file(*data + "/meshes/jeeliz/boy/base.obj"))
      from_path(*data + "/meshes/jeeliz/boy");
    else
      builtin();
  } else if (which == "builtin" || named_asset(which) == NamedAsset::builtin_cartoon) {
    builtin();
  } else if (fs::exists(which)) {
    from_path(which);
  } else if (const std::string folder = data_asset_folder(which, data); !folder.empty()) {
    from_path(folder);
  } else {
    throw std::invalid_argument("unknown cartoon '" + which +
                                "': use default, builtin, a jeeliz name (boy, ...) or a folder/mesh file");
  }
  return c;
}

}  // namespace toonface::cli
