#include "gltf_meshopt.h"

#include <meshoptimizer.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace toonface::gltf {

namespace {

using nlohmann::json;

constexpr const char* kExtension = "EXT_meshopt_compression";
// One byte: tinygltf refuses an empty data: URI.
constexpr const char* kPlaceholderUri = "data:application/octet-stream;base64,AA==";
// No bufferView of an avatar decodes to more (a bound on allocations, as kMaxFileBytes for the file).
constexpr std::size_t kMaxDecodedBytes = std::size_t{1} << 31;
// The version 0 codecs cannot expand their input more than this: an attribute block spends at least one
// header byte on 64 decoded bytes (2 bits per group of 16), a triangle at least one byte on 6 or 12, an
// index at least one byte on 2 or 4. A larger claim is a corrupt file, refused before allocating.
constexpr std::size_t kMaxExpansion = 64;

const json& member(const json& j, const char* key) {
  static const json null;
  if (!j.is_object()) return null;
  auto it = j.find(key);
  return it == j.end() ? null : *it;
}

// The view's EXT_meshopt_compression object, or null.
const json& view_extension(const json& view) { return member(member(view, "extensions"), kExtension); }

bool any_compressed_view(const json& json_root) {
  const json& views = member(json_root, "bufferViews");
  if (!views.is_array()) return false;
  for (const json& v : views)
    if (!view_extension(v).is_null()) return true;
  return false;
}

// Per buffer: a fallback of compressed views, whose data the file does not hold (see the header).
std::vector<char> fallback_buffers(const json& json_root, bool binary) {
  std::vector<char> out;
  const json& buffers = member(json_root, "buffers");
  if (!buffers.is_array() || !any_compressed_view(json_root)) return out;
  out.resize(buffers.size(), 0);
  for (std::size_t k = 0; k < buffers.size(); ++k) {
    const json& b = buffers[k];
    if (!b.is_object()) continue;  // tinygltf's to refuse
    const json& flag = member(view_extension(b), "fallback");
    const bool no_uri = !member(b, "uri").is_string();
    out[k] = (flag.is_boolean() && flag.get<bool>()) || (no_uri && !(binary && k == 0));
  }
  return out;
}

// A view's buffer index, or -1 when it has none that is a number.
long long buffer_of(const json& view) {
  const json& b = member(view, "buffer");
  return b.is_number_integer() ? b.get<long long>() : -1;
}

// The glb (or JSON text) of \p bytes with its JSON replaced by \p text; every chunk after the JSON kept.
// Empty when the container is too broken to repack (tinygltf then reports it on the original).
std::vector<std::uint8_t> with_json(const std::vector<std::uint8_t>& bytes, bool binary, std::string text) {
  if (!binary) return {text.begin(), text.end()};
  const auto u32 = [&](std::size_t at) {
    std::uint32_t v;
    std::memcpy(&v, bytes.data() + at, 4);
    return v;  // little-endian, as glTF and this machine are
  };
  const std::size_t declared = u32(8), rest = 20 + std::size_t(u32(12));  // checked by json_chunk()
  if (declared < rest || declared > bytes.size()) return {};
  while (text.size() % 4 != 0) text += ' ';  // chunks are 4-byte aligned
  const std::size_t total = 20 + text.size() + (declared - rest);
  if (total > std::numeric_limits<std::uint32_t>::max()) return {};
  std::vector<std::uint8_t> out(20);
  const std::uint32_t header[5] = {0x46546C67, 2, std::uint32_t(total), std::uint32_t(text.size()),
                                   0x4E4F534A};
  std::memcpy(out.data(), header, sizeof header);
  out.insert(out.end(), text.begin(), text.end());
  out.insert(out.end(), bytes.begin() + std::ptrdiff_t(rest), bytes.begin() + std::ptrdiff_t(declared));
  return out;
}

// What one compressed view says, read and checked.
struct Compressed {
  std::size_t buffer = 0, offset = 0, length = 0, stride = 0, count = 0;
  std::string mode, filter = "NONE";
};

Compressed read_extension(const json& ext, const std::string& what) {
  if (!ext.is_object()) throw std::runtime_error(what + ": not an object");
  const auto size = [&](const char* key, bool required, std::size_t fallback) -> std::size_t {
    const json& v = member(ext, key);
    if (v.is_null()) {
      if (required) throw std::runtime_error(what + ": no " + key);
      return fallback;
    }
    if (!v.is_number_unsigned())
      throw std::runtime_error(what + ": " + key + " is not a non-negative integer");
    const std::uint64_t n = v.get<std::uint64_t>();
    if (n > std::numeric_limits<std::size_t>::max() / 2)
      throw std::runtime_error(what + ": " + key + " " + std::to_string(n) + " is too large");
    return static_cast<std::size_t>(n);
  };
  Compressed c;
  c.buffer = size("buffer", true, 0);
  c.offset = size("byteOffset", false, 0);
  c.length = size("byteLength", true, 0);
  c.stride = size("byteStride", true, 0);
  c.count = size("count", true, 0);
  const json& mode = member(ext, "mode");
  if (!mode.is_string()) throw std::runtime_error(what + ": no mode");
  c.mode = mode.get<std::string>();
  if (const json& filter = member(ext, "filter"); !filter.is_null()) {
    if (!filter.is_string()) throw std::runtime_error(what + ": filter is not a string");
    c.filter = filter.get<std::string>();
  }
  // The extension's rules on mode, filter and byteStride (each one a libmeshoptimizer precondition).
  const std::string stride = "byteStride " + std::to_string(c.stride);
  if (c.mode == "ATTRIBUTES") {
    if (c.stride == 0 || c.stride > 256 || c.stride % 4 != 0)
      throw std::runtime_error(what + ": " + stride + " for ATTRIBUTES (a multiple of 4 up to 256)");
  } else if (c.mode == "TRIANGLES" || c.mode == "INDICES") {
    if (c.stride != 2 && c.stride != 4)
      throw std::runtime_error(what + ": " + stride + " for " + c.mode + " (2 or 4)");
    if (c.mode == "TRIANGLES" && c.count % 3 != 0)
      throw std::runtime_error(what + ": count " + std::to_string(c.count) +
                               " for TRIANGLES (a multiple of 3)");
    if (c.filter != "NONE") throw std::runtime_error(what + ": filter " + c.filter + " for " + c.mode);
  } else {
    throw std::runtime_error(what + ": unknown mode '" + c.mode + "' (ATTRIBUTES, TRIANGLES or INDICES)");
  }
  if (c.filter == "OCTAHEDRAL" && c.stride != 4 && c.stride != 8)
    throw std::runtime_error(what + ": " + stride + " for OCTAHEDRAL (4 or 8)");
  if (c.filter == "QUATERNION" && c.stride != 8)
    throw std::runtime_error(what + ": " + stride + " for QUATERNION (8)");
  if (c.filter != "NONE" && c.filter != "OCTAHEDRAL" && c.filter != "QUATERNION" && c.filter != "EXPONENTIAL")
    throw std::runtime_error(what + ": unknown filter '" + c.filter +
                             "' (NONE, OCTAHEDRAL, QUATERNION or EXPONENTIAL)");
  return c;
}

// libmeshoptimizer's result as a reason: -1 is a header it does not decode (another codec version).
std::string decode_error(const char* function, int result, const unsigned char* data, std::size_t size) {
  std::string why = std::string(function) + " failed (" + std::to_string(result) + "): ";
  if (result == -1 && size > 0) {
    char header[8];
    std::snprintf(header, sizeof header, "0x%02x", data[0]);
    return why + "header byte " + header + " is not a stream this libmeshoptimizer (" +
           std::to_string(MESHOPTIMIZER_VERSION / 100) + "." + std::to_string(MESHOPTIMIZER_VERSION % 100) +
           ") decodes";
  }
  return why + "truncated or corrupt data";
}

std::vector<unsigned char> decode(const Compressed& c, const unsigned char* src, const std::string& what) {
  const std::size_t bytes = c.count * c.stride;  // no overflow: checked by the caller
  std::vector<unsigned char> out(std::max<std::size_t>(bytes, 1));
  int result = 0;
  const char* function = "";
  if (c.mode == "ATTRIBUTES") {
    function = "meshopt_decodeVertexBuffer";
    result = meshopt_decodeVertexBuffer(out.data(), c.count, c.stride, src, c.length);
  } else if (c.mode == "TRIANGLES") {
    function = "meshopt_decodeIndexBuffer";
    result = meshopt_decodeIndexBuffer(out.data(), c.count, c.stride, src, c.length);
  } else {
    function = "meshopt_decodeIndexSequence";
    result = meshopt_decodeIndexSequence(out.data(), c.count, c.stride, src, c.length);
  }
  if (result != 0) throw std::runtime_error(what + ": " + decode_error(function, result, src, c.length));
  if (c.filter == "OCTAHEDRAL")
    meshopt_decodeFilterOct(out.data(), c.count, c.stride);
  else if (c.filter == "QUATERNION")
    meshopt_decodeFilterQuat(out.data(), c.count, c.stride);
  else if (c.filter == "EXPONENTIAL")
    meshopt_decodeFilterExp(out.data(), c.count, c.stride);
  out.resize(bytes);
  return out;
}

}  // namespace

