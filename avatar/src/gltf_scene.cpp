#include <avatar/gltf_scene.h>

#include "gltf_accessors.h"
#include "gltf_meshopt.h"
#include "gltf_vrm.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <stdexcept>

namespace fs = std::filesystem;

namespace toonface {

namespace {

constexpr std::size_t kMaxFileBytes = std::size_t{1} << 31;

// tinygltf hands images to this callback: kept encoded (decoding 20 textures is the renderer's choice).
bool keep_encoded(tinygltf::Image* image, const int, std::string*, std::string*, int, int,
                  const unsigned char* bytes, int size, void*) {
  image->image.assign(bytes, bytes + std::max(size, 0));
  image->as_is = true;
  return true;
}

Eigen::Matrix4d local_matrix(const tinygltf::Node& n, const std::string& what) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  if (n.matrix.size() == 16) {
    for (int k = 0; k < 16; ++k) m(k % 4, k / 4) = n.matrix[std::size_t(k)];  // column-major
  } else {
    Eigen::Affine3d t = Eigen::Affine3d::Identity();
    if (n.translation.size() == 3)
      t.translate(Eigen::Vector3d(n.translation[0], n.translation[1], n.translation[2]));
    if (n.rotation.size() == 4) {
      Eigen::Quaterniond q(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]);  // file: x y z w
      if (!(q.norm() > 1e-12)) throw std::runtime_error(what + ": zero rotation quaternion");
      t.rotate(q.normalized());
    }
    if (n.scale.size() == 3) t.scale(Eigen::Vector3d(n.scale[0], n.scale[1], n.scale[2]));
    m = t.matrix();
  }
  if (!m.allFinite()) throw std::runtime_error(what + ": non-finite transform");
  return m;
}

Triangles triangle_list(const std::vector<std::uint32_t>& idx, int mode, int vertices,
                        const std::string& what) {
  for (std::uint32_t i : idx)
    if (i >= static_cast<std::uint32_t>(vertices))
      throw std::runtime_error(what + ": index " + std::to_string(i) + " outside the " +
                               std::to_string(vertices) + " vertices");
  std::vector<int> out;
  if (mode == TINYGLTF_MODE_TRIANGLES) {
    out.assign(idx.begin(), idx.end() - idx.size() % 3);
  } else {  // strip or fan: triangle k from corners k..k+2 (strip alternates winding) or 0, k+1, k+2
    for (std::size_t k = 0; k + 2 < idx.size(); ++k) {
      const bool odd = k % 2 == 1;
      const std::uint32_t a = mode == TINYGLTF_MODE_TRIANGLE_FAN ? idx[0] : idx[k];
      std::uint32_t b = idx[k + 1], c = idx[k + 2];
      if (mode == TINYGLTF_MODE_TRIANGLE_STRIP && odd) std::swap(b, c);
      if (a == b || b == c || a == c) continue;  // degenerate joins
      out.insert(out.end(), {int(a), int(b), int(c)});
    }
  }
  Triangles t(static_cast<Eigen::Index>(out.size() / 3), 3);
  std::copy(out.begin(), out.end(), t.data());
  return t;
}

