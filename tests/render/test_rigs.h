#pragma once
// Small rigs built in code for the render tests: an icosphere head with a nose (so that turns show)
// and one "jawOpen" blendshape that pulls the lower half down.
#include <avatar/rig.h>

#include <Eigen/Geometry>

#include <cmath>
#include <map>
#include <utility>

namespace toonface::test {

/// A unit icosphere, \p subdivisions times refined (10 * 4^s + 2 vertices), CCW from outside.
inline Mesh icosphere(int subdivisions) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                                    {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                                    {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<Eigen::Vector3i> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                    {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                    {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                    {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (auto& p : v) p.normalize();
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<int, int>, int> midpoint;
    auto mid = [&](int a, int b) {
      auto key = std::minmax(a, b);
      auto it = midpoint.find(key);
      if (it != midpoint.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      return midpoint[key] = static_cast<int>(v.size()) - 1;
    };
    std::vector<Eigen::Vector3i> refined;
    for (const auto& tri : f) {
      int a = mid(tri[0], tri[1]), b = mid(tri[1], tri[2]), c = mid(tri[2], tri[0]);
      refined.push_back({tri[0], a, c});
      refined.push_back({tri[1], b, a});
      refined.push_back({tri[2], c, b});
      refined.push_back({a, b, c});
    }
    f = std::move(refined);
  }
  Mesh mesh;
  mesh.positions.resize(static_cast<Eigen::Index>(v.size()), 3);
  for (size_t i = 0; i < v.size(); ++i) mesh.positions.row(Eigen::Index(i)) = v[i].transpose();
  mesh.triangles.resize(static_cast<Eigen::Index>(f.size()), 3);
  for (size_t i = 0; i < f.size(); ++i) mesh.triangles.row(Eigen::Index(i)) = f[i].transpose();
  return mesh;
}

/// A head-sized (radius 10) sphere with a nose bump at +z and one expression "jawOpen" that moves
/// the lower half down; optional spherical UVs and a two-colour texture (red left, blue right half).
inline BlendshapeRig sphere_rig(int subdivisions = 3, bool textured = false) {
  BlendshapeRig rig;
  rig.name = "test-sphere";
  rig.neutral = icosphere(subdivisions);
  Points& p = rig.neutral.positions;
  const Eigen::Index n = p.rows();
  for (Eigen::Index i = 0; i < n; ++i) {
    Eigen::Vector3d q = p.row(i).transpose();
    const double nose =
        std::exp(-((q - Eigen::Vector3d(0, 0, 1)).squaredNorm()) / 0.04);  // a bump at the front
    p.row(i) = (10.0 * q * (1.0 + 0.35 * nose)).transpose();
  }
  Points jaw = Points::Zero(n, 3);
  for (Eigen::Index i = 0; i < n; ++i)
    if (p(i, 1) < 0) jaw(i, 1) = 0.6 * p(i, 1);  // stretch the lower half by 60%
  rig.expressions.names = {"jawOpen"};
  rig.expressions.deltas = {jaw};
  if (textured) {
    rig.neutral.uvs.resize(n, 2);
    for (Eigen::Index i = 0; i < n; ++i) {
      rig.neutral.uvs(i, 0) = p(i, 0) < 0 ? 0.25 : 0.75;  // viewer's left half samples the red half
      rig.neutral.uvs(i, 1) = 0.5;
    }
    rig.texture.width = 2;
    rig.texture.height = 2;
    rig.texture.rgba = {230, 30, 30, 255, 30, 30, 230, 255, 230, 30, 30, 255, 30, 30, 230, 255};
  }
  return rig;
}

}  // namespace toonface::test
