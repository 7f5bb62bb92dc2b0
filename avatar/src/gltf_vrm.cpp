#include "gltf_vrm.h"

#include <avatar/vrm_presets.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace toonface::gltf {

namespace {

using nlohmann::json;

// Type-checked look-ups: a value of the wrong type counts as absent (a broken file gives warnings, not
// exceptions from deep inside the JSON library).
const json& member(const json& j, const char* key) {
  static const json none;
  if (!j.is_object()) return none;
  auto it = j.find(key);
  return it == j.end() ? none : *it;
}
int int_of(const json& j, const char* key, int fallback = -1) {
  const json& v = member(j, key);
  if (!v.is_number()) return fallback;
  const double d = v.get<double>();
  return std::isfinite(d) && d >= -1e9 && d <= 1e9 ? static_cast<int>(d) : fallback;
}
double double_of(const json& j, const char* key, double fallback) {
  const json& v = member(j, key);
  return v.is_number() && std::isfinite(v.get<double>()) ? v.get<double>() : fallback;
}
std::string string_of(const json& j, const char* key, const std::string& fallback = "") {
  const json& v = member(j, key);
  return v.is_string() ? v.get<std::string>() : fallback;
}
bool bool_of(const json& j, const char* key) {
  const json& v = member(j, key);
  return v.is_boolean() && v.get<bool>();
}
std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return s;
}

// A VRM 0.x presetName ("a", "joy", "blink_l", any case) as VRM 1.0 calls it, "neutral", or "".
std::string preset_name_1_0(const std::string& vrm0) {
  const std::string name = lower(vrm0);
  if (name == "neutral") return name;
  for (int k = 0; k < kVrmPresetCount; ++k)
    if (lower(vrm_preset_names()[std::size_t(k)]) == name) return vrm1_preset_name(k);
  return "";
}

int node_index(const json& j, const GltfScene& scene) {
  const int n = int_of(j, "node");
  return n >= 0 && n < static_cast<int>(scene.nodes.size()) ? n : -1;
}

void add_bind(VrmExpression& e, int mesh, int target, double weight, GltfScene& scene) {
  if (mesh < 0 || mesh >= static_cast<int>(scene.meshes.size()) || target < 0 ||
      target >= static_cast<int>(scene.meshes[std::size_t(mesh)].target_names.size())) {
    scene.warnings.push_back("VRM expression '" + e.name +
                             "': a bind to a morph target that does not exist, dropped");
    return;
  }
  e.binds.push_back({mesh, target, std::clamp(weight, 0.0, 1.0)});
}

void read_vrm1(const json& vrm, GltfScene& scene) {
  scene.vrm = "1.0";
  const json& bones = member(member(vrm, "humanoid"), "humanBones");
  scene.bones.head = node_index(member(bones, "head"), scene);
  scene.bones.neck = node_index(member(bones, "neck"), scene);
  scene.bones.left_eye = node_index(member(bones, "leftEye"), scene);
  scene.bones.right_eye = node_index(member(bones, "rightEye"), scene);
  scene.bones.left_upper_arm = node_index(member(bones, "leftUpperArm"), scene);
  scene.bones.right_upper_arm = node_index(member(bones, "rightUpperArm"), scene);
  scene.bones.source = "VRMC_vrm";
  scene.look_at_type = string_of(member(vrm, "lookAt"), "type");
  const json& expressions = member(vrm, "expressions");
  for (const char* group : {"preset", "custom"}) {
    const json& g = member(expressions, group);
    if (!g.is_object()) continue;
    for (auto it = g.begin(); it != g.end(); ++it) {
      VrmExpression e;
      e.name = it.key();
      e.preset = std::strcmp(group, "preset") == 0;
      e.is_binary = bool_of(*it, "isBinary");
      e.override_blink = string_of(*it, "overrideBlink", "none");
      e.override_look_at = string_of(*it, "overrideLookAt", "none");
      e.override_mouth = string_of(*it, "overrideMouth", "none");
      const json& binds = member(*it, "morphTargetBinds");
      if (binds.is_array())
        for (const json& b : binds) {
          const int node = node_index(b, scene);
          add_bind(e, node >= 0 ? scene.nodes[std::size_t(node)].mesh : -1, int_of(b, "index"),
                   double_of(b, "weight", 1.0), scene);
        }
      const json& colours = member(*it, "materialColorBinds");
      const json& transforms = member(*it, "textureTransformBinds");
      e.material_color_binds = colours.is_array() ? static_cast<int>(colours.size()) : 0;
      if (transforms.is_array())
        for (const json& t : transforms) {
          VrmExpression::TextureTransformBind b;
          b.material = int_of(t, "material");
          for (const char* key : {"scale", "offset"}) {
            const json& v = member(t, key);
            Eigen::Vector2d& out = std::strcmp(key, "scale") == 0 ? b.scale : b.offset;
            if (v.is_array() && v.size() == 2 && v[0].is_number() && v[1].is_number())
              out = Eigen::Vector2d(v[0].get<double>(), v[1].get<double>());
          }
          if (b.material < 0 || b.material >= static_cast<int>(scene.materials.size()) ||
              !b.scale.allFinite() || !b.offset.allFinite())
            scene.warnings.push_back("VRM expression '" + e.name +
                                     "': a texture transform bind to no material, dropped");
          else
            e.texture_transforms.push_back(b);
        }
      scene.expressions.push_back(std::move(e));
    }
  }
}

