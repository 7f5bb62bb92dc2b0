// libFuzzer target: the ASM tracker model loader (ActiveShapeModel::load, .tfasm).
#include <tracking/asm.h>

#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace toonface;
  const std::string path = fuzz::write_input(data, size, "input.tfasm");
  fuzz::expect_clean([&] {
    ActiveShapeModel model = ActiveShapeModel::load(path);
    if (model.stages().empty() || model.pdm().num_modes() < 1) __builtin_trap();
  });
  return 0;
}
