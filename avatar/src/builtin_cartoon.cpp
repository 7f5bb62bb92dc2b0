// The built-in cartoon head: a signed-distance head sampled along the rays of an equiangular cube
// sphere (so its topology differs from the human family's grid), with a mouth slit along a row of the
// front patch, big separate eyeballs sitting in carved sockets (outside the skin along every ray, so
// nothing intersects), UVs from an azimuthal projection around the crown (no seam: its only
// singular point is a small hole under the chin) and a procedural texture painted in direction space.
#include <avatar/builtin.h>

#include "builtin_shapes.h"

#include <array>
#include <cmath>
#include <functional>
#include <map>
#include <stdexcept>

namespace toonface {
namespace {

using namespace builtin_detail;

constexpr double kDeg = M_PI / 180.0;
constexpr int kM = 16;          // half the lattice size of one cube face
constexpr int kMouthRow = -10;  // lattice row of the mouth line on the front face
constexpr int kMouthHalf = 6;   // mouth corners at lattice columns -6 and +6
const V3 kEye(2.75, 1.3, 6.7);  // left eyeball centre
constexpr double kEyeRadius = 1.9;
constexpr double kSocketRadius = 2.2;  // the skin stays this far from the eye centre

double cartoon_sdf(const V3& p) {
  const V3 q(std::abs(p.x()), p.y(), p.z());
  double d = sd_sphere(q, V3(0, 1.6, -0.6), 8.4);                            // big cranium
  d = smin(d, sd_ellipsoid(q, V3(0, -2.6, 1.6), V3(6.6, 5.4, 6.6)), 2.0);    // face
  d = smin(d, sd_ellipsoid(q, V3(0, -6.3, 4.8), V3(2.1, 1.4, 1.9)), 1.6);    // small chin
  d = smin(d, sd_sphere(q, V3(3.5, -2.7, 5.4), 2.3), 1.6);                   // round cheeks
  d = smin(d, sd_ellipsoid(q, V3(8.1, 0.6, -0.6), V3(0.9, 2.2, 1.5)), 0.7);  // ears
  d = smin(d, sd_sphere(q, V3(0, -1.1, 8.5), 1.05), 0.5);                    // button nose
  d = smin(d, sd_ellipsoid(q, V3(0, -4.3, 7.0), V3(2.6, 0.95, 1.0)), 0.7);   // lips
  // Eye sockets: carve the socket sphere's whole shadow cone as seen from the centre, so along every
  // ray through an eyeball the skin lies inside it (the cheeks must not pass in front of the eyes).
  d = smax(d, -sd_round_cone(q, kEye, 2.0 * kEye, kSocketRadius, 2.0 * kSocketRadius), 0.15);
  return d;
}

/// Equiangular cube-sphere direction of lattice point (a, b, c), max(|a|,|b|,|c|) = kM.
V3 lattice_direction(double a, double b, double c) {
  auto warp = [](double x) { return std::tan(M_PI / 4.0 * x / kM); };
  return V3(warp(a), warp(b), warp(c)).normalized();
}

enum class Part { Skin, MouthUpper, MouthLower, Eyeball };

struct CartoonVertex {
  Part part = Part::Skin;
  V3 direction;
};

struct CartoonMesh {
  std::vector<V3> positions;
  std::vector<Eigen::Vector3i> triangles;
  std::vector<CartoonVertex> info;
  std::vector<int> mouth_upper,
      mouth_lower;  // by lattice column a = -kMouthHalf..kMouthHalf (corners shared)
  int eyeball_first[2] = {0, 0};
  int eyeball_count = 0;
};

CartoonMesh build_cartoon() {
  CartoonMesh m;
  std::map<std::array<int, 3>, int> index;
  auto vertex = [&](int a, int b, int c) {
    auto [it, fresh] = index.try_emplace({a, b, c}, static_cast<int>(m.info.size()));
    if (fresh) m.info.push_back({Part::Skin, lattice_direction(a, b, c)});
    return it->second;
  };
  // Mouth slit on the front face (c = kM): the lattice vertex is the lower copy, a new one the upper.
  std::map<int, int> upper_copy;
  auto above = [&](int a, int b, int c, int v) {
    if (c == kM && b == kMouthRow && std::abs(a) < kMouthHalf) {
      auto [it, fresh] = upper_copy.try_emplace(v, static_cast<int>(m.info.size()));
      if (fresh) {
        m.info[v].part = Part::MouthLower;
        V3 d = lattice_direction(a, b + 0.04, c);
        m.info.push_back({Part::MouthUpper, d});
      }
      return it->second;
    }
    return v;
  };
  // Six faces: (origin corner, u axis, v axis) with u x v pointing outward.
  struct Face {
    std::array<int, 3> n, u, v;
  };
  const Face faces[6] = {{{0, 0, 1}, {1, 0, 0}, {0, 1, 0}},  {{0, 0, -1}, {-1, 0, 0}, {0, 1, 0}},
                         {{1, 0, 0}, {0, 0, -1}, {0, 1, 0}}, {{-1, 0, 0}, {0, 0, 1}, {0, 1, 0}},
                         {{0, 1, 0}, {1, 0, 0}, {0, 0, -1}}, {{0, -1, 0}, {1, 0, 0}, {0, 0, 1}}};
  const int bottom_pole = vertex(0, -kM, 0);
  for (const Face& f : faces) {
    auto at = [&](int i, int j) {
      std::array<int, 3> p;
      for (int k = 0; k < 3; ++k) p[k] = f.n[k] * kM + f.u[k] * i + f.v[k] * j;
      return p;
    };
    for (int j = -kM; j < kM; ++j)
      for (int i = -kM; i < kM; ++i) {
        auto pa = at(i, j), pb = at(i + 1, j), pc = at(i + 1, j + 1), pd = at(i, j + 1);
        int a = vertex(pa[0], pa[1], pa[2]), b = vertex(pb[0], pb[1], pb[2]);
        int c = vertex(pc[0], pc[1], pc[2]), d = vertex(pd[0], pd[1], pd[2]);
        a = above(pa[0], pa[1], pa[2], a);  // the quad lies above row j
        b = above(pb[0], pb[1], pb[2], b);
        // Symmetric diagonals on the front face (mirror topology), else a fixed one.
        bool flip = (f.n[2] == 1 && i < 0);
        std::array<Eigen::Vector3i, 2> tri = flip ? std::array<Eigen::Vector3i, 2>{{{a, b, d}, {b, c, d}}}
                                                  : std::array<Eigen::Vector3i, 2>{{{a, b, c}, {a, c, d}}};
        for (const auto& t : tri)
          if (t[0] != bottom_pole && t[1] != bottom_pole && t[2] != bottom_pole) m.triangles.push_back(t);
      }
  }
  // Drop the bottom pole (a small hole under the chin carries the UV map's singular point).
  std::vector<int> remap(m.info.size(), -1);
  std::vector<CartoonVertex> kept;
  for (size_t v = 0; v < m.info.size(); ++v)
    if (static_cast<int>(v) != bottom_pole)
      remap[v] = static_cast<int>(kept.size()), kept.push_back(m.info[v]);
  m.info = kept;
  for (auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) t[k] = remap[t[k]];
  for (int a = -kMouthHalf; a <= kMouthHalf; ++a) {
    int lower = remap[index.at({a, kMouthRow, kM})];
    int upper = std::abs(a) < kMouthHalf ? remap[upper_copy.at(index.at({a, kMouthRow, kM}))] : lower;
    m.mouth_lower.push_back(lower);
    m.mouth_upper.push_back(upper);
  }
  // Cast the skin.
  m.positions.resize(m.info.size());
  for (size_t v = 0; v < m.info.size(); ++v) {
    const V3& d = m.info[v].direction;
    m.positions[v] = cast_outermost(V3::Zero(), d, cartoon_sdf, 30.0, 0.3) * d;
  }
  // Eyeballs.
  std::vector<V3> eye_p;
  std::vector<Eigen::Vector3i> eye_t;
  for (int side = 0; side < 2; ++side) {
    m.eyeball_first[side] = static_cast<int>(m.positions.size() + eye_p.size());
    V3 c(side == 0 ? -kEye.x() : kEye.x(), kEye.y(), kEye.z());
    append_uv_sphere(eye_p, eye_t, c, kEyeRadius, V3(0, 0, 1), 14, 20);
  }
  m.eyeball_count = static_cast<int>(eye_p.size()) / 2;
  const int offset = static_cast<int>(m.positions.size());
  for (const V3& p : eye_p) {
    m.positions.push_back(p);
    m.info.push_back({Part::Eyeball, V3::Zero()});
  }
  for (auto t : eye_t) m.triangles.push_back(t + Eigen::Vector3i::Constant(offset));
  return m;
}

// ---- UVs and texture ----

constexpr double kEyeUv = 0.08;  // eyeball texture: a disc at (kEyeUv, kEyeUv), radius kEyeUv

Eigen::Vector2d skin_uv(const V3& direction) {
  double polar = std::acos(std::clamp(direction.y(), -1.0, 1.0));
  double az = std::atan2(direction.x(), direction.z());
  double rho = 0.5 * polar / M_PI;
  return {0.5 + rho * std::sin(az), 0.5 + rho * std::cos(az)};
}

V3 skin_color(const V3& d) {
  const V3 skin(1.0, 0.82, 0.68), hair(0.36, 0.2, 0.1), blush(0.98, 0.62, 0.58), brow(0.3, 0.17, 0.09);
  double az = std::atan2(d.x(), d.z());
  // Hair: a cap, lower at the back, with a fringe line on the forehead.
  double hairline = 0.52 - 0.32 * (1.0 - std::cos(az)) / 2.0 + 0.05 * std::cos(7.0 * az) * std::cos(az);
  if (d.y() > hairline) return hair;
  V3 c = skin;
  // The mouth line along the slit (the slit itself is a thin cut: paint it so it reads).
  const V3 mouth = lattice_direction(0, kMouthRow, kM);
  const double corner_az = M_PI / 4.0 * kMouthHalf / kM;
  if (std::abs(std::asin(d.y()) - std::asin(mouth.y())) < 0.012 && std::abs(az) < 0.95 * corner_az)
    return V3(0.45, 0.12, 0.12);
  // Brows: arcs above the eyes.
  for (double side : {-1.0, 1.0}) {
    V3 e = V3(side * kEye.x(), kEye.y() + 2.45, kEye.z() + 0.2).normalized();
    V3 q = d - e;
    double along = q.x() * side;
    double arc = q.y() + 1.6 * along * along;
    if (std::abs(along) < 0.2 && std::abs(arc) < 0.022) return brow;
    V3 cheek = V3(side * 3.9, -2.7, 6.6).normalized();
    double b = std::exp(-(d - cheek).squaredNorm() / (2 * 0.07 * 0.07));
    c = c + 0.6 * b * (blush - c);
  }
  return c;
}

V3 eye_color(double r) {  // r in [0, 1] from the pupil centre to the back of the eyeball
  if (r < 0.06) return V3(0.05, 0.04, 0.04);
  if (r < 0.16) return V3(0.22, 0.42, 0.7) * (0.7 + 1.5 * (r - 0.06));
  return V3(0.97, 0.97, 0.97);
}

Image cartoon_texture(int size) {
  Image img;
  img.width = img.height = size;
  img.rgba.assign(static_cast<size_t>(size * size * 4), 255);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      double u = (x + 0.5) / size, v = 1.0 - (y + 0.5) / size;
      V3 c;
      double er = std::hypot(u - kEyeUv, v - kEyeUv) / kEyeUv;
      if (er <= 1.0) {
        c = eye_color(er);
      } else {
        double du = u - 0.5, dv = v - 0.5;
        double rho = std::min(std::hypot(du, dv), 0.5);
        double polar = 2.0 * M_PI * rho, az = std::atan2(du, dv);
        c = skin_color(V3(std::sin(polar) * std::sin(az), std::cos(polar), std::sin(polar) * std::cos(az)));
        // a highlight in the eyes is painted on the eyeball disc below
      }
      std::uint8_t* px = &img.rgba[static_cast<size_t>(4 * (y * size + x))];
      for (int k = 0; k < 3; ++k) px[k] = static_cast<std::uint8_t>(std::clamp(c[k] * 255.0, 0.0, 255.0));
    }
  // eye highlight: a small white dot up-left of the pupil
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      double u = (x + 0.5) / size, v = 1.0 - (y + 0.5) / size;
      if (std::hypot(u - kEyeUv + 0.05 * kEyeUv, v - kEyeUv - 0.06 * kEyeUv) < 0.03 * kEyeUv) {
        std::uint8_t* px = &img.rgba[static_cast<size_t>(4 * (y * size + x))];
        px[0] = px[1] = px[2] = 255;
      }
    }
  return img;
}

