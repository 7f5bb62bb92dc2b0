// Morph targets put on one mesh of a user's glTF file, the rest kept (see gltf_edit.h). The JSON is
// edited with nlohmann's ordered_json rather than round-tripped through tinygltf's model: that keeps
// every member tinygltf does not model (and its key order), and the binary chunk is never re-packed.
#include <avatar/gltf_edit.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <stdexcept>

namespace fs = std::filesystem;

namespace toonface {

namespace {

using ojson = nlohmann::ordered_json;

constexpr std::uint32_t kJsonChunk = 0x4E4F534A, kBinChunk = 0x004E4942;
constexpr std::size_t kMaxBytes = std::size_t{1} << 31;

std::uint32_t u32(const std::vector<std::uint8_t>& b, std::size_t at) {
  std::uint32_t v = 0;
  std::memcpy(&v, b.data() + at, 4);
  return v;
}

void put_u32(std::vector<std::uint8_t>& b, std::uint32_t v) {
  const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
  b.insert(b.end(), p, p + 4);
}

class Editor {
 public:
  Editor(const std::string& name, const std::string& base_dir) : name_(name), base_dir_(base_dir) {}

  [[noreturn]] void fail(const std::string& what) const { throw std::runtime_error(name_ + ": " + what); }

  /// A non-negative integer member, or \p fallback when it is absent.
  std::int64_t index(const ojson& o, const char* key, const std::string& what,
                     std::int64_t fallback = -1) const {
    const auto it = o.find(key);
    if (it == o.end()) return fallback;
    if (!it->is_number_integer() || it->get<std::int64_t>() < 0)
      fail(what + ": \"" + key + "\" is not a non-negative integer");
    return it->get<std::int64_t>();
  }

  ojson& array(ojson& j, const char* key) const {
    if (!j.contains(key)) j[key] = ojson::array();
    if (!j[key].is_array()) fail(std::string("\"") + key + "\" is not an array");
    return j[key];
  }

  ojson& object_at(ojson& a, std::int64_t i, const std::string& what) const {
    if (!a.is_array() || i < 0 || std::size_t(i) >= a.size() || !a[std::size_t(i)].is_object())
      fail(what + " does not exist");
    return a[std::size_t(i)];
  }

  std::vector<std::uint8_t> uri_bytes(const std::string& uri, const std::string& what) const {
    if (uri.rfind("data:", 0) == 0) {
      const std::size_t comma = uri.find(',');
      if (comma == std::string::npos || uri.substr(0, comma).find(";base64") == std::string::npos)
        fail(what + ": a data: URI that is not base64");
      return base64(uri.substr(comma + 1), what);
    }
    if (base_dir_.empty())
      fail(what + ": refers to the file '" + uri + "', and no folder is given to find it in");
    std::string path;  // percent-decoded, as URIs are
    for (std::size_t i = 0; i < uri.size(); ++i) {
      if (uri[i] == '%' && i + 2 < uri.size() && std::isxdigit(uint8_t(uri[i + 1])) &&
          std::isxdigit(uint8_t(uri[i + 2]))) {
        path += char(std::stoi(uri.substr(i + 1, 2), nullptr, 16));
        i += 2;
      } else {
        path += uri[i];
      }
    }
    const fs::path file = fs::path(base_dir_) / path;
    std::error_code ec;
    const auto size = fs::file_size(file, ec);
    if (ec || size > kMaxBytes) fail(what + ": cannot read '" + file.string() + "'");
    std::ifstream in(file, std::ios::binary);
    std::vector<std::uint8_t> out(size);
    if (!in.read(reinterpret_cast<char*>(out.data()), std::streamsize(size)))
      fail(what + ": cannot read '" + file.string() + "'");
    return out;
  }

  std::vector<std::uint8_t> base64(const std::string& s, const std::string& what) const {
    std::vector<std::uint8_t> out;
    std::uint32_t acc = 0;
    int bits = 0;
    for (char c : s) {
      int v = c >= 'A' && c <= 'Z'   ? c - 'A'
              : c >= 'a' && c <= 'z' ? c - 'a' + 26
              : c >= '0' && c <= '9' ? c - '0' + 52
              : c == '+' || c == '-' ? 62
              : c == '/' || c == '_' ? 63
                                     : -1;
      if (c == '=') break;
      if (v < 0) fail(what + ": a data: URI with a character that is not base64");
      acc = (acc << 6) | std::uint32_t(v);
      bits += 6;
      if (bits >= 8) {
        bits -= 8;
        out.push_back(std::uint8_t((acc >> bits) & 0xFF));
      }
    }
    return out;
  }