void read_primitive(const tinygltf::Model& model, const tinygltf::Primitive& p, int node, int mesh,
                    const std::string& what, GltfScene& scene) {
  GltfPrimitive out;
  out.node = node;
  out.mesh = mesh;
  out.material = p.material;
  if (p.material >= static_cast<int>(model.materials.size()))
    throw std::runtime_error(what + ": no such material");
  const auto attribute = [&](const char* name) {
    auto it = p.attributes.find(name);
    return it == p.attributes.end() ? -1 : it->second;
  };
  const int position = attribute("POSITION");
  if (position < 0) throw std::runtime_error(what + ": no POSITION");
  out.positions = gltf::read_numbers(model, position, 3, what + " POSITION");
  const Eigen::Index n = out.positions.rows();
  const auto same_count = [&](Eigen::Index rows, const char* name) {
    if (rows != n) throw std::runtime_error(what + ": " + name + " count differs from POSITION");
  };
  if (int a = attribute("NORMAL"); a >= 0) {
    out.normals = gltf::read_numbers(model, a, 3, what + " NORMAL");
    same_count(out.normals.rows(), "NORMAL");
  }
  if (int a = attribute("TEXCOORD_0"); a >= 0) {
    out.uvs = gltf::read_numbers(model, a, 2, what + " TEXCOORD_0");
    same_count(out.uvs.rows(), "TEXCOORD_0");
  }
  const int joints = attribute("JOINTS_0"), weights = attribute("WEIGHTS_0");
  if ((joints >= 0) != (weights >= 0))
    throw std::runtime_error(what + ": JOINTS_0 without WEIGHTS_0 or back");
  if (joints >= 0) {
    const std::vector<std::uint32_t> j = gltf::read_unsigned(model, joints, 4, what + " JOINTS_0");
    out.weights = gltf::read_numbers(model, weights, 4, what + " WEIGHTS_0");
    same_count(static_cast<Eigen::Index>(j.size() / 4), "JOINTS_0");
    same_count(out.weights.rows(), "WEIGHTS_0");
    out.joints.resize(n, 4);
    for (std::size_t k = 0; k < j.size(); ++k)
      out.joints.data()[k] = j[k] > 65535 ? 65535 : static_cast<int>(j[k]);  // checked against the skin later
  }
  std::vector<std::uint32_t> idx;
  if (p.indices >= 0) {
    idx = gltf::read_unsigned(model, p.indices, 1, what + " indices");
  } else {
    idx.resize(static_cast<std::size_t>(n));
    for (std::size_t k = 0; k < idx.size(); ++k) idx[k] = static_cast<std::uint32_t>(k);
  }
  out.triangles =
      triangle_list(idx, p.mode < 0 ? TINYGLTF_MODE_TRIANGLES : p.mode, static_cast<int>(n), what);
  for (std::size_t t = 0; t < p.targets.size(); ++t) {
    GltfMorphTarget target;
    const std::string tw = what + " target " + std::to_string(t);
    auto pos = p.targets[t].find("POSITION");
    target.positions = pos == p.targets[t].end()
                           ? Points::Zero(n, 3)
                           : Points(gltf::read_numbers(model, pos->second, 3, tw + " POSITION"));
    same_count(target.positions.rows(), "a morph target's POSITION");
    if (auto nor = p.targets[t].find("NORMAL"); nor != p.targets[t].end()) {
      target.normals = gltf::read_numbers(model, nor->second, 3, tw + " NORMAL");
      same_count(target.normals.rows(), "a morph target's NORMAL");
    }
    out.targets.push_back(std::move(target));
  }
  scene.primitives.push_back(std::move(out));
}

