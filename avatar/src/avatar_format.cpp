#include <avatar/arkit.h>
#include <avatar/avatar_format.h>
#include <avatar/mesh_io.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <stdexcept>

// tinygltf's implementation lives here; stb_image and stb_image_write are implemented in rig.cpp and
// preview.cpp, so only their declarations are included.
#define TINYGLTF_IMPLEMENTATION
#include "tiny_gltf_include.h"

#include "gltf_accessors.h"

namespace fs = std::filesystem;

namespace toonface {

namespace {

constexpr const char* kGlbName = "avatar.glb";
constexpr const char* kJsonName = "avatar.json";

// avatar.json in \p folder. \throw std::runtime_error if it cannot be written.
void write_avatar_json(const std::string& folder, const nlohmann::json& j) {
  const std::string json_path = (fs::path(folder) / kJsonName).string();
  std::ofstream out(json_path);
  out << j.dump(2) << "\n";
  if (!out) throw std::runtime_error("cannot write '" + json_path + "'");
}

/// Appends raw bytes to the buffer, 4-byte aligned, and returns the buffer view's index.
int add_view(tinygltf::Model& model, const void* data, size_t bytes, int target) {
  std::vector<unsigned char>& buf = model.buffers[0].data;
  while (buf.size() % 4) buf.push_back(0);
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = buf.size();
  view.byteLength = bytes;
  view.target = target;
  const auto* p = static_cast<const unsigned char*>(data);
  buf.insert(buf.end(), p, p + bytes);
  model.bufferViews.push_back(view);
  return static_cast<int>(model.bufferViews.size()) - 1;
}

/// A float accessor of \p columns components per row (with min/max, which POSITION requires).
template <class Matrix>
int add_float_accessor(tinygltf::Model& model, const Matrix& values, int type, bool bounds) {
  const Eigen::Index rows = values.rows(), cols = values.cols();
  std::vector<float> data(static_cast<size_t>(rows * cols));
  std::vector<double> lo(cols, 0.0), hi(cols, 0.0);
  for (Eigen::Index r = 0; r < rows; ++r)
    for (Eigen::Index c = 0; c < cols; ++c) {
      const auto f = static_cast<float>(values(r, c));
      data[static_cast<size_t>(r * cols + c)] = f;
      if (r == 0 || f < lo[c]) lo[c] = f;
      if (r == 0 || f > hi[c]) hi[c] = f;
    }
  tinygltf::Accessor acc;
  acc.bufferView = add_view(model, data.data(), data.size() * sizeof(float), TINYGLTF_TARGET_ARRAY_BUFFER);
  acc.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
  acc.count = static_cast<size_t>(rows);
  acc.type = type;
  if (bounds) {
    acc.minValues = lo;
    acc.maxValues = hi;
  }
  model.accessors.push_back(acc);
  return static_cast<int>(model.accessors.size()) - 1;
}

/// Smooth normals across UV seams: computed on the welded surface.
Points seam_smooth_normals(const Mesh& mesh) {
  std::vector<int> to_welded;
  const Mesh welded = weld(mesh, 1e-7, &to_welded);
  const Points wn = vertex_normals(welded.positions, welded.triangles);
  Points n(mesh.vertex_count(), 3);
  for (int v = 0; v < mesh.vertex_count(); ++v) n.row(v) = wn.row(to_welded[v]);
  // glTF wants unit normals everywhere; isolated vertices get +z.
  for (int v = 0; v < mesh.vertex_count(); ++v)
    if (n.row(v).squaredNorm() < 0.5) n.row(v) = Eigen::RowVector3d(0, 0, 1);
  return n;
}

extern "C" void append_bytes(void* context, void* data, int size) {
  auto* out = static_cast<std::vector<unsigned char>*>(context);
  const auto* p = static_cast<const unsigned char*>(data);
  out->insert(out->end(), p, p + size);
}

}  // namespace

std::vector<std::string> export_shape_names(const ShapeSet& expressions) {
  std::vector<std::string> arkit(expressions.names.size());
  std::map<std::string, int> uses;
  for (size_t i = 0; i < arkit.size(); ++i) {
    arkit[i] = arkit_from_ict(expressions.names[i]);
    if (!arkit[i].empty()) ++uses[arkit[i]];
  }
  std::vector<std::string> out(arkit.size());
  std::set<std::string> taken;
  for (size_t i = 0; i < arkit.size(); ++i) {
    out[i] = !arkit[i].empty() && uses[arkit[i]] == 1 ? arkit[i] : expressions.names[i];
    if (!taken.insert(out[i]).second)
      throw std::invalid_argument("two expressions are both named '" + out[i] + "'");
  }
  return out;
}

ShapeSet gltf_export_shapes(const ShapeSet& expressions) {
  ShapeSet out;
  for (int i = 0; i < expressions.size(); ++i) {
    const std::string arkit = arkit_from_ict(expressions.names[size_t(i)]);
    const std::string name = arkit.empty() ? expressions.names[size_t(i)] : arkit;
    if (const int at = out.find(name); at >= 0) {
      out.deltas[size_t(at)] += expressions.deltas[size_t(i)];
    } else {
      out.names.push_back(name);
      out.deltas.push_back(expressions.deltas[size_t(i)]);
    }
  }
  return out;
}

bool is_avatar_folder(const std::string& folder) { return fs::is_regular_file(fs::path(folder) / kJsonName); }

void write_glb(const BlendshapeRig& rig, const std::string& path) {
  validate(rig);
  const Mesh& mesh = rig.neutral;
  if (mesh.vertex_count() == 0 || mesh.triangle_count() == 0)
    throw std::invalid_argument("rig '" + rig.name + "' has an empty neutral mesh");
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "toonface";
  model.buffers.resize(1);

  tinygltf::Primitive prim;
  prim.mode = TINYGLTF_MODE_TRIANGLES;
  {
    std::vector<std::uint32_t> idx(static_cast<size_t>(mesh.triangle_count()) * 3);
    for (int t = 0; t < mesh.triangle_count(); ++t)
      for (int k = 0; k < 3; ++k)
        idx[3 * static_cast<size_t>(t) + k] = static_cast<std::uint32_t>(mesh.triangles(t, k));
    tinygltf::Accessor acc;
    acc.bufferView = add_view(model, idx.data(), idx.size() * 4, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
    acc.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
    acc.count = idx.size();
    acc.type = TINYGLTF_TYPE_SCALAR;
    model.accessors.push_back(acc);
    prim.indices = static_cast<int>(model.accessors.size()) - 1;
  }
  prim.attributes["POSITION"] = add_float_accessor(model, mesh.positions, TINYGLTF_TYPE_VEC3, true);
  prim.attributes["NORMAL"] = add_float_accessor(model, seam_smooth_normals(mesh), TINYGLTF_TYPE_VEC3, false);
  if (mesh.has_uvs()) {
    TexCoords uv = mesh.uvs;
    uv.col(1) = (1.0 - uv.col(1).array()).matrix();  // OBJ's origin is bottom-left, glTF's top-left
    prim.attributes["TEXCOORD_0"] = add_float_accessor(model, uv, TINYGLTF_TYPE_VEC2, false);
  }
  const std::vector<std::string> names = export_shape_names(rig.expressions);
  tinygltf::Value::Array target_names;
  tinygltf::Mesh gmesh;
  for (int i = 0; i < rig.expressions.size(); ++i) {
    std::map<std::string, int> target;
    target["POSITION"] = add_float_accessor(model, rig.expressions.deltas[i], TINYGLTF_TYPE_VEC3, true);
    prim.targets.push_back(target);
    target_names.emplace_back(names[i]);
    gmesh.weights.push_back(0.0);
  }

  tinygltf::Material material;
  material.name = "skin";
  material.doubleSided = true;
  material.pbrMetallicRoughness.metallicFactor = 0.0;
  material.pbrMetallicRoughness.roughnessFactor = 0.8;
  if (!rig.texture.empty() && mesh.has_uvs()) {
    std::vector<unsigned char> png;
    if (!stbi_write_png_to_func(append_bytes, &png, rig.texture.width, rig.texture.height, 4,
                                rig.texture.rgba.data(), rig.texture.width * 4))
      throw std::runtime_error("cannot encode the texture of rig '" + rig.name + "' as PNG");
    tinygltf::Image image;
    image.mimeType = "image/png";
    image.bufferView = add_view(model, png.data(), png.size(), 0);
    image.width = rig.texture.width;
    image.height = rig.texture.height;
    model.images.push_back(image);
    tinygltf::Sampler sampler;
    sampler.magFilter = TINYGLTF_TEXTURE_FILTER_LINEAR;
    sampler.minFilter = TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_LINEAR;
    model.samplers.push_back(sampler);
    tinygltf::Texture texture;
    texture.source = 0;
    texture.sampler = 0;
    model.textures.push_back(texture);
    material.pbrMetallicRoughness.baseColorTexture.index = 0;
  } else {
    material.pbrMetallicRoughness.baseColorFactor = {0.85, 0.78, 0.72, 1.0};
  }
  model.materials.push_back(material);
  prim.material = 0;

  gmesh.name = rig.name;
  gmesh.primitives.push_back(prim);
  tinygltf::Value::Object extras;
  extras["targetNames"] = tinygltf::Value(target_names);  // read by three.js and Blender
  gmesh.extras = tinygltf::Value(extras);
  model.meshes.push_back(gmesh);
  tinygltf::Node node;
  node.mesh = 0;
  node.name = rig.name;
  model.nodes.push_back(node);
  tinygltf::Scene scene;
  scene.nodes.push_back(0);
  model.scenes.push_back(scene);
  model.defaultScene = 0;
  model.buffers[0].data.resize((model.buffers[0].data.size() + 3) / 4 * 4, 0);

  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToFile(&model, path, true, true, false, true))
    throw std::runtime_error("cannot write '" + path + "'");
  if (!fs::is_regular_file(path)) throw std::runtime_error("cannot write '" + path + "'");
}

BlendshapeRig read_glb(const std::string& path) {
  if (!fs::is_regular_file(path)) throw std::runtime_error("cannot read '" + path + "': no such file");
  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  const bool binary = fs::path(path).extension() == ".glb";
  const bool ok = binary ? loader.LoadBinaryFromFile(&model, &err, &warn, path)
                         : loader.LoadASCIIFromFile(&model, &err, &warn, path);
  if (!ok) {
    while (!err.empty() && (err.back() == '\n' || err.back() == '\r')) err.pop_back();
    throw std::runtime_error("cannot read '" + path + "' as glTF: " + (err.empty() ? "unknown error" : err));
  }
  if (model.meshes.empty() || model.meshes[0].primitives.empty())
    throw std::runtime_error(path + ": no mesh");
  const tinygltf::Mesh& gmesh = model.meshes[0];
  const tinygltf::Primitive& prim = gmesh.primitives[0];
  if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != -1)
    throw std::runtime_error(path + ": the first primitive is not a triangle list");
  auto pos = prim.attributes.find("POSITION");
  if (pos == prim.attributes.end()) throw std::runtime_error(path + ": the mesh has no POSITION");