  /// Appends \p bytes to the new binary buffer (aligned) and returns their offset.
  std::size_t append(const void* bytes, std::size_t size, std::size_t align) {
    while (bin_.size() % align) bin_.push_back(0);
    const std::size_t at = bin_.size();
    const auto* p = static_cast<const std::uint8_t*>(bytes);
    bin_.insert(bin_.end(), p, p + size);
    if (bin_.size() > kMaxBytes) fail("the new file would be over 2 GiB");
    return at;
  }

  int add_view(ojson& j, std::size_t offset, std::size_t length, int target) {
    ojson view = {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", length}};
    if (target) view["target"] = target;
    array(j, "bufferViews").push_back(std::move(view));
    return int(j["bufferViews"].size()) - 1;
  }

  void merge_buffers(ojson& j, const std::vector<std::uint8_t>* bin, GltfEditResult& result);
  void embed_images(ojson& j, GltfEditResult& result);
  void add_targets(ojson& j, const GltfTargetEdit& edit, GltfEditResult& result);
  std::vector<std::uint8_t> glb(ojson& j);

 private:
  int target_accessor(ojson& j, const Points& delta, std::int64_t count, const std::string& what);

  std::string name_, base_dir_;
  std::vector<std::uint8_t> bin_;
};

// The new buffer 0 is the .glb's binary chunk (unchanged, first) followed by every other buffer that holds
// data; buffers without data (meshopt fallbacks) follow it as they are.
void Editor::merge_buffers(ojson& j, const std::vector<std::uint8_t>* bin, GltfEditResult& result) {
  ojson& buffers = array(j, "buffers");
  std::vector<std::int64_t> new_index(buffers.size(), -1), offset(buffers.size(), 0);
  ojson out = ojson::array();
  out.push_back(ojson::object());
  int merged = 0;
  for (std::size_t b = 0; b < buffers.size(); ++b) {
    ojson& buffer = object_at(buffers, std::int64_t(b), "buffer " + std::to_string(b));
    const std::string what = "buffer " + std::to_string(b);
    const std::int64_t length = index(buffer, "byteLength", what, 0);
    const auto uri = buffer.find("uri");
    if (uri != buffer.end() && !uri->is_string()) fail(what + ": \"uri\" is not a string");
    if (bin && b == 0 && uri == buffer.end()) {
      if (std::size_t(length) > bin->size())
        fail(what + ": byteLength " + std::to_string(length) + " is past the binary chunk (" +
             std::to_string(bin->size()) + " bytes)");
      append(bin->data(), bin->size(), 1);
      result.kept_binary = bin->size();
      out[0] = buffer;  // its name, extras and extensions stay
      new_index[b] = 0;
    } else if (uri != buffer.end()) {
      const std::vector<std::uint8_t> data = uri_bytes(uri->get<std::string>(), what);
      if (data.size() < std::size_t(length))
        fail(what + ": " + std::to_string(data.size()) + " bytes, byteLength says " + std::to_string(length));
      offset[b] = std::int64_t(append(data.data(), data.size(), 16));
      new_index[b] = 0;
      ++merged;
    } else {
      new_index[b] = std::int64_t(out.size());
      out.push_back(buffer);
    }
  }
  if (merged)
    result.notes.push_back(std::to_string(merged) + " buffer(s) with a URI embedded in the binary chunk");
  const auto move = [&](ojson& o, const std::string& what) {
    const std::int64_t b = index(o, "buffer", what);
    if (b < 0 || std::size_t(b) >= buffers.size()) fail(what + ": its buffer does not exist");
    o["buffer"] = new_index[std::size_t(b)];
    if (offset[std::size_t(b)] != 0)
      o["byteOffset"] = index(o, "byteOffset", what, 0) + offset[std::size_t(b)];
  };
  if (j.contains("bufferViews")) {
    ojson& views = array(j, "bufferViews");
    for (std::size_t v = 0; v < views.size(); ++v) {
      const std::string what = "bufferView " + std::to_string(v);
      ojson& view = object_at(views, std::int64_t(v), what);
      move(view, what);
      if (view.contains("extensions") && view["extensions"].is_object() &&
          view["extensions"].contains("EXT_meshopt_compression") &&
          view["extensions"]["EXT_meshopt_compression"].is_object())
        move(view["extensions"]["EXT_meshopt_compression"], what + " EXT_meshopt_compression");
    }
  }
  j["buffers"] = std::move(out);
}

void Editor::embed_images(ojson& j, GltfEditResult& result) {
  if (!j.contains("images")) return;
  ojson& images = array(j, "images");
  int embedded = 0;
  for (std::size_t i = 0; i < images.size(); ++i) {
    const std::string what = "image " + std::to_string(i);
    ojson& image = object_at(images, std::int64_t(i), what);
    const auto uri = image.find("uri");
    if (uri == image.end()) continue;
    if (!uri->is_string()) fail(what + ": \"uri\" is not a string");
    const std::string u = uri->get<std::string>();
    if (u.rfind("data:", 0) == 0) continue;  // valid in a .glb as it is
    const std::vector<std::uint8_t> data = uri_bytes(u, what);
    if (!image.contains("mimeType")) {
      const bool png = data.size() >= 4 && data[0] == 0x89 && data[1] == 'P';
      const bool webp = data.size() >= 12 && std::memcmp(data.data() + 8, "WEBP", 4) == 0;
      image["mimeType"] = png ? "image/png" : webp ? "image/webp" : "image/jpeg";
    }
    image.erase("uri");
    image["bufferView"] = add_view(j, append(data.data(), data.size(), 4), data.size(), 0);
    ++embedded;
  }
  if (embedded) result.notes.push_back(std::to_string(embedded) + " image file(s) embedded");
}

int Editor::target_accessor(ojson& j, const Points& delta, std::int64_t count, const std::string& what) {
  ojson accessor = {{"componentType", 5126}, {"count", count}, {"type", "VEC3"}};
  const bool zero = delta.rows() == 0 || delta.isZero(0.0);
  if (!zero && delta.rows() != count)
    fail(what + ": " + std::to_string(delta.rows()) + " displacements for " + std::to_string(count) +
         " vertices");
  if (!zero && !delta.allFinite()) fail(what + ": displacements that are not finite");
  std::vector<double> lo(3, 0.0), hi(3, 0.0);
  if (!zero) {
    std::vector<float> data(std::size_t(count) * 3);
    for (Eigen::Index v = 0; v < count; ++v)
      for (int c = 0; c < 3; ++c) {
        const float f = float(delta(v, c));
        data[std::size_t(v) * 3 + std::size_t(c)] = f;
        if (v == 0 || f < lo[std::size_t(c)]) lo[std::size_t(c)] = f;
        if (v == 0 || f > hi[std::size_t(c)]) hi[std::size_t(c)] = f;
      }
    const std::size_t bytes = data.size() * sizeof(float);
    accessor = {{"bufferView", add_view(j, append(data.data(), bytes, 4), bytes, 34962)},
                {"componentType", 5126},
                {"count", count},
                {"type", "VEC3"}};
  }  // else no bufferView: the accessor is all zeros (glTF 2.0, 3.6.2.3)
  accessor["min"] = lo;
  accessor["max"] = hi;
  array(j, "accessors").push_back(std::move(accessor));
  return int(j["accessors"].size()) - 1;
}

void Editor::add_targets(ojson& j, const GltfTargetEdit& edit, GltfEditResult& result) {
  if (edit.names.size() != edit.deltas.size())
    fail("morph target edit: names and displacements differ in count");
  ojson& mesh = object_at(array(j, "meshes"), edit.mesh, "mesh " + std::to_string(edit.mesh));
  const std::string label = "mesh " + std::to_string(edit.mesh);
  if (!mesh.contains("primitives") || !mesh["primitives"].is_array() || mesh["primitives"].empty())
    fail(label + " has no primitives");
  ojson& prims = mesh["primitives"];
  std::size_t old_count = 0;
  for (std::size_t p = 0; p < prims.size(); ++p) {
    ojson& prim = object_at(prims, std::int64_t(p), label + " primitive " + std::to_string(p));
    const std::size_t n = prim.contains("targets") ? array(prim, "targets").size() : 0;
    if (p > 0 && n != old_count) fail(label + ": its primitives have different numbers of morph targets");
    old_count = n;
  }
  std::vector<std::string> names;
  if (mesh.contains("extras") && !mesh["extras"].is_object()) fail(label + ": \"extras\" is not an object");
  if (mesh.contains("extras") && mesh["extras"].contains("targetNames") &&
      mesh["extras"]["targetNames"].is_array())
    for (const ojson& n : mesh["extras"]["targetNames"])
      names.push_back(n.is_string() ? n.get<std::string>() : "");
  names.resize(std::max(names.size(), old_count));
  for (std::size_t t = 0; t < old_count; ++t)
    if (names[t].empty()) names[t] = "target " + std::to_string(t);
  names.resize(old_count);

  std::map<std::pair<std::int64_t, std::size_t>, int> shared;  // (POSITION accessor, target) -> accessor
  for (std::size_t t = 0; t < edit.names.size(); ++t) {
    if (edit.deltas[t].size() > prims.size())
      fail("morph target '" + edit.names[t] + "': " + std::to_string(edit.deltas[t].size()) +
           " primitives' displacements for the " + std::to_string(prims.size()) + " of " + label);
    const auto at = std::find(names.begin(), names.end(), edit.names[t]);
    const bool replace = at != names.end() && std::size_t(at - names.begin()) < old_count;
    for (std::size_t p = 0; p < prims.size(); ++p) {
      ojson& prim = prims[p];
      const std::string what = label + " primitive " + std::to_string(p) + " target '" + edit.names[t] + "'";
      if (!prim.contains("attributes") || !prim["attributes"].is_object()) fail(what + ": no attributes");
      const std::int64_t position = index(prim["attributes"], "POSITION", what);
      const ojson& pos = object_at(array(j, "accessors"), position, what + ": its POSITION accessor");
      const std::int64_t count = index(pos, "count", what + " POSITION", 0);
      int accessor;
      if (auto s = shared.find({position, t}); s != shared.end())
        accessor = s->second;  // primitives sharing their vertices share the displacement
      else
        accessor = shared[{position, t}] =
            target_accessor(j, p < edit.deltas[t].size() ? edit.deltas[t][p] : Points(), count, what);
      ojson target = {{"POSITION", accessor}};
      if (replace)
        array(prim, "targets")[std::size_t(at - names.begin())] = std::move(target);
      else
        array(prim, "targets").push_back(std::move(target));
    }
    if (replace) {
      ++result.replaced;
    } else {
      names.push_back(edit.names[t]);
      ++result.added;
    }
  }
  if (edit.names.empty()) return;
  if (names.size() != old_count) {
    const auto pad = [&](ojson& weights) {
      if (!weights.is_array()) return;
      while (weights.size() < names.size()) weights.push_back(0.0);
    };
    if (mesh.contains("weights")) pad(mesh["weights"]);
    if (j.contains("nodes") && j["nodes"].is_array())
      for (ojson& node : j["nodes"])
        if (node.is_object() && node.value("mesh", ojson(-1)) == edit.mesh && node.contains("weights"))
          pad(node["weights"]);
    if (j.contains("animations") && j["animations"].is_array())
      for (const ojson& a : j["animations"]) {
        if (!a.is_object() || !a.contains("channels") || !a["channels"].is_array()) continue;
        for (const ojson& c : a["channels"]) {
          if (!c.is_object() || !c.contains("target") || !c["target"].is_object()) continue;
          const ojson& target = c["target"];
          if (target.value("path", ojson("")) != "weights" || !target.contains("node") ||
              !target["node"].is_number_integer())
            continue;
          const std::int64_t node = target["node"].get<std::int64_t>();
          if (j.contains("nodes") && j["nodes"].is_array() && node >= 0 &&
              std::size_t(node) < j["nodes"].size() && j["nodes"][std::size_t(node)].is_object() &&
              j["nodes"][std::size_t(node)].value("mesh", ojson(-1)) == edit.mesh)
            fail("animation '" + a.value("name", std::string()) + "' animates the morph weights of " + label +
                 ", whose target count would change: remove the animation first");
        }
      }
  }
  if (!mesh.contains("extras")) mesh["extras"] = ojson::object();  // moves mesh's members: prims is stale
  mesh["extras"]["targetNames"] = names;
  for (ojson& prim : mesh["primitives"])  // some exporters name them on the primitive too
    if (prim.contains("extras") && prim["extras"].is_object() && prim["extras"].contains("targetNames"))
      prim["extras"]["targetNames"] = names;
}

std::vector<std::uint8_t> Editor::glb(ojson& j) {
  while (bin_.size() % 4 || bin_.empty()) bin_.push_back(0);  // a buffer holds at least one byte
  j["buffers"][0]["byteLength"] = bin_.size();
  std::string text = j.dump();
  while (text.size() % 4) text += ' ';
  const std::vector<std::uint8_t>& bin = bin_;
  const std::size_t total = 12 + 8 + text.size() + 8 + bin.size();
  if (total > kMaxBytes) fail("the new file would be over 2 GiB");
  std::vector<std::uint8_t> out;
  out.reserve(total);
  out.insert(out.end(), {'g', 'l', 'T', 'F'});
  put_u32(out, 2);
  put_u32(out, std::uint32_t(total));
  put_u32(out, std::uint32_t(text.size()));
  put_u32(out, kJsonChunk);
  out.insert(out.end(), text.begin(), text.end());
  put_u32(out, std::uint32_t(bin.size()));
  put_u32(out, kBinChunk);
  out.insert(out.end(), bin.begin(), bin.end());
  return out;
}

}  // namespace

GltfTargetEdit face_target_edit(const GltfScene& scene, const GltfFace& face,
                                const std::vector<std::string>& names, const std::vector<Points>& world) {
  if (names.size() != world.size())
    throw std::invalid_argument("face_target_edit: " + std::to_string(names.size()) + " names for " +
                                std::to_string(world.size()) + " displacements");
  GltfTargetEdit edit;
  edit.mesh = face.mesh;
  edit.names = names;
  int primitives = 0;  // of the file's mesh: the scene skips points and lines, the edit must not
  for (int k : face.primitives) {
    if (scene.primitives[std::size_t(k)].primitive < 0)
      throw std::invalid_argument(
          "face_target_edit: a primitive of mesh '" + face.name +
          "' does not say where it is in the file (a scene load_gltf_scene() did not make)");
    primitives = std::max(primitives, scene.primitives[std::size_t(k)].primitive + 1);
  }
  for (const Points& w : world) {
    std::vector<Points> local = gltf_face_local_deltas(face, w);
    std::vector<Points> per_primitive(static_cast<std::size_t>(primitives));
    for (std::size_t i = 0; i < face.primitives.size(); ++i)
      per_primitive[std::size_t(scene.primitives[std::size_t(face.primitives[i])].primitive)] =
          std::move(local[i]);
    edit.deltas.push_back(std::move(per_primitive));
  }
  return edit;
}

GltfEditResult write_gltf_targets(const std::vector<std::uint8_t>& bytes, const std::string& name,
                                  const std::string& base_dir, const GltfTargetEdit& edit) {
  Editor e(name, base_dir);
  const bool binary = bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0;
  std::string text;
  std::vector<std::uint8_t> bin;
  bool has_bin = false;
  GltfEditResult result;
  if (binary) {
    if (bytes.size() < 20 || u32(bytes, 4) != 2) e.fail("not a glTF 2.0 binary (header)");
    const std::size_t length = std::min<std::size_t>(u32(bytes, 8), bytes.size());
    const std::size_t json_length = u32(bytes, 12);
    if (u32(bytes, 16) != kJsonChunk || json_length > length - 20)
      e.fail("the first chunk is not a whole JSON chunk");
    text.assign(bytes.begin() + 20, bytes.begin() + std::ptrdiff_t(20 + json_length));
    std::size_t at = 20 + json_length;
    if (at + 8 <= length && u32(bytes, at + 4) == kBinChunk) {
      const std::size_t bin_length = u32(bytes, at);
      if (bin_length > length - at - 8) e.fail("the binary chunk runs past the end of the file");
      bin.assign(bytes.begin() + std::ptrdiff_t(at + 8), bytes.begin() + std::ptrdiff_t(at + 8 + bin_length));
      has_bin = true;
      at += 8 + bin_length;
    }
    if (at + 8 <= length) result.notes.push_back("chunks after the binary chunk dropped");
  } else {
    text.assign(bytes.begin(), bytes.end());
  }
  ojson j = ojson::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) e.fail("its JSON is malformed");
  // ordered_json keeps members in a vector: adding one moves the others, so the arrays that grow are made
  // before any reference into the document is taken.
  for (const char* key : {"buffers", "bufferViews", "accessors"}) e.array(j, key);
  e.merge_buffers(j, has_bin ? &bin : nullptr, result);
  e.embed_images(j, result);
  e.add_targets(j, edit, result);
  result.bytes = e.glb(j);
  return result;
}

GltfEditResult write_gltf_targets(const std::string& input, const std::string& output,
                                  const GltfTargetEdit& edit) {
  std::error_code ec;
  const auto size = fs::file_size(input, ec);
  if (ec || size > kMaxBytes) throw std::runtime_error("cannot read '" + input + "'");
  std::vector<std::uint8_t> bytes(size);
  std::ifstream in(input, std::ios::binary);
  if (!in.read(reinterpret_cast<char*>(bytes.data()), std::streamsize(size)))
    throw std::runtime_error("cannot read '" + input + "'");
  const std::string dir = fs::path(input).parent_path().string();
  GltfEditResult result = write_gltf_targets(bytes, input, dir.empty() ? "." : dir, edit);
  const std::string temporary = output + ".part";
  {
    std::ofstream out(temporary, std::ios::binary);
    out.write(reinterpret_cast<const char*>(result.bytes.data()), std::streamsize(result.bytes.size()));
    if (!out) throw std::runtime_error("cannot write '" + output + "'");
  }
  fs::rename(temporary, output, ec);
  if (ec) throw std::runtime_error("cannot write '" + output + "': " + ec.message());
  return result;
}

}  // namespace toonface
