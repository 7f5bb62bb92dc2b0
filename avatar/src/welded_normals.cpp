#include <avatar/welded_normals.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace toonface {

WeldedNormals::WeldedNormals(const Triangles& triangles, std::vector<int> weld) : weld_(std::move(weld)) {
  const int n = vertex_count();
  for (int v = 0; v < n; ++v) {
    const int r = weld_[size_t(v)];
    if (r < 0 || r > v || weld_[size_t(r)] != r)
      throw std::invalid_argument("weld map entry " + std::to_string(v) + " -> " + std::to_string(r) +
                                  " is not a first vertex of its group");
  }
  corners_.reserve(6 * size_t(triangles.rows()));
  for (Eigen::Index t = 0; t < triangles.rows(); ++t) {
    for (int k = 0; k < 3; ++k)
      if (triangles(t, k) < 0 || triangles(t, k) >= n)
        throw std::invalid_argument("triangle " + std::to_string(t) + " has vertex " +
                                    std::to_string(triangles(t, k)) + " outside [0, " + std::to_string(n) +
                                    ")");
    for (int k = 0; k < 3; ++k) corners_.push_back(triangles(t, k));
    for (int k = 0; k < 3; ++k) corners_.push_back(weld_[size_t(triangles(t, k))]);
  }
}

void WeldedNormals::compute(const PointsF& positions, PointsF& normals) const {
  const Eigen::Index n = vertex_count();
  normals.resize(n, 3);
  normals.setZero();
  const float* __restrict p = positions.data();
  float* __restrict out = normals.data();  // the sums sit on each group's representative until normalised
  const int* c = corners_.data();
  for (const int* end = c + corners_.size(); c != end; c += 6) {
    const size_t a = 3 * size_t(c[0]), b = 3 * size_t(c[1]), d = 3 * size_t(c[2]);
    const float e1[3] = {p[b] - p[a], p[b + 1] - p[a + 1], p[b + 2] - p[a + 2]};
    const float e2[3] = {p[d] - p[a], p[d + 1] - p[a + 1], p[d + 2] - p[a + 2]};
    const float f[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                        e1[0] * e2[1] - e1[1] * e2[0]};  // length = 2 * area: area weighting
    for (int k = 3; k < 6; ++k) {
      float* s = out + 3 * size_t(c[k]);
      s[0] += f[0];
      s[1] += f[1];
      s[2] += f[2];
    }
  }
  // Representatives come first in their groups: normalise them in place, copy them to the others.
  for (Eigen::Index v = 0; v < n; ++v) {
    float* s = out + 3 * size_t(v);
    const size_t r = size_t(weld_[size_t(v)]);
    if (r != size_t(v)) {
      const float* u = out + 3 * r;
      s[0] = u[0], s[1] = u[1], s[2] = u[2];
      continue;
    }
    const float length = std::sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
    const float inv = length > 0 ? 1.f / length : 0.f;
    s[0] *= inv, s[1] *= inv, s[2] *= inv;
  }
}

}  // namespace toonface