  BlendshapeRig rig;
  rig.name = gmesh.name.empty() ? fs::path(path).stem().string() : gmesh.name;
  rig.neutral.positions = gltf::read_numbers(model, pos->second, 3, path + ": POSITION");
  const int n = rig.neutral.vertex_count();
  if (auto uv = prim.attributes.find("TEXCOORD_0"); uv != prim.attributes.end()) {
    rig.neutral.uvs = gltf::read_numbers(model, uv->second, 2, path + ": TEXCOORD_0");
    if (rig.neutral.uvs.rows() != n)
      throw std::runtime_error(path + ": TEXCOORD_0 count differs from POSITION");
    rig.neutral.uvs.col(1) = (1.0 - rig.neutral.uvs.col(1).array()).matrix();
  }
  std::vector<std::uint32_t> idx;
  if (prim.indices >= 0) {
    idx = gltf::read_unsigned(model, prim.indices, 1, path + ": indices");
  } else {
    for (int v = 0; v < n; ++v) idx.push_back(static_cast<std::uint32_t>(v));
  }
  if (idx.empty() || idx.size() % 3) throw std::runtime_error(path + ": no triangles (or a partial one)");
  rig.neutral.triangles.resize(static_cast<Eigen::Index>(idx.size() / 3), 3);
  for (size_t i = 0; i < idx.size(); ++i) {
    if (idx[i] >= static_cast<std::uint32_t>(n))
      throw std::runtime_error(path + ": triangle index " + std::to_string(idx[i]) + " out of range");
    rig.neutral.triangles(static_cast<Eigen::Index>(i / 3), static_cast<Eigen::Index>(i % 3)) = int(idx[i]);
  }
  std::vector<std::string> names;
  if (gmesh.extras.Has("targetNames") && gmesh.extras.Get("targetNames").IsArray()) {
    const tinygltf::Value& a = gmesh.extras.Get("targetNames");
    for (size_t i = 0; i < a.ArrayLen(); ++i) names.push_back(a.Get(static_cast<int>(i)).Get<std::string>());
  }
  for (size_t t = 0; t < prim.targets.size(); ++t) {
    auto p = prim.targets[t].find("POSITION");
    const std::string name = t < names.size() ? names[t] : "target_" + std::to_string(t);
    Points d = Points::Zero(n, 3);
    if (p != prim.targets[t].end()) {
      d = gltf::read_numbers(model, p->second, 3, path + ": morph target '" + name + "'");
      if (d.rows() != n)
        throw std::runtime_error(path + ": morph target '" + name + "' has " + std::to_string(d.rows()) +
                                 " vertices, the mesh has " + std::to_string(n));
    }
    rig.expressions.names.push_back(name);
    rig.expressions.deltas.push_back(std::move(d));
  }
  if (prim.material >= 0 && prim.material < static_cast<int>(model.materials.size())) {
    const int tex = model.materials[prim.material].pbrMetallicRoughness.baseColorTexture.index;
    if (tex >= 0 && tex < static_cast<int>(model.textures.size())) {
      const int src = model.textures[tex].source;
      if (src >= 0 && src < static_cast<int>(model.images.size())) {
        const tinygltf::Image& im = model.images[src];
        if (im.bits == 8 && im.component >= 1 && im.component <= 4 && im.width > 0 && im.height > 0 &&
            im.image.size() == static_cast<size_t>(im.width) * im.height * im.component) {
          rig.texture.width = im.width;
          rig.texture.height = im.height;
          rig.texture.rgba.resize(static_cast<size_t>(im.width) * im.height * 4);
          for (size_t p = 0; p < static_cast<size_t>(im.width) * im.height; ++p) {
            const unsigned char* s = im.image.data() + p * im.component;
            unsigned char* o = rig.texture.rgba.data() + p * 4;
            if (im.component <= 2) {
              o[0] = o[1] = o[2] = s[0];
              o[3] = im.component == 2 ? s[1] : 255;
            } else {
              o[0] = s[0];
              o[1] = s[1];
              o[2] = s[2];
              o[3] = im.component == 4 ? s[3] : 255;
            }
          }
        }
      }
    }
  }
  validate(rig.neutral, path);
  validate(rig);
  return rig;
}

