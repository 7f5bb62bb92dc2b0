#pragma once
// Private to toonface_avatar: EXT_meshopt_compression, bufferViews compressed with meshoptimizer's codecs
// (gltfpack -c / -cc writes them), decoded with libmeshoptimizer before gltf_scene.cpp reads accessors.
#include "tiny_gltf_include.h"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace toonface::gltf {

/// \brief The file's bytes for tinygltf with each EXT_meshopt_compression fallback buffer (marked
/// "fallback", or without a uri and not a .glb's buffer 0) replaced by a one-byte data: URI placeholder,
/// or empty when the file has no compressed bufferView or no such buffer (load \p bytes as they are).
/// Why: such a buffer has no data, and tinygltf would fail on it (a .gltf buffer needs a uri; a .glb's
/// buffers without a uri get the BIN chunk, which is shorter than the uncompressed data).
/// \pre \p json is the file's JSON (json_chunk()), \p binary whether \p bytes are a .glb.
/// \throw std::runtime_error naming \p name if an image's bufferView is compressed or in a fallback buffer
/// (tinygltf would read the image from it before anything can be decoded).
std::vector<std::uint8_t> without_meshopt_fallbacks(const nlohmann::json& json,
                                                    const std::vector<std::uint8_t>& bytes, bool binary,
                                                    const std::string& name);

/// \brief Decodes every bufferView with EXT_meshopt_compression once, into a new buffer of \p model that
/// the view then points at (byteOffset 0): the accessors read the decoded bytes as any others.
/// \pre \p model was loaded from the bytes of without_meshopt_fallbacks() (or the file's own, when it
/// returned none) and \p json is the file's JSON.
/// \throw std::runtime_error "NAME: bufferView I (EXT_meshopt_compression): why" for a missing or wrong
/// field, a mode/filter/byteStride the extension does not allow, compressed bytes past their buffer or in
/// a fallback buffer, a size that overflows or is more than the codecs can expand to, a decode error of
/// libmeshoptimizer, or a plain bufferView in a fallback buffer.
void decode_meshopt_views(const nlohmann::json& json, bool binary, tinygltf::Model& model,
                          const std::string& name);

}  // namespace toonface::gltf