void read_materials(const tinygltf::Model& model, GltfScene& scene) {
  for (const tinygltf::Material& m : model.materials) {
    GltfMaterial out;
    out.name = m.name;
    const std::vector<double>& c = m.pbrMetallicRoughness.baseColorFactor;
    if (c.size() == 4) out.base_color = Eigen::Vector4d(c[0], c[1], c[2], c[3]);
    if (!out.base_color.allFinite()) out.base_color = Eigen::Vector4d::Ones();
    const tinygltf::TextureInfo& t = m.pbrMetallicRoughness.baseColorTexture;
    if (t.index >= 0 && t.index < static_cast<int>(model.textures.size())) {
      const tinygltf::Texture& texture = model.textures[std::size_t(t.index)];
      int source = texture.source;
      if (auto webp = texture.extensions.find("EXT_texture_webp"); webp != texture.extensions.end() &&
                                                                   webp->second.Has("source") &&
                                                                   webp->second.Get("source").IsNumber())
        source = webp->second.Get("source").GetNumberAsInt();  // preferred: the fallback may be absent
      if (source >= 0 && source < static_cast<int>(model.images.size()))
        out.base_color_image = source;
      else if (!texture.extensions.empty())
        scene.warnings.push_back("material '" + m.name + "': its texture's image is only in an extension (" +
                                 texture.extensions.begin()->first + "): drawn without");
      if (texture.sampler >= 0 && texture.sampler < static_cast<int>(model.samplers.size()))
        out.wrap_repeat = model.samplers[std::size_t(texture.sampler)].wrapS == TINYGLTF_TEXTURE_WRAP_REPEAT;
      out.base_color_uv_set = t.texCoord;
      if (auto tt = t.extensions.find("KHR_texture_transform"); tt != t.extensions.end()) {
        const tinygltf::Value& v = tt->second;
        const auto pair = [&](const char* key, Eigen::Vector2d& out2) {
          if (!v.Has(key) || !v.Get(key).IsArray() || v.Get(key).ArrayLen() != 2) return;
          for (int k = 0; k < 2; ++k)
            if (v.Get(key).Get(k).IsNumber()) out2[k] = v.Get(key).Get(k).GetNumberAsDouble();
        };
        pair("offset", out.uv_offset);
        pair("scale", out.uv_scale);
        if (v.Has("rotation") && v.Get("rotation").IsNumber())
          out.uv_rotation = v.Get("rotation").GetNumberAsDouble();
        if (!out.uv_offset.allFinite() || !out.uv_scale.allFinite() || !std::isfinite(out.uv_rotation))
          out.uv_offset = {0, 0}, out.uv_scale = {1, 1}, out.uv_rotation = 0;
      }
    }
    out.alpha_mode = m.alphaMode == "MASK"    ? GltfAlphaMode::mask
                     : m.alphaMode == "BLEND" ? GltfAlphaMode::blend
                                              : GltfAlphaMode::opaque;
    out.alpha_cutoff = std::isfinite(m.alphaCutoff) ? m.alphaCutoff : 0.5;
    out.double_sided = m.doubleSided;
    if (m.emissiveFactor.size() == 3)
      out.emissive = Eigen::Vector3d(m.emissiveFactor[0], m.emissiveFactor[1], m.emissiveFactor[2]);
    out.unlit = m.extensions.count("KHR_materials_unlit") > 0;
    out.mtoon = m.extensions.count("VRMC_materials_mtoon") > 0;
    scene.materials.push_back(std::move(out));
  }
}

void read_images(const tinygltf::Model& model, const std::string& base_dir, GltfScene& scene) {
  for (const tinygltf::Image& im : model.images) {
    GltfImage out;
    out.name = im.name;
    out.mime_type = im.mimeType;
    if (!im.image.empty()) {
      out.bytes.assign(im.image.begin(), im.image.end());
    } else if (!im.uri.empty() && im.uri.rfind("data:", 0) != 0 && !base_dir.empty()) {
      const fs::path file = fs::path(base_dir) / im.uri;
      std::ifstream in(file, std::ios::binary);
      if (in)
        out.bytes.assign(std::istreambuf_iterator<char>(in), {});
      else
        scene.warnings.push_back("image '" + im.uri + "' cannot be read: drawn without it");
    }
    if (out.mime_type.empty()) {
      const std::string uri = im.uri;
      out.mime_type = uri.size() > 4 && uri.substr(uri.size() - 4) == ".png" ? "image/png" : "image/jpeg";
    }
    scene.images.push_back(std::move(out));
  }
}

