#pragma once
// Small analytic meshes for tests: a triangulated grid on the unit square and an icosphere.
#include <avatar/mesh.h>

#include <map>
#include <utility>
#include <vector>

namespace toonface::test {

/// A (n+1) x (n+1) vertex grid over [0, size]^2 in the z = 0 plane, alternating diagonals.
inline Mesh grid_mesh(int n, double size = 1.0) {
  Mesh m;
  m.positions.resize((n + 1) * (n + 1), 3);
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) m.positions.row(j * (n + 1) + i) << size * i / n, size * j / n, 0.0;
  m.triangles.resize(2 * n * n, 3);
  int t = 0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      int a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      if ((i + j) % 2 == 0) {
        m.triangles.row(t++) << a, b, d;
        m.triangles.row(t++) << a, d, c;
      } else {
        m.triangles.row(t++) << a, b, c;
        m.triangles.row(t++) << b, d, c;
      }
    }
  return m;
}

/// An icosphere of the given radius after \p levels 1-to-4 subdivisions.
inline Mesh icosphere(int levels, double radius = 1.0) {
  const double p = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v = {{-1, p, 0}, {1, p, 0}, {-1, -p, 0}, {1, -p, 0},
                                    {0, -1, p}, {0, 1, p}, {0, -1, -p}, {0, 1, -p},
                                    {p, 0, -1}, {p, 0, 1}, {-p, 0, -1}, {-p, 0, 1}};
  std::vector<Eigen::Vector3i> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                    {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                    {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                    {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (auto& x : v) x.normalize();
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      return mid[key] = static_cast<int>(v.size()) - 1;
    };
    std::vector<Eigen::Vector3i> g;
    for (auto& t : f) {
      int a = midpoint(t[0], t[1]), b = midpoint(t[1], t[2]), c = midpoint(t[2], t[0]);
      g.insert(g.end(), {{t[0], a, c}, {t[1], b, a}, {t[2], c, b}, {a, b, c}});
    }
    f = g;
  }
  Mesh m;
  m.positions.resize(static_cast<Eigen::Index>(v.size()), 3);
  for (size_t i = 0; i < v.size(); ++i)
    m.positions.row(static_cast<Eigen::Index>(i)) = radius * v[i].transpose();
  m.triangles.resize(static_cast<Eigen::Index>(f.size()), 3);
  for (size_t i = 0; i < f.size(); ++i) m.triangles.row(static_cast<Eigen::Index>(i)) = f[i].transpose();
  return m;
}

/// \p m features spread by farthest-point sampling (like real landmarks, never two on one edge).
inline std::vector<int> farthest_features(const Mesh& mesh, int m) {
  std::vector<int> f = {0};
  Eigen::VectorXd d = (mesh.positions.rowwise() - mesh.positions.row(0)).rowwise().norm();
  while (static_cast<int>(f.size()) < m) {
    int next;
    d.maxCoeff(&next);
    f.push_back(next);
    d = d.cwiseMin((mesh.positions.rowwise() - mesh.positions.row(next)).rowwise().norm());
  }
  return f;
}

}  // namespace toonface::test
