#pragma once
// A small binary glTF built in memory, plain and with EXT_meshopt_compression, for the meshopt tests
// (tests/avatar/gltf_meshopt.cpp) and the glb fuzz seed (tests/fuzz/make_seeds.cpp). The compressed one
// is encoded with libmeshoptimizer's own encoders: positions ATTRIBUTES, normals ATTRIBUTES + OCTAHEDRAL
// (8-bit), morph deltas ATTRIBUTES + EXPONENTIAL (15-bit mantissa), the triangle list TRIANGLES, the strip
// INDICES; its views point at a fallback buffer without data, as gltfpack writes them.
#include <meshoptimizer.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace toonface::test {

/// A curved n x n grid: positions, unit normals, one morph target's deltas, a triangle list over the
/// grid and a triangle strip along its first row.
struct MeshoptGrid {
  int n = 0;
  std::vector<float> positions, normals, deltas;  // n*n x 3
  std::vector<std::uint32_t> triangles;           // a list, stored as unsigned shorts
  std::vector<std::uint32_t> strip;               // stored as unsigned ints
};

inline MeshoptGrid meshopt_grid(int n) {
  MeshoptGrid g;
  g.n = n;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const float h = 0.05f * std::sin(float(x)) * std::cos(float(y));
      const float dx = 0.5f * std::cos(float(x)) * std::cos(float(y)),
                  dy = -0.5f * std::sin(float(x)) * std::sin(float(y));
      const float len = std::sqrt(dx * dx + dy * dy + 1);  // z = h(x, y) with x, y in units of 0.1
      g.positions.insert(g.positions.end(), {0.1f * float(x), 0.1f * float(y), h});
      g.normals.insert(g.normals.end(), {-dx / len, -dy / len, 1 / len});
      g.deltas.insert(g.deltas.end(), {0.0f, 0.001f * float(x * y), -0.0003f * float(y)});
    }
  for (int y = 0; y + 1 < n; ++y)
    for (int x = 0; x + 1 < n; ++x) {
      const std::uint32_t a = std::uint32_t(y * n + x), b = a + 1, c = a + std::uint32_t(n), d = c + 1;
      g.triangles.insert(g.triangles.end(), {a, b, d, a, d, c});
    }
  for (int x = 0; x < n; ++x) g.strip.insert(g.strip.end(), {std::uint32_t(x), std::uint32_t(x + n)});
  return g;
}

/// A .glb: \p gltf as its JSON chunk, \p bin as its BIN chunk (both padded to 4 bytes).
inline std::vector<std::uint8_t> glb_bytes(const nlohmann::json& gltf, std::vector<std::uint8_t> bin) {
  std::string text = gltf.dump();
  while (text.size() % 4) text += ' ';
  while (bin.size() % 4) bin.push_back(0);
  const std::uint32_t total = std::uint32_t(12 + 8 + text.size() + (bin.empty() ? 0 : 8 + bin.size()));
  std::vector<std::uint8_t> out;
  const auto u32 = [&](std::uint32_t v) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
    out.insert(out.end(), p, p + 4);
  };
  u32(0x46546C67), u32(2), u32(total), u32(std::uint32_t(text.size())), u32(0x4E4F534A);
  out.insert(out.end(), text.begin(), text.end());
  if (!bin.empty()) {
    u32(std::uint32_t(bin.size())), u32(0x004E4942);
    out.insert(out.end(), bin.begin(), bin.end());
  }
  return out;
}

/// The grid as a glTF JSON and BIN chunk; edit gltf before bytes() to break it.
struct MeshoptGlb {
  nlohmann::json gltf;
  std::vector<std::uint8_t> bin;
  std::vector<std::uint8_t> bytes() const { return glb_bytes(gltf, bin); }
};

