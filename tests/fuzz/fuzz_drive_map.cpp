// libFuzzer target: users' drive maps (parse_drive_map) on a fixed avatar built here (meshes with ARKit
// and other names, a name with '/', an unnamed mesh, two meshes of one name, VRM presets, a binary one
// overriding blinks, a custom expression). Where a map is accepted, the morph and expression weights
// must be one per target / expression and in [0, 1], the report must serialise, and the report's map
// must read back as a drive map.
#include <avatar/gltf_drive.h>
#include <avatar/gltf_drive_map.h>
#include <avatar/gltf_report.h>

#include "fuzz_input.h"

#include <string>
#include <vector>

namespace {

toonface::GltfScene fixed_scene() {
  using namespace toonface;
  GltfScene s;
  s.path = "fuzz.vrm";
  s.meshes = {{"Head", {"jawOpen", "mouthOpen", "eyeBlinkLeft", "eyeBlink_R", "smile", "a/b"}},
              {"Teeth", {"jawOpen", "mouthOpen"}},
              {"", {"mouthOpen"}},
              {"Head", {"smile"}}};
  VrmExpression aa, happy, blink, puff;
  aa.name = "aa", aa.preset = true, aa.binds = {{0, 1, 1.0}};
  happy.name = "happy", happy.preset = true, happy.is_binary = true, happy.override_blink = "block";
  happy.binds = {{0, 4, 1.0}, {3, 0, 0.5}};
  blink.name = "blink", blink.preset = true, blink.binds = {{0, 2, 1.0}, {0, 3, 1.0}};
  puff.name = "puff", puff.binds = {{1, 1, 0.5}};
  s.expressions = {aa, happy, blink, puff};
  return s;
}

void check(const toonface::GltfScene& s, const toonface::GltfDriveMap& map) {
  using namespace toonface;
  for (double level : {0.0, 0.5, 1.0}) {
    ArkitWeights a;
    a.fill(level);
    const std::vector<double> e = vrm_expression_weights(s, map, a);
    if (e.size() != s.expressions.size()) __builtin_trap();
    for (double w : e)
      if (!(w >= 0.0 && w <= 1.0)) __builtin_trap();
    const std::vector<Eigen::VectorXd> w = morph_weights(s, map, a);
    if (w.size() != s.meshes.size()) __builtin_trap();
    for (std::size_t m = 0; m < w.size(); ++m) {
      if (w[m].size() != Eigen::Index(s.meshes[m].target_names.size())) __builtin_trap();
      for (Eigen::Index t = 0; t < w[m].size(); ++t)
        if (!(w[m][t] >= 0.0 && w[m][t] <= 1.0)) __builtin_trap();
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace toonface;
  static const GltfScene scene = fixed_scene();
  static const GltfDriveMap automatic = map_tracker_outputs(scene);
  const std::string text(reinterpret_cast<const char*>(data), size);
  fuzz::expect_clean([&] {
    const GltfDriveMap map = parse_drive_map(text, "input.json", scene, automatic);
    check(scene, map);
    const nlohmann::json report = gltf_scene_report(scene, map);
    (void)report.dump();
    // The report's map is a drive map of this avatar: reading it back must not fail.
    try {
      check(scene, parse_drive_map(report["drive"]["map"].dump(), "report", scene, automatic));
    } catch (const std::runtime_error&) {
      __builtin_trap();
    }
  });
  return 0;
}
