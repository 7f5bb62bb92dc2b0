// libFuzzer target: glTF 2.0 binary avatars (read_glb, .glb).
#include <avatar/avatar_format.h>

#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace toonface;
  const std::string path = fuzz::write_input(data, size, "input.glb");
  fuzz::expect_clean([&] {
    BlendshapeRig rig = read_glb(path);
    validate(rig);
  });
  return 0;
}