// ---- landmarks ----

std::vector<int> cartoon_landmarks(const CartoonMesh& m) {
  auto skin = [&](const V3& target) {
    V3 t = target.normalized();
    int best = -1;
    double best_d = 1e300;
    for (size_t v = 0; v < m.info.size(); ++v) {
      if (m.info[v].part != Part::Skin) continue;
      double dd = (m.info[v].direction - t).squaredNorm();
      if (dd < best_d) best_d = dd, best = static_cast<int>(v);
    }
    return best;
  };
  // Eye contour points: eyeball vertices at a given angle around the gaze (0 = lateral... see below).
  auto eye = [&](int side, double polar_deg, double az_deg) {
    V3 c(side == 0 ? -kEye.x() : kEye.x(), kEye.y(), kEye.z());
    double pa = polar_deg * kDeg, aa = az_deg * kDeg;
    V3 dir(std::sin(pa) * std::cos(aa), std::sin(pa) * std::sin(aa), std::cos(pa));
    V3 target = c + kEyeRadius * dir;
    int best = -1;
    double best_d = 1e300;
    for (int v = m.eyeball_first[side]; v < m.eyeball_first[side] + m.eyeball_count; ++v) {
      double dd = (m.positions[v] - target).squaredNorm();
      if (dd < best_d) best_d = dd, best = v;
    }
    return best;
  };
  auto mirror = [](V3 v) { return V3(-v.x(), v.y(), v.z()); };
  std::vector<int> lm(68, -1);
  const V3 jaw[9] = {{7.6, 1.6, 2.6},  {7.4, -0.3, 3.0}, {7.0, -2.2, 3.6}, {6.3, -3.9, 4.2}, {5.3, -5.3, 4.9},
                     {4.0, -6.3, 5.6}, {2.8, -7.0, 6.1}, {1.4, -7.5, 6.4}, {0.0, -7.7, 6.5}};
  for (int k = 0; k < 9; ++k) {
    lm[16 - k] = skin(jaw[k]);
    if (k < 8) lm[k] = skin(mirror(jaw[k]));
  }
  const V3 brow[5] = {{1.2, 3.5, 7.6}, {2.1, 3.95, 7.4}, {3.1, 4.1, 7.0}, {4.1, 3.85, 6.5}, {4.9, 3.3, 5.8}};
  for (int k = 0; k < 5; ++k) {
    lm[22 + k] = skin(brow[k]);
    lm[21 - k] = skin(mirror(brow[k]));
  }
  const double bridge[4] = {1.6, 0.8, 0.0, -0.9};
  for (int k = 0; k < 4; ++k) lm[27 + k] = skin(V3(0, bridge[k], 8.0));
  lm[33] = skin(V3(0, -2.05, 8.2));
  lm[34] = skin(V3(0.6, -2.0, 8.0));
  lm[35] = skin(V3(1.2, -1.9, 7.8));
  lm[32] = skin(V3(-0.6, -2.0, 8.0));
  lm[31] = skin(V3(-1.2, -1.9, 7.8));
  // Eyes: the visible outline of each eyeball (polar 55 degrees from the gaze).
  // Right eye (x < 0): 36 outer (-x), 39 inner (+x).
  const double pol = 55.0;
  lm[36] = eye(0, pol, 180);
  lm[37] = eye(0, pol, 120);
  lm[38] = eye(0, pol, 60);
  lm[39] = eye(0, pol, 0);
  lm[40] = eye(0, pol, -60);
  lm[41] = eye(0, pol, -120);
  lm[42] = eye(1, pol, 180);
  lm[43] = eye(1, pol, 120);
  lm[44] = eye(1, pol, 60);
  lm[45] = eye(1, pol, 0);
  lm[46] = eye(1, pol, -60);
  lm[47] = eye(1, pol, -120);
  // Mouth: the slit's corners and copies; outer lip points around it.
  const int n = static_cast<int>(m.mouth_upper.size());  // 2 * kMouthHalf + 1
  lm[60] = m.mouth_lower[0];
  lm[64] = m.mouth_lower[n - 1];
  lm[61] = m.mouth_upper[n / 2 - 3];
  lm[62] = m.mouth_upper[n / 2];
  lm[63] = m.mouth_upper[n / 2 + 3];
  lm[65] = m.mouth_lower[n / 2 + 3];
  lm[66] = m.mouth_lower[n / 2];
  lm[67] = m.mouth_lower[n / 2 - 3];
  const double my = -4.25;
  lm[48] = skin(V3(-2.75, my + 0.1, 6.9));
  lm[54] = skin(V3(2.75, my + 0.1, 6.9));
  const V3 upper[3] = {{0.0, my + 0.75, 8.0}, {0.8, my + 0.7, 7.9}, {1.8, my + 0.5, 7.5}};
  lm[51] = skin(upper[0]);
  lm[52] = skin(upper[1]);
  lm[53] = skin(upper[2]);
  lm[50] = skin(mirror(upper[1]));
  lm[49] = skin(mirror(upper[2]));
  const V3 lower[3] = {{0.0, my - 0.85, 7.9}, {1.0, my - 0.75, 7.8}, {1.9, my - 0.5, 7.4}};
  lm[57] = skin(lower[0]);
  lm[56] = skin(lower[1]);
  lm[55] = skin(lower[2]);
  lm[58] = skin(mirror(lower[1]));
  lm[59] = skin(mirror(lower[2]));
  return lm;
}

