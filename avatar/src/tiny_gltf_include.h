#pragma once
// Private to toonface_avatar: tinygltf with nlohmann/json (already a dependency) and its warnings
// silenced. avatar_format.cpp defines TINYGLTF_IMPLEMENTATION before including this.
#include <nlohmann/json.hpp>

#define TINYGLTF_NO_EXTERNAL_IMAGE  // images are read by gltf_scene.cpp (undecoded) or decoded per use
#define TINYGLTF_NO_INCLUDE_JSON
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wunused-function"
#endif
#include <tiny_gltf.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif
