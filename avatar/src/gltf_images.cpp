#include <avatar/gltf_images.h>

#include <stb_image.h>
#include <webp/decode.h>

#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>

namespace toonface {

namespace {

constexpr int kMaxSide = 16384;

bool is_webp(const std::vector<std::uint8_t>& b) {
  return b.size() >= 12 && std::memcmp(b.data(), "RIFF", 4) == 0 && std::memcmp(b.data() + 8, "WEBP", 4) == 0;
}

}  // namespace

Image decode_gltf_image(const GltfImage& image) {
  const std::string name = "image '" + (image.name.empty() ? std::string("unnamed") : image.name) + "'";
  const std::vector<std::uint8_t>& b = image.bytes;
  if (b.empty()) throw std::runtime_error(name + ": no bytes (a missing file or URI)");
  if (b.size() > static_cast<std::size_t>(INT32_MAX)) throw std::runtime_error(name + ": too large");
  Image out;
  if (is_webp(b)) {
    int w = 0, h = 0;
    if (!WebPGetInfo(b.data(), b.size(), &w, &h))
      throw std::runtime_error(name + ": not a decodable WebP image");
    if (w <= 0 || h <= 0 || w > kMaxSide || h > kMaxSide)
      throw std::runtime_error(name + ": " + std::to_string(w) + " x " + std::to_string(h) +
                               " pixels is not a texture size");
    out.width = w, out.height = h;
    out.rgba.resize(std::size_t(w) * std::size_t(h) * 4);
    if (!WebPDecodeRGBAInto(b.data(), b.size(), out.rgba.data(), out.rgba.size(), w * 4))
      throw std::runtime_error(name + ": WebP data does not decode");
    return out;
  }
  int w = 0, h = 0, channels = 0;
  const int size = static_cast<int>(b.size());
  if (!stbi_info_from_memory(b.data(), size, &w, &h, &channels))
    throw std::runtime_error(name + ": not a PNG, JPEG or WebP image");
  if (w <= 0 || h <= 0 || w > kMaxSide || h > kMaxSide)
    throw std::runtime_error(name + ": " + std::to_string(w) + " x " + std::to_string(h) +
                             " pixels is not a texture size");
  std::unique_ptr<stbi_uc, void (*)(void*)> pixels(
      stbi_load_from_memory(b.data(), size, &w, &h, &channels, 4), stbi_image_free);
  if (!pixels)
    throw std::runtime_error(name + ": does not decode (" + std::string(stbi_failure_reason()) + ")");
  out.width = w, out.height = h;
  out.rgba.assign(pixels.get(), pixels.get() + std::size_t(w) * std::size_t(h) * 4);
  return out;
}

}  // namespace toonface