std::vector<std::uint8_t> without_meshopt_fallbacks(const json& json_root,
                                                    const std::vector<std::uint8_t>& bytes, bool binary,
                                                    const std::string& name) {
  const std::vector<char> fallback = fallback_buffers(json_root, binary);
  bool any = false;
  for (char f : fallback) any = any || f;
  if (!any) return {};
  const json& views = member(json_root, "bufferViews");
  if (const json& images = member(json_root, "images"); images.is_array()) {
    for (std::size_t i = 0; i < images.size(); ++i) {
      const json& v = member(images[i], "bufferView");
      if (!v.is_number_unsigned() || v.get<std::uint64_t>() >= views.size()) continue;  // tinygltf's to say
      const json& view = views[v.get<std::size_t>()];
      const long long b = buffer_of(view);
      if (!view_extension(view).is_null() ||
          (b >= 0 && std::size_t(b) < fallback.size() && fallback[std::size_t(b)]))
        throw std::runtime_error(name + ": image " + std::to_string(i) +
                                 " is in a meshopt-compressed bufferView (" +
                                 std::to_string(v.get<std::size_t>()) + "), which toonface does not decode");
    }
  }
  json copy = json_root;
  for (std::size_t k = 0; k < fallback.size(); ++k) {
    if (!fallback[k]) continue;
    json& b = copy["buffers"][k];
    b["uri"] = kPlaceholderUri;
    b["byteLength"] = 1;
  }
  return with_json(bytes, binary, copy.dump(-1, ' ', false, json::error_handler_t::replace));
}

