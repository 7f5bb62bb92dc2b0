#include <avatar/gltf_report.h>

#include <array>
#include <map>

namespace toonface {

namespace {

std::string node_name(const GltfScene& scene, int node) {
  if (node < 0) return "";
  const std::string& n = scene.nodes[std::size_t(node)].name;
  return n.empty() ? "node " + std::to_string(node) : n;
}

std::string morph_name(const GltfScene& scene, const GltfMorphRef& r) {
  const GltfMesh& m = scene.meshes[std::size_t(r.mesh)];
  return (m.name.empty() ? "mesh " + std::to_string(r.mesh) : m.name) + "/" +
         m.target_names[std::size_t(r.target)];
}

// ARKit terms as a drive map file writes them: {"jawOpen": 1.0, ...}, or null for none.
nlohmann::json terms_json(const std::vector<ArkitTerm>& terms) {
  if (terms.empty()) return nullptr;
  nlohmann::json out = nlohmann::json::object();
  for (const ArkitTerm& t : terms) out[arkit_names()[std::size_t(t.shape)]] = t.gain;
  return out;
}

const char* alpha_name(GltfAlphaMode mode) {
  return mode == GltfAlphaMode::mask ? "MASK" : mode == GltfAlphaMode::blend ? "BLEND" : "OPAQUE";
}

}  // namespace

nlohmann::json gltf_scene_report(const GltfScene& scene, const GltfDriveMap& drive) {
  using nlohmann::json;
  json meshes = json::array();
  for (std::size_t m = 0; m < scene.meshes.size(); ++m) {
    long vertices = 0, triangles = 0, primitives = 0;
    bool skinned = false;
    for (const GltfPrimitive& p : scene.primitives)
      if (p.mesh == static_cast<int>(m)) {
        ++primitives, vertices += p.positions.rows(), triangles += p.triangles.rows();
        skinned = skinned || p.joints.rows() > 0;
      }
    meshes.push_back({{"name", scene.meshes[m].name},
                      {"primitives", primitives},
                      {"vertices", vertices},
                      {"triangles", triangles},
                      {"skinned", skinned},
                      {"morph_targets", scene.meshes[m].target_names}});
  }
  json materials = json::array();
  for (const GltfMaterial& m : scene.materials)
    materials.push_back({{"name", m.name},
                         {"alpha_mode", alpha_name(m.alpha_mode)},
                         {"textured", m.base_color_image >= 0},
                         {"double_sided", m.double_sided},
                         {"unlit", m.unlit},
                         {"mtoon", m.mtoon}});
  std::map<std::string, int> image_types;
  std::size_t image_bytes = 0;
  for (const GltfImage& im : scene.images) ++image_types[im.mime_type], image_bytes += im.bytes.size();
  json skins = json::array();
  for (const GltfSkin& s : scene.skins) skins.push_back({{"name", s.name}, {"joints", s.joints.size()}});
  json expressions = json::array();
  for (const VrmExpression& e : scene.expressions) {
    json binds = json::array();
    for (const VrmExpression::Bind& b : e.binds) binds.push_back(morph_name(scene, {b.mesh, b.target}));
    expressions.push_back({{"name", e.name},
                           {"preset", e.preset},
                           {"is_binary", e.is_binary},
                           {"morph_target_binds", binds},
                           {"material_color_binds", e.material_color_binds},
                           {"texture_transform_binds", e.texture_transforms.size()},
                           {"override_blink", e.override_blink},
                           {"override_look_at", e.override_look_at},
                           {"override_mouth", e.override_mouth}});
  }
  // The drive in effect: per ARKit shape what it reaches, and the whole map in the drive map file's format.
  std::array<json, kArkitCount> reach;
  json map = json::object(), presets = json::array(), undriven = json::array();
  for (const GltfMorphDrive& d : drive.morphs) {
    for (const ArkitTerm& t : d.terms) reach[std::size_t(t.shape)].push_back(morph_name(scene, d.target));
    map[morph_name(scene, d.target)] = terms_json(d.terms);
  }
  for (const GltfExpressionDrive& d : drive.expressions) {
    const std::string& name = scene.expressions[std::size_t(d.expression)].name;
    if (d.preset >= 0) {
      presets.push_back(name);
      continue;
    }
    for (const ArkitTerm& t : d.terms) reach[std::size_t(t.shape)].push_back("vrm:" + name);
    map["vrm:" + name] = terms_json(d.terms);
  }
  json arkit = json::object();
  for (int k = 0; k < kArkitCount; ++k)
    if (!reach[std::size_t(k)].is_null()) arkit[arkit_names()[std::size_t(k)]] = reach[std::size_t(k)];
  json overrides = json::array();
  for (const GltfDriveOverride& o : drive.overrides) {
    json targets = json::array();
    for (const GltfMorphRef& r : o.targets) targets.push_back(morph_name(scene, r));
    for (int e : o.expressions) targets.push_back("vrm:" + scene.expressions[std::size_t(e)].name);
    overrides.push_back({{"key", o.key}, {"sets", targets}, {"drive", terms_json(o.terms)}});
  }
  for (const GltfMorphRef& r : drive.undriven) undriven.push_back(morph_name(scene, r));
  return {{"file", scene.path},
          {"generator", scene.generator},
          {"vrm", scene.vrm},
          {"extensions_used", scene.extensions_used},
          {"extensions_required", scene.extensions_required},
          {"nodes", scene.nodes.size()},
          {"meshes", meshes},
          {"materials", materials},
          {"images", {{"count", scene.images.size()}, {"bytes", image_bytes}, {"types", image_types}}},
          {"skins", skins},
          {"bones",
           {{"head", node_name(scene, scene.bones.head)},
            {"neck", node_name(scene, scene.bones.neck)},
            {"left_eye", node_name(scene, scene.bones.left_eye)},
            {"right_eye", node_name(scene, scene.bones.right_eye)},
            {"left_upper_arm", node_name(scene, scene.bones.left_upper_arm)},
            {"right_upper_arm", node_name(scene, scene.bones.right_upper_arm)},
            {"source", scene.bones.source}}},
          {"expressions", expressions},
          {"look_at", scene.look_at_type},
          {"drive",
           {{"mode", to_string(drive.mode)},
            {"arkit_shapes_found", drive.arkit_shapes_found},
            {"arkit", arkit},
            {"vrm_presets", presets},
            {"map", map},
            {"drive_map", drive.user_map},
            {"overrides", overrides},
            {"undriven", undriven}}},
          {"warnings", scene.warnings}};
}

}  // namespace toonface
