// libFuzzer target: the eye-state labels reader (read_eye_state_labels, clip line + frame,state CSV).
#include <tracking/eye_state_labels.h>

#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace toonface;
  const std::string path = fuzz::write_input(data, size, "input.csv");
  fuzz::expect_clean([&] {
    const EyeStateLabels labels = read_eye_state_labels(path);
    if (labels.clip.empty()) __builtin_trap();
    for (std::size_t i = 0; i < labels.frames.size(); ++i)
      if (labels.frames[i].frame < 0 || (i > 0 && labels.frames[i].frame <= labels.frames[i - 1].frame))
        __builtin_trap();
  });
  return 0;
}