void read_vrm0(const json& vrm, GltfScene& scene) {
  scene.vrm = "0.x";
  const json& bones = member(member(vrm, "humanoid"), "humanBones");
  if (bones.is_array())
    for (const json& b : bones) {
      const std::string bone = string_of(b, "bone");
      const int node = node_index(b, scene);
      if (bone == "head") scene.bones.head = node;
      if (bone == "neck") scene.bones.neck = node;
      if (bone == "leftEye") scene.bones.left_eye = node;
      if (bone == "rightEye") scene.bones.right_eye = node;
      if (bone == "leftUpperArm") scene.bones.left_upper_arm = node;
      if (bone == "rightUpperArm") scene.bones.right_upper_arm = node;
    }
  scene.bones.source = "VRM";
  const std::string look = lower(string_of(member(vrm, "firstPerson"), "lookAtTypeName"));
  scene.look_at_type = look == "bone" ? "bone" : look == "blendshape" ? "expression" : "";
  const json& groups = member(member(vrm, "blendShapeMaster"), "blendShapeGroups");
  if (!groups.is_array()) return;
  for (const json& g : groups) {
    VrmExpression e;
    const std::string preset = preset_name_1_0(string_of(g, "presetName"));
    e.preset = !preset.empty() && preset != "neutral";
    e.name = e.preset ? preset : string_of(g, "name", "unnamed");
    e.is_binary = bool_of(g, "isBinary");
    const json& binds = member(g, "binds");
    if (binds.is_array())
      for (const json& b : binds)
        add_bind(e, int_of(b, "mesh"), int_of(b, "index"), double_of(b, "weight", 100.0) / 100.0, scene);
    const json& values = member(g, "materialValues");
    e.material_color_binds = values.is_array() ? static_cast<int>(values.size()) : 0;
    scene.expressions.push_back(std::move(e));
  }
}

}  // namespace

json json_chunk(const std::vector<std::uint8_t>& bytes, bool binary, const std::string& name) {
  const auto u32 = [&](std::size_t at) {
    std::uint32_t v;
    std::memcpy(&v, bytes.data() + at, 4);
    return v;  // little-endian, as glTF and this machine are
  };
  std::size_t begin = 0, length = bytes.size();
  if (binary) {
    if (bytes.size() < 20) throw std::runtime_error("cannot read '" + name + "' as glTF: truncated header");
    if (u32(4) != 2)
      throw std::runtime_error("cannot read '" + name + "' as glTF: version " + std::to_string(u32(4)) +
                               ", not 2");
    if (u32(8) > bytes.size())
      throw std::runtime_error("cannot read '" + name + "' as glTF: truncated (the header says " +
                               std::to_string(u32(8)) + " bytes)");
    length = u32(12);
    if (u32(16) != 0x4E4F534A || length > bytes.size() - 20)
      throw std::runtime_error("cannot read '" + name +
                               "' as glTF: the first chunk is not a whole JSON chunk");
    begin = 20;
  }
  json j = json::parse(bytes.begin() + static_cast<std::ptrdiff_t>(begin),
                       bytes.begin() + static_cast<std::ptrdiff_t>(begin + length), nullptr, false);
  if (j.is_discarded() || !j.is_object())
    throw std::runtime_error("cannot read '" + name + "' as glTF: its JSON is malformed");
  return j;
}

void read_extension_lists(const json& j, GltfScene& scene) {
  for (const char* key : {"extensionsUsed", "extensionsRequired"}) {
    const json& list = member(j, key);
    if (!list.is_array()) continue;
    for (const json& e : list)
      if (e.is_string())
        (std::strcmp(key, "extensionsUsed") == 0 ? scene.extensions_used : scene.extensions_required)
            .push_back(e.get<std::string>());
  }
}

std::vector<std::string> target_names(const json& j, std::size_t mesh) {
  std::vector<std::string> out;
  const json& meshes = member(j, "meshes");
  if (!meshes.is_array() || mesh >= meshes.size()) return out;
  const json& names = member(member(meshes[mesh], "extras"), "targetNames");
  if (names.is_array())
    for (const json& n : names) out.push_back(n.is_string() ? n.get<std::string>() : "");
  return out;
}

Eigen::Vector3d rgb_of(const json& j, const char* key, const Eigen::Vector3d& fallback) {
  const json& v = member(j, key);
  if (!v.is_array() || v.size() < 3) return fallback;
  Eigen::Vector3d c;
  for (int k = 0; k < 3; ++k)
    c[k] = v[std::size_t(k)].is_number() ? v[std::size_t(k)].get<double>() : fallback[k];
  return c.allFinite() ? c : fallback;
}

