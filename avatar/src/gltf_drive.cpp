#include <avatar/gltf_drive.h>

#include <algorithm>

namespace toonface {

const std::vector<std::string>& driven_vrm_presets() {
  static const std::vector<std::string> names = {
      "blink", "blinkLeft", "blinkRight", "aa",        "ih",     "ou",       "ee",       "oh",       "happy",
      "angry", "sad",       "relaxed",    "surprised", "lookUp", "lookDown", "lookLeft", "lookRight"};
  return names;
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
  const std::vector<std::string>& presets = driven_vrm_presets();
  for (int e = 0; e < static_cast<int>(scene.expressions.size()); ++e) {
    const VrmExpression& x = scene.expressions[std::size_t(e)];
    if (x.preset && std::find(presets.begin(), presets.end(), x.name) != presets.end())
      map.vrm_presets.push_back(e);
  }
  map.mode = map.arkit_shapes_found >= 10 ? "arkit" : !map.vrm_presets.empty() ? "vrm" : "pose";
  if (map.mode != "vrm") map.vrm_presets.clear();

  // What nothing drives: every morph target outside the chosen route.
  std::vector<GltfMorphRef> driven;
  if (map.mode == "arkit")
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

}  // namespace toonface
