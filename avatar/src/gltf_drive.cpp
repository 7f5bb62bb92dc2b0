#include <avatar/gltf_drive.h>

#include <avatar/vrm_expressions.h>
#include <avatar/vrm_presets.h>

#include <algorithm>

namespace toonface {

namespace {

// The sum of the terms clamped to [0, 1]; NaN (a broken input) counts as 0.
double drive_weight(const std::vector<ArkitTerm>& terms, const ArkitWeights& arkit) {
  double w = 0.0;
  for (const ArkitTerm& t : terms) w += t.gain * arkit[std::size_t(t.shape)];
  return w > 0.0 ? (w < 1.0 ? w : 1.0) : 0.0;
}

}  // namespace

const char* to_string(GltfDriveMode mode) {
  return mode == GltfDriveMode::arkit ? "arkit" : mode == GltfDriveMode::vrm ? "vrm" : "pose";
}

GltfDriveMap map_tracker_outputs(const GltfScene& scene) {
  GltfDriveMap map;
  for (int m = 0; m < static_cast<int>(scene.meshes.size()); ++m) {
    const std::vector<std::string>& names = scene.meshes[std::size_t(m)].target_names;
    for (int t = 0; t < static_cast<int>(names.size()); ++t)
      if (const int k = arkit_index_any_spelling(names[std::size_t(t)]); k >= 0) {
        map.arkit[std::size_t(k)].push_back({m, t});
        map.morphs.push_back({{m, t}, {{k, 1.0}}});
      }
  }
  map.arkit_shapes_found = static_cast<int>(
      std::count_if(map.arkit.begin(), map.arkit.end(), [](const auto& refs) { return !refs.empty(); }));
  for (int e = 0; e < static_cast<int>(scene.expressions.size()); ++e) {
    const VrmExpression& x = scene.expressions[std::size_t(e)];
    for (int k = 0; k < kVrmPresetCount && x.preset; ++k)
      if (x.name == vrm1_preset_name(k)) {
        map.expressions.push_back({e, k, {}});
        break;
      }
  }
  map.mode = map.arkit_shapes_found >= 10 ? GltfDriveMode::arkit
             : !map.expressions.empty()   ? GltfDriveMode::vrm
                                          : GltfDriveMode::pose;
  if (map.mode != GltfDriveMode::arkit) map.morphs.clear();
  if (map.mode != GltfDriveMode::vrm) map.expressions.clear();
  map.undriven = undriven_targets(scene, map);
  return map;
}

std::vector<GltfMorphRef> undriven_targets(const GltfScene& scene, const GltfDriveMap& map) {
  // 0: still, 1: held at 0 by map.morphs, 2: moving.
  std::vector<std::vector<int>> state;
  for (const GltfMesh& m : scene.meshes) state.emplace_back(m.target_names.size(), 0);
  for (const GltfExpressionDrive& d : map.expressions)
    if (d.preset >= 0 || !d.terms.empty())
      for (const VrmExpression::Bind& b : scene.expressions[std::size_t(d.expression)].binds)
        state[std::size_t(b.mesh)][std::size_t(b.target)] = 2;
  for (const GltfMorphDrive& d : map.morphs)
    state[std::size_t(d.target.mesh)][std::size_t(d.target.target)] = d.terms.empty() ? 1 : 2;
  std::vector<GltfMorphRef> out;
  for (int m = 0; m < static_cast<int>(state.size()); ++m)
    for (int t = 0; t < static_cast<int>(state[std::size_t(m)].size()); ++t)
      if (state[std::size_t(m)][std::size_t(t)] != 2) out.push_back({m, t});
  return out;
}

std::vector<double> vrm_expression_weights(const GltfScene& scene, const GltfDriveMap& map,
                                           const ArkitWeights& arkit) {
  std::vector<double> out(scene.expressions.size(), 0.0);
  const bool presets = std::any_of(map.expressions.begin(), map.expressions.end(),
                                   [](const GltfExpressionDrive& d) { return d.preset >= 0; });
  const VrmWeights vrm = presets ? vrm_from_arkit(arkit) : VrmWeights{};
  for (const GltfExpressionDrive& d : map.expressions)
    out[std::size_t(d.expression)] =
        d.preset >= 0 ? vrm[std::size_t(d.preset)] : drive_weight(d.terms, arkit);
  return out;
}

std::vector<Eigen::VectorXd> morph_weights(const GltfScene& scene, const GltfDriveMap& map,
                                           const ArkitWeights& arkit) {
  std::vector<Eigen::VectorXd> out;
  if (!map.expressions.empty())
    out = evaluate_vrm_expressions(scene, vrm_expression_weights(scene, map, arkit)).morph;
  else
    for (const GltfMesh& m : scene.meshes)
      out.push_back(Eigen::VectorXd::Zero(Eigen::Index(m.target_names.size())));
  for (const GltfMorphDrive& d : map.morphs)
    out[std::size_t(d.target.mesh)][d.target.target] = drive_weight(d.terms, arkit);
  return out;  // each in [0, 1]: drive_weight() and evaluate_vrm_expressions() clamp
}

}  // namespace toonface