void read_skins(const tinygltf::Model& model, const std::string& name, GltfScene& scene) {
  for (std::size_t s = 0; s < model.skins.size(); ++s) {
    const tinygltf::Skin& skin = model.skins[s];
    const std::string what = name + ": skin " + std::to_string(s);
    GltfSkin out;
    out.name = skin.name;
    for (int j : skin.joints) {
      if (j < 0 || j >= static_cast<int>(model.nodes.size()))
        throw std::runtime_error(what + ": joint node " + std::to_string(j) + " does not exist");
      out.joints.push_back(j);
    }
    out.inverse_bind.assign(out.joints.size(), Eigen::Matrix4d::Identity());
    if (skin.inverseBindMatrices >= 0) {
      const auto m = gltf::read_numbers(model, skin.inverseBindMatrices, 16, what + " inverse bind matrices");
      if (m.rows() < static_cast<Eigen::Index>(out.joints.size()))
        throw std::runtime_error(what + ": fewer inverse bind matrices than joints");
      for (std::size_t j = 0; j < out.joints.size(); ++j)
        for (int k = 0; k < 16; ++k) out.inverse_bind[j](k % 4, k / 4) = m(Eigen::Index(j), k);
    }
    scene.skins.push_back(std::move(out));
  }
}

// Every node with its parent; a child of two parents is an error (nodes of a cycle have no root, so the
// scene's traversal never reaches them).
void read_nodes(const tinygltf::Model& model, const std::string& name, GltfScene& scene) {
  scene.nodes.resize(model.nodes.size());
  for (std::size_t i = 0; i < model.nodes.size(); ++i) {
    const tinygltf::Node& n = model.nodes[i];
    GltfNode& out = scene.nodes[i];
    out.name = n.name;
    out.local = local_matrix(n, name + ": node " + std::to_string(i));
    out.mesh = n.mesh >= 0 && n.mesh < static_cast<int>(model.meshes.size()) ? n.mesh : -1;
    out.skin = n.skin >= 0 && n.skin < static_cast<int>(model.skins.size()) ? n.skin : -1;
    for (int c : n.children) {
      if (c < 0 || c >= static_cast<int>(model.nodes.size()))
        throw std::runtime_error(name + ": node " + std::to_string(i) + " has a child that does not exist");
      if (scene.nodes[std::size_t(c)].parent >= 0 || c == int(i))
        throw std::runtime_error(name + ": node " + std::to_string(c) + " has two parents");
      scene.nodes[std::size_t(c)].parent = static_cast<int>(i);
    }
  }
}

// tinygltf hands an image's bufferView bytes to the loader without checking that the view fits its buffer:
// checked here first, against the buffer's byteLength and, for a .glb's own buffer, the BIN chunk.
void check_image_views(const nlohmann::json& j, const std::vector<std::uint8_t>& bytes, bool binary,
                       const std::string& name) {
  const auto images = j.find("images"), views = j.find("bufferViews"), buffers = j.find("buffers");
  if (images == j.end() || !images->is_array()) return;
  std::uint64_t bin = 0;
  if (binary && bytes.size() >= 28) {
    std::uint32_t json_length = 0, bin_length = 0;
    std::memcpy(&json_length, bytes.data() + 12, 4);
    const std::uint64_t at = 20 + std::uint64_t(json_length);
    if (at + 8 <= bytes.size()) std::memcpy(&bin_length, bytes.data() + at, 4);
    bin = std::min<std::uint64_t>(bin_length, bytes.size() - std::min<std::uint64_t>(bytes.size(), at + 8));
  }
  auto number = [](const nlohmann::json& o, const char* key) -> std::int64_t {
    const auto it = o.find(key);
    return it != o.end() && it->is_number_integer() ? it->get<std::int64_t>() : 0;
  };
  for (std::size_t i = 0; i < images->size(); ++i) {
    const nlohmann::json& im = (*images)[i];
    if (!im.is_object() || !im.contains("bufferView")) continue;
    const std::string what = name + ": image " + std::to_string(i) + "'s bufferView";
    const std::int64_t v = number(im, "bufferView");
    if (views == j.end() || !views->is_array() || v < 0 || std::size_t(v) >= views->size() ||
        !(*views)[std::size_t(v)].is_object())
      throw std::runtime_error(what + " does not exist");
    const nlohmann::json& view = (*views)[std::size_t(v)];
    const std::int64_t b = number(view, "buffer"), offset = number(view, "byteOffset"),
                       length = number(view, "byteLength");
    if (buffers == j.end() || !buffers->is_array() || b < 0 || std::size_t(b) >= buffers->size() ||
        !(*buffers)[std::size_t(b)].is_object())
      throw std::runtime_error(what + " names a buffer that does not exist");
    const nlohmann::json& buffer = (*buffers)[std::size_t(b)];
    std::int64_t size = number(buffer, "byteLength");
    if (binary && b == 0 && !buffer.contains("uri")) size = std::min<std::int64_t>(size, std::int64_t(bin));
    if (offset < 0 || length < 0 || offset > size || length > size - offset)
      throw std::runtime_error(what + " (bytes " + std::to_string(offset) + " + " + std::to_string(length) +
                               ") is past its buffer (" + std::to_string(size) + " bytes)");
  }
}

}  // namespace