void save_avatar(const BlendshapeRig& rig, const std::string& folder, const AvatarInfo& info,
                 const AvatarSaveOptions& options) {
  validate(rig);
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (!fs::is_directory(folder))
    throw std::runtime_error("cannot make the avatar folder '" + folder + "'" +
                             (ec ? ": " + ec.message() : ""));
  write_glb(rig, (fs::path(folder) / kGlbName).string());
  nlohmann::json j;
  j["format"] = "toonface-avatar";
  j["version"] = 1;
  j["name"] = info.name.empty() ? rig.name : info.name;
  j["mesh"] = kGlbName;
  j["vertices"] = rig.vertex_count();
  j["landmarks"] = rig.neutral.features;
  j["shapes"] = export_shape_names(rig.expressions);
  j["source_shape_names"] = rig.expressions.names;
  j["source"] = info.source;
  j["parameters"] = info.parameters;
  write_avatar_json(folder, j);
  if (options.write_obj) {
    const fs::path obj = fs::path(folder) / "obj";
    fs::create_directories(obj, ec);
    Mesh m = rig.neutral;
    write_mesh(m, (obj / "neutral.obj").string());
    const std::vector<std::string> names = export_shape_names(rig.expressions);
    for (int i = 0; i < rig.expressions.size(); ++i) {
      m.positions = rig.neutral.positions + rig.expressions.deltas[i];
      write_mesh(m, (obj / (names[i] + ".obj")).string());
    }
  }
}

