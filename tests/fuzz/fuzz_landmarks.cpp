// libFuzzer target: landmark index files (read_landmarks) checked against a mesh size (check_landmarks).
// The first input byte picks the vertex count the list is checked against.
#include <avatar/mesh_io.h>

#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace toonface;
  if (size == 0) return 0;
  const int vertex_count = static_cast<int>(data[0]) * 64 - 1;  // -1 .. 16319, a negative count included
  const std::string path = fuzz::write_input(data + 1, size - 1, "input.txt");
  fuzz::expect_clean([&] {
    std::vector<int> landmarks = read_landmarks(path);
    if (landmarks.empty()) __builtin_trap();
    for (int v : landmarks)
      if (v < 0) __builtin_trap();
    check_landmarks(landmarks, vertex_count, "fuzz landmarks");
    for (int v : landmarks)
      if (v >= vertex_count) __builtin_trap();
  });
  return 0;
}
