// libFuzzer target: PLY files (ASCII and binary little-endian) through read_mesh.
#include <avatar/mesh.h>
#include <avatar/mesh_io.h>

#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace toonface;
  const std::string path = fuzz::write_input(data, size, "input.ply");
  fuzz::expect_clean([&] {
    Mesh mesh = read_mesh(path);
    if (!mesh.positions.allFinite()) __builtin_trap();
    if (mesh.triangles.rows() == 0 || mesh.triangles.minCoeff() < 0 ||
        mesh.triangles.maxCoeff() >= mesh.vertex_count())
      __builtin_trap();
  });
  return 0;
}