// VRM 1.0: each material's VRMC_materials_mtoon (defaults as the specification's).
void read_mtoon1(const json& j, GltfScene& scene) {
  const json& materials = member(j, "materials");
  if (!materials.is_array()) return;
  for (std::size_t i = 0; i < materials.size() && i < scene.materials.size(); ++i) {
    const json& m = member(member(materials[i], "extensions"), "VRMC_materials_mtoon");
    if (!m.is_object()) continue;
    GltfMtoon& out = scene.materials[i].mtoon_shading;
    scene.materials[i].mtoon = true;
    out.shade_color = rgb_of(m, "shadeColorFactor", {0, 0, 0});
    const double toony = double_of(m, "shadingToonyFactor", 0.9),
                 shift = double_of(m, "shadingShiftFactor", 0.0);
    out.shade_lo = -1.0 + toony - shift, out.shade_hi = 1.0 - toony - shift;
    const std::string mode = string_of(m, "outlineWidthMode", "none");
    out.outline_width = mode == "none" ? 0.0 : std::max(double_of(m, "outlineWidthFactor", 0.0), 0.0);
    out.outline_screen = mode == "screenCoordinates";
    out.outline_color = rgb_of(m, "outlineColorFactor", {0, 0, 0});
    // Unity's v runs up, glTF's down: a scroll up in UniVRM is a scroll to smaller v here.
    out.uv_scroll = {double_of(m, "uvAnimationScrollXSpeedFactor", 0.0),
                     -double_of(m, "uvAnimationScrollYSpeedFactor", 0.0)};
    out.uv_turns = double_of(m, "uvAnimationRotationSpeedFactor", 0.0);
  }
}

// VRM 0.x: materialProperties by material name (MToon 0.x's shading: linearstep(shift, lerp(1, shift,
// toony), n.l)); _OutlineWidth is in centimetres (world) or percent of the screen.
void read_mtoon0(const json& vrm, GltfScene& scene) {
  const json& props = member(vrm, "materialProperties");
  if (!props.is_array()) return;
  for (const json& p : props) {
    if (lower(string_of(p, "shader")).find("mtoon") == std::string::npos) continue;
    const std::string name = string_of(p, "name");
    for (GltfMaterial& material : scene.materials) {
      if (material.name != name) continue;
      const json& f = member(p, "floatProperties");
      const json& v = member(p, "vectorProperties");
      GltfMtoon& out = material.mtoon_shading;
      material.mtoon = true;
      out.shade_color = rgb_of(v, "_ShadeColor", {0.97, 0.81, 0.86});
      const double toony = double_of(f, "_ShadeToony", 0.9), shift = double_of(f, "_ShadeShift", 0.0);
      out.shade_lo = shift, out.shade_hi = shift + (1.0 - toony) * (1.0 - shift);
      const int mode = int_of(f, "_OutlineWidthMode", 0);
      out.outline_width = mode == 0 ? 0.0 : std::max(double_of(f, "_OutlineWidth", 0.0), 0.0) * 0.01;
      out.outline_screen = mode == 2;
      out.outline_color = rgb_of(v, "_OutlineColor", {0, 0, 0});
      out.uv_scroll = {double_of(f, "_UvAnimScrollX", 0.0), -double_of(f, "_UvAnimScrollY", 0.0)};
      out.uv_turns = double_of(f, "_UvAnimRotation", 0.0);
    }
  }
}

void read_vrm(const json& j, GltfScene& scene) {
  const json& extensions = member(j, "extensions");
  read_mtoon1(j, scene);
  if (const json& vrm0 = member(extensions, "VRM"); vrm0.is_object()) read_mtoon0(vrm0, scene);
  if (const json& vrm1 = member(extensions, "VRMC_vrm"); vrm1.is_object())
    read_vrm1(vrm1, scene);
  else if (const json& vrm0 = member(extensions, "VRM"); vrm0.is_object())
    read_vrm0(vrm0, scene);
  if (scene.bones.head >= 0) return;
  // Plain glTF (Ready Player Me, Avaturn, Blender): the bones by their usual names.
  for (std::size_t i = 0; i < scene.nodes.size(); ++i) {
    const std::string n = lower(scene.nodes[i].name);
    // Mixamo-style names ("mixamorig:LeftArm") count without their prefix.
    const std::string b = n.substr(n.find(':') == std::string::npos ? 0 : n.find(':') + 1);
    int* slot = b == "head"                                       ? &scene.bones.head
                : b == "neck"                                     ? &scene.bones.neck
                : b == "lefteye" || b == "eye_l" || b == "eye.l"  ? &scene.bones.left_eye
                : b == "righteye" || b == "eye_r" || b == "eye.r" ? &scene.bones.right_eye
                : b == "leftarm" || b == "leftupperarm" || b == "upperarm_l" || b == "upperarm.l"
                    ? &scene.bones.left_upper_arm
                : b == "rightarm" || b == "rightupperarm" || b == "upperarm_r" || b == "upperarm.r"
                    ? &scene.bones.right_upper_arm
                    : nullptr;
    if (slot && *slot < 0) *slot = static_cast<int>(i);
  }
  if (scene.bones.head >= 0) scene.bones.source = "names";
}

}  // namespace toonface::gltf
