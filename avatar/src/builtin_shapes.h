#pragma once
// Private helpers of the built-in assets: signed-distance primitives, ray casting, smooth bumps,
// a portable random generator and small mesh builders. Everything here is deterministic: the
// same inputs give the same bits on the same platform (no std:: distributions, whose output is
// implementation-defined).

#include <avatar/mesh.h>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace toonface::builtin_detail {

using V3 = Eigen::Vector3d;

inline double clamp01(double x) { return std::clamp(x, 0.0, 1.0); }

/// Hermite smoothstep from 0 at e0 to 1 at e1 (e0 > e1 allowed: reversed ramp).
inline double smoothstep(double e0, double e1, double x) {
  double t = clamp01((x - e0) / (e1 - e0));
  return t * t * (3.0 - 2.0 * t);
}

/// Polynomial smooth minimum (union) with blend radius k.
inline double smin(double a, double b, double k) {
  if (k <= 0.0) return std::min(a, b);
  double h = clamp01(0.5 + 0.5 * (b - a) / k);
  return b + (a - b) * h - k * h * (1.0 - h);
}
/// Smooth maximum (intersection / subtraction) with blend radius k.
inline double smax(double a, double b, double k) { return -smin(-a, -b, k); }

inline double sd_sphere(const V3& p, const V3& c, double r) { return (p - c).norm() - r; }

/// Approximate ellipsoid distance (good near the surface, which is all ray casting needs).
inline double sd_ellipsoid(const V3& p, const V3& c, const V3& radii) {
  V3 q = p - c;
  double k0 = q.cwiseQuotient(radii).norm();
  double k1 = q.cwiseQuotient(radii.cwiseProduct(radii)).norm();
  if (k1 < 1e-12) return -radii.minCoeff();
  return k0 * (k0 - 1.0) / k1;
}

/// A capsule whose radius goes linearly from ra at a to rb at b.
inline double sd_round_cone(const V3& p, const V3& a, const V3& b, double ra, double rb) {
  V3 ab = b - a;
  double t = clamp01((p - a).dot(ab) / ab.squaredNorm());
  return (p - (a + t * ab)).norm() - (ra + t * (rb - ra));
}

/// A smooth bump: 1 at c, 0 outside the ellipsoid of radii r, C2 in between.
inline double bump(const V3& p, const V3& c, const V3& r) {
  double d2 = (p - c).cwiseQuotient(r).squaredNorm();
  if (d2 >= 1.0) return 0.0;
  double u = 1.0 - d2;
  return u * u * u;
}
inline double bump(const V3& p, const V3& c, double r) { return bump(p, c, V3(r, r, r)); }

/// \brief The outermost root of sdf along o + r d, r in (r_min, r_max], searched inward from r_max
/// by sphere tracing and refined by bisection. Returns r_min if the ray never enters the shape.
template <class Sdf>
double cast_outermost(const V3& o, const V3& d, const Sdf& sdf, double r_max, double r_min) {
  double r = r_max;
  double f = sdf(o + r * d);
  for (int it = 0; it < 400; ++it) {
    double rn = r - std::max(0.6 * f, 0.004);
    if (rn <= r_min) return r_min;
    double fn = sdf(o + rn * d);
    if (fn <= 0.0) {
      double lo = rn, hi = r;  // sdf(lo) <= 0 < sdf(hi)
      for (int k = 0; k < 40; ++k) {
        double mid = 0.5 * (lo + hi);
        (sdf(o + mid * d) > 0.0 ? hi : lo) = mid;
      }
      return 0.5 * (lo + hi);
    }
    r = rn;
    f = fn;
  }
  return r;
}

/// splitmix64: a tiny portable generator, identical output everywhere.
class Random {
 public:
  explicit Random(std::uint64_t seed) : state_(seed * 0x9E3779B97F4A7C15ull + 0x2545F4914F6CDD1Dull) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  /// Uniform in (0, 1).
  double uniform() { return (static_cast<double>(next() >> 11) + 0.5) * (1.0 / 9007199254740992.0); }
  /// Standard normal (Box-Muller).
  double normal() {
    double u1 = uniform(), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }

 private:
  std::uint64_t state_;
};

/// Appends a UV sphere (poles along \p axis) to positions/triangles, outward oriented.
/// Returns the index of its first vertex.
inline int append_uv_sphere(std::vector<V3>& positions, std::vector<Eigen::Vector3i>& triangles,
                            const V3& center, double radius, const V3& axis, int rings, int segments) {
  V3 w = axis.normalized();
  V3 helper = std::abs(w.x()) < 0.9 ? V3(1, 0, 0) : V3(0, 1, 0);
  V3 u = w.cross(helper).normalized();
  V3 v = w.cross(u);
  const int first = static_cast<int>(positions.size());
  positions.push_back(center + radius * w);  // front pole
  for (int r = 1; r < rings; ++r) {
    double polar = M_PI * r / rings;
    for (int s = 0; s < segments; ++s) {
      double az = 2.0 * M_PI * s / segments;
      positions.push_back(
          center + radius * (std::cos(polar) * w + std::sin(polar) * (std::cos(az) * u + std::sin(az) * v)));
    }
  }
  positions.push_back(center - radius * w);  // back pole
  auto ring_vertex = [&](int r, int s) { return first + 1 + (r - 1) * segments + (s % segments); };
  const int back = static_cast<int>(positions.size()) - 1;
  for (int s = 0; s < segments; ++s) {
    triangles.emplace_back(first, ring_vertex(1, s), ring_vertex(1, s + 1));
    for (int r = 1; r + 1 < rings; ++r) {
      triangles.emplace_back(ring_vertex(r, s), ring_vertex(r + 1, s), ring_vertex(r + 1, s + 1));
      triangles.emplace_back(ring_vertex(r, s), ring_vertex(r + 1, s + 1), ring_vertex(r, s + 1));
    }
    triangles.emplace_back(ring_vertex(rings - 1, s), back, ring_vertex(rings - 1, s + 1));
  }
  return first;
}

/// Area-weighted vertex normals (own copy so the assets do not depend on other modules' timing).
inline std::vector<V3> normals_of(const std::vector<V3>& positions,
                                  const std::vector<Eigen::Vector3i>& triangles) {
  std::vector<V3> n(positions.size(), V3::Zero());
  for (const auto& t : triangles) {
    V3 f = (positions[t[1]] - positions[t[0]]).cross(positions[t[2]] - positions[t[0]]);
    for (int k = 0; k < 3; ++k) n[t[k]] += f;
  }
  for (auto& v : n) {
    double len = v.norm();
    if (len > 0) v /= len;
  }
  return n;
}

/// Packs vectors into the Mesh matrices.
inline Points to_points(const std::vector<V3>& p) {
  Points out(static_cast<Eigen::Index>(p.size()), 3);
  for (size_t i = 0; i < p.size(); ++i) out.row(static_cast<Eigen::Index>(i)) = p[i].transpose();
  return out;
}
inline Triangles to_triangles(const std::vector<Eigen::Vector3i>& t) {
  Triangles out(static_cast<Eigen::Index>(t.size()), 3);
  for (size_t i = 0; i < t.size(); ++i) out.row(static_cast<Eigen::Index>(i)) = t[i].transpose();
  return out;
}

}  // namespace toonface::builtin_detail
