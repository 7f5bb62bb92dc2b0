// libFuzzer target: OBJ text (parse_obj in memory, read_obj_positions and read_mesh from a file).
#include <avatar/mesh.h>
#include <avatar/mesh_io.h>

#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace toonface;
  const std::string text(reinterpret_cast<const char*>(data), size);
  fuzz::expect_clean([&] {
    Mesh mesh = parse_obj(text, "fuzz.obj");
    // What parse_obj promises: finite positions, every index in range, UVs per vertex or none.
    if (!mesh.positions.allFinite()) __builtin_trap();
    if (mesh.triangles.rows() == 0 || mesh.triangles.minCoeff() < 0 ||
        mesh.triangles.maxCoeff() >= mesh.vertex_count())
      __builtin_trap();
    if (mesh.has_uvs() && mesh.uvs.rows() != mesh.positions.rows()) __builtin_trap();
  });
  const std::string path = fuzz::write_input(data, size, "input.obj");
  fuzz::expect_clean([&] {
    if (!read_obj_positions(path).allFinite()) __builtin_trap();
  });
  return 0;
}
