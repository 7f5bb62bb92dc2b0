#pragma once
/// \file gltf_images.h
/// \brief The textures of a glTF / VRM avatar decoded: PNG and JPEG (stb_image), WebP (libwebp, for
/// EXT_texture_webp).

#include <avatar/gltf_scene.h>
#include <avatar/rig.h>

namespace toonface {

/// \brief Decodes \p image (its bytes: PNG, JPEG or WebP, told by their signature, not the MIME type)
/// into RGBA, row 0 at the top (as glTF's UV origin expects).
/// \throw std::runtime_error naming the image for bytes that are none of these or do not decode, an
/// empty image, or one over 16384 pixels a side.
Image decode_gltf_image(const GltfImage& image);

}  // namespace toonface
