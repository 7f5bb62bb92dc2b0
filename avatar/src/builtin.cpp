// Shared parts of the built-in assets: expression names, deterministic identity samples, checksums.
#include <avatar/builtin.h>

#include "builtin_shapes.h"

#include <cstdio>
#include <cstring>

namespace toonface {

const std::vector<std::string>& builtin_expression_names() {
  // ICT-FaceKit / ARKit names (ICT splits browInnerUp and cheekPuff into _L/_R; so do we, so that
  // a solver written for ICT drives the built-in rigs unchanged).
  static const std::vector<std::string> names = {
      "jawOpen",       "mouthSmile_L", "mouthSmile_R",  "mouthFrown_L",  "mouthFrown_R",
      "mouthFunnel",   "mouthPucker",  "browInnerUp_L", "browInnerUp_R", "browOuterUp_L",
      "browOuterUp_R", "browDown_L",   "browDown_R",    "eyeBlink_L",    "eyeBlink_R",
      "eyeWide_L",     "eyeWide_R",    "cheekPuff_L",   "cheekPuff_R"};
  return names;
}

Eigen::VectorXd builtin_identity_coefficients(std::uint64_t seed, int count) {
  builtin_detail::Random random(seed);
  Eigen::VectorXd a(count);
  for (int k = 0; k < count; ++k) a[k] = random.normal();
  return a;
}

std::string positions_checksum(const Points& positions) {
  std::uint64_t h = 1469598103934665603ull;
  const auto* bytes = reinterpret_cast<const unsigned char*>(positions.data());
  const size_t n = static_cast<size_t>(positions.size()) * sizeof(double);
  for (size_t i = 0; i < n; ++i) h = (h ^ bytes[i]) * 1099511628211ull;
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(h));
  return text;
}

}  // namespace toonface