namespace {

nlohmann::json read_avatar_json(const std::string& folder) {
  const std::string json_path = (fs::path(folder) / kJsonName).string();
  if (!fs::is_regular_file(json_path))
    throw std::runtime_error("'" + folder + "' is not an avatar folder: no " + kJsonName);
  nlohmann::json j;
  try {
    std::ifstream in(json_path);
    j = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    throw std::runtime_error(json_path + ": not valid JSON (" + std::string(e.what()) + ")");
  }
  // Types checked before value(): a number where a string belongs would throw json's type_error.
  if (!j.is_object() || !j.contains("format") || j["format"] != "toonface-avatar")
    throw std::runtime_error(json_path + ": not a toonface avatar (\"format\" is not \"toonface-avatar\")");
  if (j.contains("mesh") && !j["mesh"].is_string())
    throw std::runtime_error(json_path + ": \"mesh\" is not a file name");
  if (j.contains("kind") && !j["kind"].is_string())
    throw std::runtime_error(json_path + ": \"kind\" is not a string");
  return j;
}

bool is_gltf_kind(const nlohmann::json& j) { return j.value("kind", std::string()) == "gltf"; }

}  // namespace

GltfEditResult save_gltf_avatar(const BlendshapeRig& rig, const GltfScene& scene, const GltfFace& face,
                                const std::string& input, const std::string& folder, const AvatarInfo& info) {
  validate(rig);
  if (rig.vertex_count() != face.rest.vertex_count())
    throw std::invalid_argument("rig '" + rig.name + "' has " + std::to_string(rig.vertex_count()) +
                                " vertices, the face mesh '" + face.name + "' " +
                                std::to_string(face.rest.vertex_count()));
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (!fs::is_directory(folder))
    throw std::runtime_error("cannot make the avatar folder '" + folder + "'" +
                             (ec ? ": " + ec.message() : ""));
  std::string ext = fs::path(input).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  const std::string file = ext == ".vrm" ? "avatar.vrm" : kGlbName;
  const ShapeSet shapes = gltf_export_shapes(rig.expressions);
  GltfEditResult result = write_gltf_targets(input, (fs::path(folder) / file).string(),
                                             face_target_edit(scene, face, shapes.names, shapes.deltas));
  nlohmann::json j;
  j["format"] = "toonface-avatar";
  j["version"] = 1;
  j["kind"] = "gltf";
  j["name"] = info.name.empty() ? rig.name : info.name;
  j["mesh"] = file;
  j["input"] = input;
  j["face_mesh"] = face.mesh;
  j["face_mesh_name"] = face.name;
  j["vertices"] = rig.vertex_count();
  j["landmarks"] = rig.neutral.features;
  j["shapes"] = shapes.names;
  j["source_shape_names"] = rig.expressions.names;
  j["source"] = info.source;
  j["parameters"] = info.parameters;
  write_avatar_json(folder, j);
  return result;
}

