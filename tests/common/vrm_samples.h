#pragma once
// The VRM 1.0 specification's isBinary / override samples (../shared/data/avatars/vrm-samples): drawn
// right they show green check marks, drawn wrong red ones (their README). Shared by the preview's and the
// renderer's tests.
#include <avatar/gltf_scene.h>

#include "test_data.h"

#include <opencv2/core.hpp>

#include <string>

namespace toonface::test {

/// \brief A sample by its folder name, e.g. "VRMC_vrm_expressions_isBinary_Overrides".
inline GltfScene vrm_sample(const std::string& name) {
  return load_gltf_scene(data_file("avatars/vrm-samples/" + name + "/" + name + ".vrm"));
}

/// \brief The fractions of a picture that are the samples' green and red.
struct CheckMarks {
  double green = 0, red = 0;
};

/// \brief The green and red of \p bgr (CV_8UC3).
inline CheckMarks check_marks(const cv::Mat& bgr) {
  CheckMarks c;
  const double n = double(bgr.total());
  for (auto it = bgr.begin<cv::Vec3b>(); it != bgr.end<cv::Vec3b>(); ++it) {
    const int b = (*it)[0], g = (*it)[1], r = (*it)[2];
    c.green += (g > 100 && g > r + 50 && g > b + 50) / n;
    c.red += (r > 120 && r > g + 60 && r > b + 60) / n;
  }
  return c;
}

}  // namespace toonface::test
