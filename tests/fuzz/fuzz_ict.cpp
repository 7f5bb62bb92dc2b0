// libFuzzer target: the ICT-FaceKit pack loader (load_ict_pack). The input is head_skin_shapes.bin;
// head_skin.obj (a 9 x 9 grid, 81 vertices) and landmarks_ibug68.txt (vertices 0..67) are fixed and
// valid, so the fuzzer spends its time in the binary reader.
#include <avatar/rig.h>

#include <fstream>

#include "fuzz_input.h"

namespace {

void write_fixed_files() {
  const auto dir = toonface::fuzz::scratch_folder();
  std::ofstream obj(dir / "head_skin.obj");
  for (int y = 0; y < 9; ++y)
    for (int x = 0; x < 9; ++x) obj << "v " << x << " " << y << " 0\n";
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) {
      int a = y * 9 + x + 1;
      obj << "f " << a << " " << a + 1 << " " << a + 10 << " " << a + 9 << "\n";
    }
  std::ofstream lm(dir / "landmarks_ibug68.txt");
  for (int k = 0; k < 68; ++k) lm << k << "\n";
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace toonface;
  static const bool fixed = (write_fixed_files(), true);
  (void)fixed;
  fuzz::write_input(data, size, "head_skin_shapes.bin");
  fuzz::expect_clean([&] {
    BlendshapeRig rig = load_ict_pack(fuzz::scratch_folder().string());
    if (rig.neutral.vertex_count() != 81) __builtin_trap();
    validate(rig);
  });
  return 0;
}
