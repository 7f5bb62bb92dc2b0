// libFuzzer target: avatar.json of an avatar folder (load_avatar). The folder's avatar.glb is fixed and
// valid (a 4 x 4 grid with one morph target, written once by save_avatar); the input is avatar.json.
#include <avatar/avatar_format.h>

#include "fuzz_input.h"

namespace {

void write_fixed_avatar(const std::string& folder) {
  using namespace toonface;
  BlendshapeRig rig;
  rig.name = "fuzz";
  const int n = 4;
  rig.neutral.positions.resize(n * n, 3);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) rig.neutral.positions.row(y * n + x) << x, y, 0;
  rig.neutral.triangles.resize(2 * (n - 1) * (n - 1), 3);
  int t = 0;
  for (int y = 0; y + 1 < n; ++y)
    for (int x = 0; x + 1 < n; ++x) {
      const int a = y * n + x;
      rig.neutral.triangles.row(t++) << a, a + 1, a + n + 1;
      rig.neutral.triangles.row(t++) << a, a + n + 1, a + n;
    }
  rig.neutral.features = {0, 5, 10};
  rig.expressions.names = {"jawOpen"};
  rig.expressions.deltas = {Points::Constant(n * n, 3, 0.1)};
  save_avatar(rig, folder);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace toonface;
  static const std::string folder = [] {
    const std::string f = (fuzz::scratch_folder() / "avatar").string();
    write_fixed_avatar(f);
    return f;
  }();
  fuzz::write_input(data, size, "avatar/avatar.json");
  fuzz::expect_clean([&] {
    AvatarInfo info;
    BlendshapeRig rig = load_avatar(folder, &info);
    for (int v : rig.neutral.features)
      if (v < 0 || v >= rig.vertex_count()) __builtin_trap();
  });
  return 0;
}
