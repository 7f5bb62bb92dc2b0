// libFuzzer target: the eye-openness model loader (EyeOpennessModel::load, .tfeye text).
#include <tracking/eye_openness_model.h>

#include "fuzz_input.h"

#include <cmath>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace toonface;
  const std::string path = fuzz::write_input(data, size, "input.tfeye");
  fuzz::expect_clean([&] {
    const EyeOpennessModel model = EyeOpennessModel::load(path);
    if (!(model.open_reference() > model.closed_reference())) __builtin_trap();
    const cv::Mat patch(32, 48, CV_8U, cv::Scalar(128));
    if (!std::isfinite(model.predict(patch))) __builtin_trap();
  });
  return 0;
}