// ---- expressions ----

ShapeSet cartoon_expressions(const CartoonMesh& m) {
  const size_t n = m.positions.size();
  const std::vector<V3> normals = normals_of(m.positions, m.triangles);
  const double mouth_el = std::asin(lattice_direction(0, kMouthRow, kM).y());
  auto elevation = [&](size_t v) {
    if (m.info[v].part == Part::MouthUpper) return mouth_el + 1e-3;
    if (m.info[v].part == Part::MouthLower) return mouth_el - 1e-3;
    return std::asin(std::clamp(m.info[v].direction.y(), -1.0, 1.0));
  };
  const double mouth_az =
      std::atan(std::tan(M_PI / 4.0 * kMouthHalf / kM));  // corner azimuth on the front face
  ShapeSet set;
  auto field = [&](const std::string& name, double side,
                   const std::function<V3(const V3& q, size_t v, const V3& nrm)>& f) {
    Points d = Points::Zero(static_cast<Eigen::Index>(n), 3);
    for (size_t v = 0; v < n; ++v) {
      if (m.info[v].part == Part::Eyeball) continue;
      V3 q(side * m.positions[v].x(), m.positions[v].y(), m.positions[v].z());
      V3 nn(side * normals[v].x(), normals[v].y(), normals[v].z());
      V3 u = f(q, v, nn);
      d.row(static_cast<Eigen::Index>(v)) << side * u.x(), u.y(), u.z();
    }
    set.names.push_back(name);
    set.deltas.push_back(std::move(d));
  };
  auto both = [&](const std::string& stem, const std::function<V3(const V3&, size_t, const V3&)>& f) {
    field(stem + "_L", 1.0, f);
    field(stem + "_R", -1.0, f);
  };
  // jawOpen: the lower face turns about an axis behind the cheeks.
  {
    const V3 pivot(0.0, 0.5, -1.0);
    const double angle = 18.0 * kDeg;
    Points d = Points::Zero(static_cast<Eigen::Index>(n), 3);
    for (size_t v = 0; v < n; ++v) {
      if (m.info[v].part == Part::Eyeball) continue;
      const V3& p = m.positions[v];
      double el = elevation(v);
      double az = std::atan2(m.info[v].direction.x(), m.info[v].direction.z());
      double outside = smoothstep(mouth_el + 0.12, mouth_el - 0.25, el);
      double inside = el < mouth_el ? 1.0 : 0.0;
      double lateral = smoothstep(0.55 * mouth_az, 1.3 * mouth_az, std::abs(az));
      double w = (inside + (outside - inside) * lateral) * smoothstep(-2.0, 3.0, p.z());
      double a = angle * w;
      V3 r = p - pivot;
      V3 t(r.x(), r.y() * std::cos(a) - r.z() * std::sin(a), r.y() * std::sin(a) + r.z() * std::cos(a));
      d.row(static_cast<Eigen::Index>(v)) = (t - r).transpose();
    }
    set.names.push_back("jawOpen");
    set.deltas.push_back(std::move(d));
  }
  const V3 corner(2.7, -4.25, 6.9);
  both("mouthSmile", [&](const V3& q, size_t, const V3&) -> V3 {
    return bump(q, corner, 2.0) * V3(0.5, 0.9, -0.3) + bump(q, V3(3.5, -2.7, 6.5), 2.2) * V3(0.1, 0.35, 0.2);
  });
  both("mouthFrown",
       [&](const V3& q, size_t, const V3&) -> V3 { return bump(q, corner, 2.1) * V3(0.1, -0.8, 0.0); });
  auto lip_side = [&](size_t v) { return std::clamp((elevation(v) - mouth_el) / 0.05, -1.0, 1.0); };
  {
    Points f = Points::Zero(static_cast<Eigen::Index>(n), 3), p = f;
    for (size_t v = 0; v < n; ++v) {
      if (m.info[v].part == Part::Eyeball) continue;
      const V3& x = m.positions[v];
      double mask = bump(x, V3(0, -4.25, 7.4), V3(3.6, 2.0, 2.6));
      double ux = -0.5 * x.x() / 2.7 * mask;
      f.row(static_cast<Eigen::Index>(v)) << ux, 0.45 * mask * lip_side(v), 0.6 * mask;
      p.row(static_cast<Eigen::Index>(v)) << 1.3 * ux, 0.0, 0.8 * mask;
    }
    set.names.push_back("mouthFunnel");
    set.deltas.push_back(std::move(f));
    set.names.push_back("mouthPucker");
    set.deltas.push_back(std::move(p));
  }
  both("browInnerUp", [](const V3& q, size_t, const V3&) -> V3 {
    return bump(q, V3(1.5, 4.0, 7.3), V3(2.0, 1.6, 2.4)) * V3(0, 0.7, 0);
  });
  both("browOuterUp", [](const V3& q, size_t, const V3&) -> V3 {
    return bump(q, V3(4.3, 3.8, 6.3), V3(2.2, 1.6, 2.4)) * V3(0, 0.7, 0);
  });
  both("browDown", [](const V3& q, size_t, const V3&) -> V3 {
    // Moves the brow skin down and in, but fades out before the socket rim so it never enters an eye.
    return bump(q, V3(2.6, 4.4, 7.0), V3(2.6, 1.3, 2.4)) * V3(-0.25, -0.35, 0.05);
  });
  // Eyes: the eyeball squashes vertically (a cartoon blink: linear, so every weight stays inside
  // the socket) or stretches a little (wide).
  auto eye_scale = [&](const std::string& name, int side, double scale) {
    Points d = Points::Zero(static_cast<Eigen::Index>(n), 3);
    for (int v = m.eyeball_first[side]; v < m.eyeball_first[side] + m.eyeball_count; ++v)
      d(v, 1) = (scale - 1.0) * (m.positions[v].y() - kEye.y());
    set.names.push_back(name);
    set.deltas.push_back(std::move(d));
  };
  eye_scale("eyeBlink_L", 1, 0.08);
  eye_scale("eyeBlink_R", 0, 0.08);
  eye_scale("eyeWide_L", 1, 1.05);
  eye_scale("eyeWide_R", 0, 1.05);
  both("cheekPuff",
       [](const V3& q, size_t, const V3& nrm) -> V3 { return 0.9 * bump(q, V3(3.6, -3.0, 5.8), 2.6) * nrm; });
  ShapeSet ordered;
  for (const std::string& name : builtin_expression_names()) {
    int k = set.find(name);
    if (k < 0) throw std::logic_error("builtin-cartoon: expression " + name + " not generated");
    ordered.names.push_back(name);
    ordered.deltas.push_back(set.deltas[k]);
  }
  return ordered;
}

}  // namespace