void decode_meshopt_views(const json& json_root, bool binary, tinygltf::Model& model,
                          const std::string& name) {
  const json& views = member(json_root, "bufferViews");
  if (!views.is_array() || views.size() != model.bufferViews.size() || !any_compressed_view(json_root))
    return;
  const std::vector<char> fallback = fallback_buffers(json_root, binary);
  const auto is_fallback = [&](std::size_t b) { return b < fallback.size() && fallback[b]; };
  for (std::size_t i = 0; i < views.size(); ++i) {
    const std::string what = name + ": bufferView " + std::to_string(i) + " (" + kExtension + ")";
    tinygltf::BufferView& view = model.bufferViews[i];
    const json& ext = view_extension(views[i]);
    if (ext.is_null()) {
      if (view.buffer >= 0 && is_fallback(std::size_t(view.buffer)))
        throw std::runtime_error(name + ": bufferView " + std::to_string(i) + " is in fallback buffer " +
                                 std::to_string(view.buffer) + " but not compressed");
      continue;
    }
    const Compressed c = read_extension(ext, what);
    if (c.buffer >= model.buffers.size())
      throw std::runtime_error(what + ": no buffer " + std::to_string(c.buffer));
    if (is_fallback(c.buffer))
      throw std::runtime_error(what + ": its compressed data is in fallback buffer " +
                               std::to_string(c.buffer));
    const std::vector<unsigned char>& src = model.buffers[c.buffer].data;
    if (c.offset > src.size() || c.length > src.size() - c.offset)
      throw std::runtime_error(what + ": bytes " + std::to_string(c.offset) + " + " +
                               std::to_string(c.length) + " run past the end of buffer " +
                               std::to_string(c.buffer) + " (" + std::to_string(src.size()) + " bytes)");
    if (c.count > kMaxDecodedBytes / c.stride)
      throw std::runtime_error(what + ": count " + std::to_string(c.count) + " * byteStride " +
                               std::to_string(c.stride) + " is too large");
    const std::size_t bytes = c.count * c.stride;
    if (bytes / kMaxExpansion > c.length)
      throw std::runtime_error(what + ": " + std::to_string(bytes) + " bytes cannot come from " +
                               std::to_string(c.length) + " compressed bytes");
    if (view.byteLength != bytes)
      throw std::runtime_error(what + ": the bufferView's byteLength " + std::to_string(view.byteLength) +
                               " is not count * byteStride = " + std::to_string(bytes));
    if (view.byteStride != 0 && view.byteStride != c.stride)
      throw std::runtime_error(what + ": the bufferView's byteStride " + std::to_string(view.byteStride) +
                               " is not the extension's " + std::to_string(c.stride));
    tinygltf::Buffer decoded;
    decoded.name = "EXT_meshopt_compression of bufferView " + std::to_string(i);
    decoded.data = decode(c, src.data() + c.offset, what);
    model.buffers.push_back(std::move(decoded));
    view.buffer = static_cast<int>(model.buffers.size() - 1);
    view.byteOffset = 0;
  }
}

}  // namespace toonface::gltf