std::string gltf_avatar_file(const std::string& folder) {
  if (!is_avatar_folder(folder)) return "";
  const nlohmann::json j = read_avatar_json(folder);
  if (!is_gltf_kind(j)) return "";
  if (!j.contains("mesh"))
    throw std::runtime_error((fs::path(folder) / kJsonName).string() +
                             ": \"kind\": \"gltf\" without \"mesh\"");
  return (fs::path(folder) / j["mesh"].get<std::string>()).string();
}

GltfAvatarFace gltf_avatar_face(const std::string& folder) {
  const std::string json_path = (fs::path(folder) / kJsonName).string();
  const nlohmann::json j = read_avatar_json(folder);
  if (!is_gltf_kind(j)) throw std::runtime_error(json_path + ": not an avatar made from a glTF file");
  GltfAvatarFace out;
  if (!j.contains("face_mesh") || !j["face_mesh"].is_number_integer() || j["face_mesh"].get<int>() < 0)
    throw std::runtime_error(json_path + ": \"face_mesh\" is not a mesh index");
  out.mesh = j["face_mesh"].get<int>();
  try {
    if (j.contains("landmarks")) out.landmarks = j["landmarks"].get<std::vector<int>>();
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(json_path + ": \"landmarks\": " + e.what());
  }
  return out;
}

BlendshapeRig load_avatar(const std::string& folder, AvatarInfo* info) {
  const std::string json_path = (fs::path(folder) / kJsonName).string();
  const nlohmann::json j = read_avatar_json(folder);
  const std::string mesh = j.value("mesh", std::string(kGlbName));
  BlendshapeRig rig;
  if (is_gltf_kind(j)) {
    const GltfAvatarFace entry = gltf_avatar_face(folder);
    const GltfScene scene = load_gltf_scene((fs::path(folder) / mesh).string());
    if (std::size_t(entry.mesh) >= scene.meshes.size())
      throw std::runtime_error(json_path + ": \"face_mesh\" " + std::to_string(entry.mesh) +
                               " is not a mesh of " + mesh);
    rig = gltf_face_rig(scene, find_gltf_face(scene, "mesh " + std::to_string(entry.mesh)));
    if (j.contains("vertices") && j["vertices"] != rig.vertex_count())
      throw std::runtime_error(json_path + ": \"vertices\" differs from the face mesh's " +
                               std::to_string(rig.vertex_count()));
  } else {
    rig = read_glb((fs::path(folder) / mesh).string());
  }
  try {
    if (j.contains("name")) rig.name = j["name"].get<std::string>();
    if (j.contains("landmarks")) rig.neutral.features = j["landmarks"].get<std::vector<int>>();
    if (info) {
      info->name = rig.name;
      info->source = j.value("source", "");
      info->parameters.clear();
      if (j.contains("parameters"))
        for (auto& [k, v] : j["parameters"].items())
          info->parameters[k] = v.is_string() ? v.get<std::string>() : v.dump();
    }
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(json_path + ": " + e.what());
  }
  check_landmarks(rig.neutral.features, rig.vertex_count(), json_path + " landmarks");
  return rig;
}

}  // namespace toonface