BlendshapeRig builtin_cartoon_rig() {
  const CartoonMesh m = build_cartoon();
  BlendshapeRig rig;
  rig.name = "builtin-cartoon";
  rig.neutral.positions = to_points(m.positions);
  rig.neutral.triangles = to_triangles(m.triangles);
  rig.neutral.uvs.resize(static_cast<Eigen::Index>(m.positions.size()), 2);
  for (size_t v = 0; v < m.positions.size(); ++v) {
    Eigen::Vector2d uv;
    if (m.info[v].part == Part::Eyeball) {
      int side = static_cast<int>(v) >= m.eyeball_first[1] ? 1 : 0;
      V3 c(side == 0 ? -kEye.x() : kEye.x(), kEye.y(), kEye.z());
      V3 d = (m.positions[v] - c).normalized();
      double r = std::acos(std::clamp(d.z(), -1.0, 1.0)) / M_PI;
      double az = std::atan2(d.y(), d.x());
      uv = Eigen::Vector2d(kEyeUv + 0.98 * kEyeUv * r * std::cos(az),
                           kEyeUv + 0.98 * kEyeUv * r * std::sin(az));
    } else {
      uv = skin_uv(m.info[v].direction);
    }
    rig.neutral.uvs.row(static_cast<Eigen::Index>(v)) = uv.transpose();
  }
  rig.neutral.features = cartoon_landmarks(m);
  rig.expressions = cartoon_expressions(m);
  rig.texture = cartoon_texture(512);
  return rig;
}

}  // namespace toonface