/// The grid as a glb, plain (\p compressed false: float positions, normals and deltas, unsigned short
/// triangles, unsigned int strip) or with every bufferView compressed (see the file's comment). Mesh
/// "Grid" (target "jawOpen"): primitive 0 the triangle list, primitive 1 the strip; accessors 0 POSITION,
/// 1 NORMAL, 2 the target's POSITION, 3 the list's indices, 4 the strip's, in bufferViews 0 to 4.
inline MeshoptGlb meshopt_grid_glb(const MeshoptGrid& g, bool compressed) {
  using nlohmann::json;
  const std::size_t count = std::size_t(g.n) * std::size_t(g.n);
  MeshoptGlb out;
  json views = json::array();
  std::size_t fallback_bytes = 0;
  // One view: \p data (count elements of stride bytes) as it is, or encoded per mode and filter.
  const auto add_view = [&](const void* data, std::size_t elements, std::size_t stride, const char* mode,
                            const char* filter, bool attribute) {
    while (out.bin.size() % 4) out.bin.push_back(0);
    json view = {{"buffer", compressed ? 1 : 0}, {"byteLength", elements * stride}};
    if (attribute) view["byteStride"] = stride;
    if (!compressed) {
      view["byteOffset"] = out.bin.size();
      const auto* p = static_cast<const std::uint8_t*>(data);
      out.bin.insert(out.bin.end(), p, p + elements * stride);
      views.push_back(view);
      return;
    }
    view["byteOffset"] = fallback_bytes;
    fallback_bytes += (elements * stride + 3) / 4 * 4;
    std::vector<unsigned char> encoded;
    if (std::string(mode) == "ATTRIBUTES") {
      encoded.resize(meshopt_encodeVertexBufferBound(elements, stride));
      encoded.resize(meshopt_encodeVertexBuffer(encoded.data(), encoded.size(), data, elements, stride));
    } else {
      std::vector<unsigned int> indices(elements);
      for (std::size_t k = 0; k < elements; ++k)
        indices[k] = stride == 2 ? static_cast<const std::uint16_t*>(data)[k]
                                 : static_cast<const std::uint32_t*>(data)[k];
      const bool list = std::string(mode) == "TRIANGLES";
      encoded.resize(list ? meshopt_encodeIndexBufferBound(elements, count)
                          : meshopt_encodeIndexSequenceBound(elements, count));
      encoded.resize(
          list ? meshopt_encodeIndexBuffer(encoded.data(), encoded.size(), indices.data(), elements)
               : meshopt_encodeIndexSequence(encoded.data(), encoded.size(), indices.data(), elements));
    }
    json ext = {{"buffer", 0},
                {"byteOffset", out.bin.size()},
                {"byteLength", encoded.size()},
                {"byteStride", stride},
                {"count", elements},
                {"mode", mode}};
    if (filter) ext["filter"] = filter;
    view["extensions"] = {{"EXT_meshopt_compression", ext}};
    out.bin.insert(out.bin.end(), encoded.begin(), encoded.end());
    views.push_back(view);
  };

  add_view(g.positions.data(), count, 12, "ATTRIBUTES", nullptr, true);
  if (compressed) {
    std::vector<float> n4;
    for (std::size_t v = 0; v < count; ++v)
      n4.insert(n4.end(), {g.normals[3 * v], g.normals[3 * v + 1], g.normals[3 * v + 2], 0.0f});
    std::vector<std::int8_t> oct(4 * count);
    meshopt_encodeFilterOct(oct.data(), count, 4, 8, n4.data());
    add_view(oct.data(), count, 4, "ATTRIBUTES", "OCTAHEDRAL", true);
    std::vector<std::uint32_t> exp(3 * count);
    meshopt_encodeFilterExp(exp.data(), count, 12, 15, g.deltas.data());
    add_view(exp.data(), count, 12, "ATTRIBUTES", "EXPONENTIAL", true);
  } else {
    add_view(g.normals.data(), count, 12, nullptr, nullptr, true);
    add_view(g.deltas.data(), count, 12, nullptr, nullptr, true);
  }
  std::vector<std::uint16_t> list(g.triangles.begin(), g.triangles.end());
  add_view(list.data(), list.size(), 2, "TRIANGLES", nullptr, false);
  add_view(g.strip.data(), g.strip.size(), 4, "INDICES", nullptr, false);

  json normal = {{"bufferView", 1}, {"componentType", 5126}, {"count", count}, {"type", "VEC3"}};
  if (compressed)
    normal = {
        {"bufferView", 1}, {"componentType", 5120}, {"normalized", true}, {"count", count}, {"type", "VEC3"}};
  const json attributes = {{"POSITION", 0}, {"NORMAL", 1}};
  const json targets = json::array({{{"POSITION", 2}}});
  out.gltf = {
      {"asset", {{"version", "2.0"}, {"generator", "toonface meshopt test"}}},
      {"scene", 0},
      {"scenes", {{{"nodes", {0}}}}},
      {"nodes", {{{"name", "Grid"}, {"mesh", 0}}}},
      {"meshes",
       {{{"name", "Grid"},
         {"extras", {{"targetNames", {"jawOpen"}}}},
         {"primitives",
          {{{"attributes", attributes}, {"indices", 3}, {"mode", 4}, {"targets", targets}},
           {{"attributes", attributes}, {"indices", 4}, {"mode", 5}, {"targets", targets}}}}}}},
      {"buffers", {{{"byteLength", out.bin.size()}}}},
      {"bufferViews", views},
      {"accessors",
       {{{"bufferView", 0}, {"componentType", 5126}, {"count", count}, {"type", "VEC3"}},
        normal,
        {{"bufferView", 2}, {"componentType", 5126}, {"count", count}, {"type", "VEC3"}},
        {{"bufferView", 3}, {"componentType", 5123}, {"count", g.triangles.size()}, {"type", "SCALAR"}},
        {{"bufferView", 4}, {"componentType", 5125}, {"count", g.strip.size()}, {"type", "SCALAR"}}}}};
  if (compressed) {
    out.gltf["buffers"].push_back({{"byteLength", fallback_bytes},
                                   {"extensions", {{"EXT_meshopt_compression", {{"fallback", true}}}}}});
    out.gltf["extensionsUsed"] = {"EXT_meshopt_compression", "KHR_mesh_quantization"};
    out.gltf["extensionsRequired"] = {"EXT_meshopt_compression", "KHR_mesh_quantization"};
  }
  return out;
}

}  // namespace toonface::test