bool gltf_extension_supported(const std::string& e) {
  static const std::set<std::string> supported = {"KHR_mesh_quantization", "KHR_materials_unlit",
                                                  "KHR_texture_transform", "KHR_materials_emissive_strength",
                                                  "EXT_texture_webp",      "EXT_meshopt_compression"};
  return supported.count(e) > 0;
}

GltfScene load_gltf_scene(const std::vector<std::uint8_t>& bytes, const std::string& name,
                          const std::string& base_dir) {
  GltfScene scene;
  scene.path = name;
  const bool binary = bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0;
  // The JSON first: required extensions and VRM are read from it before tinygltf touches buffers.
  const nlohmann::json json = gltf::json_chunk(bytes, binary, name);
  gltf::read_extension_lists(json, scene);
  for (const std::string& e : scene.extensions_required)
    if (!gltf_extension_supported(e))
      throw std::runtime_error(
          name + ": needs the glTF extension " + e + ", which toonface does not support" +
          // gltfpack -cz and -ce khr write it with a vertex codec newer than Debian's libmeshoptimizer.
          (e == "KHR_meshopt_compression" ? " (gltfpack -cc writes EXT_meshopt_compression, which it does)"
                                          : ""));

  check_image_views(json, bytes, binary, name);

  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(keep_encoded, nullptr);
  loader.SetStoreOriginalJSONForExtrasAndExtensions(false);
  std::string err, warn;
  // EXT_meshopt_compression's fallback buffers hold no data: tinygltf gets the file without them.
  const std::vector<std::uint8_t> repacked = gltf::without_meshopt_fallbacks(json, bytes, binary, name);
  const std::vector<std::uint8_t>& input = repacked.empty() ? bytes : repacked;
  const auto* data = reinterpret_cast<const unsigned char*>(input.data());
  const unsigned int size = static_cast<unsigned int>(input.size());
  const bool ok = binary ? loader.LoadBinaryFromMemory(&model, &err, &warn, data, size, base_dir)
                         : loader.LoadASCIIFromString(&model, &err, &warn,
                                                      reinterpret_cast<const char*>(data), size, base_dir);
  if (!ok) {
    std::replace(err.begin(), err.end(), '\n', ' ');
    while (!err.empty() && err.back() == ' ') err.pop_back();
    throw std::runtime_error("cannot read '" + name + "' as glTF: " + (err.empty() ? "unknown error" : err));
  }
  gltf::decode_meshopt_views(json, binary, model, name);  // before any accessor is read
  scene.generator = model.asset.generator;
  read_nodes(model, name, scene);
  read_skins(model, name, scene);
  read_materials(model, scene);
  read_images(model, base_dir, scene);
  for (std::size_t i = 0; i < model.meshes.size(); ++i) {
    const tinygltf::Mesh& m = model.meshes[i];
    GltfMesh out;
    out.name = m.name;
    std::size_t targets = m.primitives.empty() ? 0 : m.primitives[0].targets.size();
    std::vector<std::string> names = gltf::target_names(json, i);
    for (std::size_t t = 0; t < targets; ++t)
      out.target_names.push_back(t < names.size() && !names[t].empty() ? names[t]
                                                                       : "target " + std::to_string(t));
    scene.meshes.push_back(std::move(out));
  }

  // The default scene's roots, then every node below them (parents before children) with its world.
  std::vector<int> roots;
  const int s = model.defaultScene >= 0 ? model.defaultScene : 0;
  if (s < static_cast<int>(model.scenes.size()))
    roots = model.scenes[std::size_t(s)].nodes;
  else
    for (std::size_t i = 0; i < scene.nodes.size(); ++i)
      if (scene.nodes[i].parent < 0) roots.push_back(int(i));
  std::vector<int>& order = scene.node_order;
  std::vector<char> seen(scene.nodes.size(), 0);
  for (int r : roots) {
    if (r < 0 || r >= static_cast<int>(scene.nodes.size()) || seen[std::size_t(r)]) continue;
    std::vector<int> stack{r};
    while (!stack.empty()) {
      const int i = stack.back();
      stack.pop_back();
      if (seen[std::size_t(i)]) continue;
      seen[std::size_t(i)] = 1;
      order.push_back(i);
      GltfNode& n = scene.nodes[std::size_t(i)];
      n.world = n.parent >= 0 ? scene.nodes[std::size_t(n.parent)].world * n.local : n.local;
      for (int c : model.nodes[std::size_t(i)].children) stack.push_back(c);
    }
  }
  for (int i : order) {
    const GltfNode& n = scene.nodes[std::size_t(i)];
    if (n.mesh < 0) continue;
    const tinygltf::Mesh& m = model.meshes[std::size_t(n.mesh)];
    for (std::size_t p = 0; p < m.primitives.size(); ++p) {
      const std::string what = name + ": mesh '" + m.name + "' primitive " + std::to_string(p);
      const int mode = m.primitives[p].mode < 0 ? TINYGLTF_MODE_TRIANGLES : m.primitives[p].mode;
      if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP &&
          mode != TINYGLTF_MODE_TRIANGLE_FAN) {
        scene.warnings.push_back(what + ": points or lines, not drawn");
        continue;
      }
      if (m.primitives[p].targets.size() != scene.meshes[std::size_t(n.mesh)].target_names.size())
        throw std::runtime_error(what + ": another number of morph targets than the mesh's first primitive");
      read_primitive(model, m.primitives[p], i, n.mesh, what, scene);
      scene.primitives.back().primitive = static_cast<int>(p);
      const GltfPrimitive& added = scene.primitives.back();
      if (added.joints.rows() > 0) {
        if (n.skin < 0) {
          scene.warnings.push_back(what + ": has joints but its node has no skin: drawn unskinned");
        } else if (added.joints.maxCoeff() >=
                   static_cast<int>(scene.skins[std::size_t(n.skin)].joints.size())) {
          throw std::runtime_error(what + ": a joint index is outside its skin's " +
                                   std::to_string(scene.skins[std::size_t(n.skin)].joints.size()) +
                                   " joints");
        }
      }
    }
  }
  if (scene.primitives.empty()) throw std::runtime_error(name + ": no triangle mesh in the scene");
  gltf::read_vrm(json, scene);
  return scene;
}

GltfScene load_gltf_scene(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw std::runtime_error("cannot read '" + path + "': no such file");
  const auto size = fs::file_size(path, ec);
  if (ec || size > kMaxFileBytes)
    throw std::runtime_error("cannot read '" + path + "': too large or unreadable");
  std::ifstream in(path, std::ios::binary);
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(size));
  if (!in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size)))
    throw std::runtime_error("cannot read '" + path + "'");
  const std::string dir = fs::path(path).parent_path().string();
  return load_gltf_scene(bytes, path, dir.empty() ? "." : dir);
}

}  // namespace toonface
