// libFuzzer target: 300-W .pts landmark files (read_pts).
#include <tracking/landmarks.h>

#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace toonface;
  const std::string path = fuzz::write_input(data, size, "input.pts");
  fuzz::expect_clean([&] {
    Landmarks shape = read_pts(path);
    if (!all_finite(shape)) __builtin_trap();
  });
  return 0;
}
