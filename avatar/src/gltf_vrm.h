#pragma once
// Private to toonface_avatar: the parts of a glTF file's JSON that gltf_scene.cpp reads itself (with
// nlohmann/json, before and beside tinygltf): the JSON chunk, the extension lists, morph target names and
// VRM 0.x / 1.0 (humanoid bones, expressions, lookAt).
#include <avatar/gltf_scene.h>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace toonface::gltf {

/// The JSON of a glTF file: the whole text, or a .glb's first chunk (checked: magic, version 2, lengths).
/// \throw std::runtime_error naming \p name for a truncated or malformed container or JSON.
nlohmann::json json_chunk(const std::vector<std::uint8_t>& bytes, bool binary, const std::string& name);

/// extensionsUsed and extensionsRequired (strings only) into scene.
void read_extension_lists(const nlohmann::json& json, GltfScene& scene);

/// meshes[mesh].extras.targetNames, or empty.
std::vector<std::string> target_names(const nlohmann::json& json, std::size_t mesh);

/// VRM 1.0 (extensions.VRMC_vrm) or 0.x (extensions.VRM) into scene.vrm, bones, expressions and
/// look_at_type; else the bones by node name (Head, Neck, LeftEye, RightEye). Binds to meshes, nodes or
/// targets that do not exist are dropped with a warning.
void read_vrm(const nlohmann::json& json, GltfScene& scene);

}  // namespace toonface::gltf
