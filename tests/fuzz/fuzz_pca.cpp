// libFuzzer target: the PCA head model loader (load_pca, "TFPCA1").
#include <avatar/pca_model.h>

#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace toonface;
  const std::string path = fuzz::write_input(data, size, "input.tfpca");
  fuzz::expect_clean([&] {
    PcaModel model = load_pca(path);
    const int n = model.vertex_count();
    if (model.triangles.rows() > 0 && (model.triangles.minCoeff() < 0 || model.triangles.maxCoeff() >= n))
      __builtin_trap();
    for (int v : model.landmarks)
      if (v < 0 || v >= n) __builtin_trap();
  });
  return 0;
}
