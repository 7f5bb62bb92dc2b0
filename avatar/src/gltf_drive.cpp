#include <avatar/gltf_drive.h>

#include <avatar/vrm_expressions.h>
#include <avatar/vrm_presets.h>

#include <algorithm>

namespace toonface {

const char* to_string(GltfDriveMode mode) {
  return mode == GltfDriveMode::arkit ? "arkit" : mode == GltfDriveMode::vrm ? "vrm" : "pose";
}

GltfDriveMap map_tracker_outputs(const GltfScene& scene) {
  GltfDriveMap map;
  for (int m = 0; m < static_cast<int>(scene.meshes.size()); ++m) {
    const std::vector<std::string>& names = scene.meshes[std::size_t(m)].target_names;
    for (int t = 0; t < static_cast<int>(names.size()); ++t)
      if (const int k = arkit_index_any_spelling(names[std::size_t(t)]); k >= 0)
        map.arkit[std::size_t(k)].push_back({m, t});
  }
  map.arkit_shapes_found = static_cast<int>(
      std::count_if(map.arkit.begin(), map.arkit.end(), [](const auto& refs) { return !refs.empty(); }));
  for (int e = 0; e < static_cast<int>(scene.expressions.size()); ++e) {
    const VrmExpression& x = scene.expressions[std::size_t(e)];
    for (int k = 0; k < kVrmPresetCount && x.preset; ++k)
      if (x.name == vrm1_preset_name(k)) {
        map.vrm_presets.push_back(e);
        map.vrm_preset_of.push_back(k);
      }
  }
  map.mode = map.arkit_shapes_found >= 10 ? GltfDriveMode::arkit
             : !map.vrm_presets.empty()   ? GltfDriveMode::vrm
                                          : GltfDriveMode::pose;
  if (map.mode != GltfDriveMode::vrm) map.vrm_presets.clear(), map.vrm_preset_of.clear();

  // What nothing drives: every morph target outside the chosen route.
  std::vector<GltfMorphRef> driven;
  if (map.mode == GltfDriveMode::arkit)
    for (const auto& refs : map.arkit) driven.insert(driven.end(), refs.begin(), refs.end());
  for (int e : map.vrm_presets)
    for (const VrmExpression::Bind& b : scene.expressions[std::size_t(e)].binds)
      driven.push_back({b.mesh, b.target});
  for (int m = 0; m < static_cast<int>(scene.meshes.size()); ++m)
    for (int t = 0; t < static_cast<int>(scene.meshes[std::size_t(m)].target_names.size()); ++t)
      if (std::find(driven.begin(), driven.end(), GltfMorphRef{m, t}) == driven.end())
        map.undriven.push_back({m, t});
  return map;
}

std::vector<double> vrm_expression_weights(const GltfScene& scene, const GltfDriveMap& map,
                                           const ArkitWeights& arkit) {
  std::vector<double> out(scene.expressions.size(), 0.0);
  if (map.mode != GltfDriveMode::vrm) return out;
  const VrmWeights vrm = vrm_from_arkit(arkit);
  for (std::size_t i = 0; i < map.vrm_presets.size(); ++i)
    out[std::size_t(map.vrm_presets[i])] = vrm[std::size_t(map.vrm_preset_of[i])];
  return out;
}

std::vector<Eigen::VectorXd> morph_weights(const GltfScene& scene, const GltfDriveMap& map,
                                           const ArkitWeights& arkit) {
  std::vector<Eigen::VectorXd> out;
  for (const GltfMesh& m : scene.meshes)
    out.push_back(Eigen::VectorXd::Zero(Eigen::Index(m.target_names.size())));
  if (map.mode == GltfDriveMode::arkit)
    for (int k = 0; k < kArkitCount; ++k)
      for (const GltfMorphRef& r : map.arkit[std::size_t(k)])
        out[std::size_t(r.mesh)][r.target] = arkit[std::size_t(k)];
  if (map.mode == GltfDriveMode::vrm)
    out = evaluate_vrm_expressions(scene, vrm_expression_weights(scene, map, arkit)).morph;
  for (Eigen::VectorXd& w : out) w = w.cwiseMax(0.0).cwiseMin(1.0);  // NaN-free: inputs are clamped too
  return out;
}

}  // namespace toonface
