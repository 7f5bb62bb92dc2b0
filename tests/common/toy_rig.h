#pragma once
// A small rig for solver tests: 68 landmark vertices on a curved face-sized patch (cm) and six
// expressions that move different landmark groups; no data needed.
#include <avatar/rig.h>

#include <random>
#include <utility>
#include <vector>

namespace toonface::test {

inline BlendshapeRig toy_rig() {
  BlendshapeRig rig;
  rig.name = "toy";
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(-7, 7), uy(-9, 7), ud(-1, 1);
  rig.neutral.positions.resize(68, 3);
  for (int j = 0; j < 68; ++j) {
    const double x = ux(rng), y = uy(rng);
    rig.neutral.positions.row(j) << x, y, 9.0 - 0.08 * x * x - 0.03 * y * y;
    rig.neutral.features.push_back(j);
  }
  const std::vector<std::pair<int, int>> ranges = {{48, 68}, {48, 60}, {17, 22}, {22, 27}, {36, 42}, {0, 17}};
  for (const auto& [first, last] : ranges) {
    Points d = Points::Zero(68, 3);
    for (int j = first; j < last; ++j) d.row(j) << ud(rng), ud(rng), 0.3 * ud(rng);
    rig.expressions.deltas.push_back(d);
  }
  rig.expressions.names = {"jawOpen", "mouthPucker", "browDown_L", "browDown_R", "eyeBlink_R", "jawLeft"};
  return rig;
}

}  // namespace toonface::test
