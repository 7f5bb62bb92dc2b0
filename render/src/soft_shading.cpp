// RigRenderer's CPU back end, shading pass: per visible pixel the attributes from homogeneous
// barycentrics (perspective-correct, valid for near-clipped triangles too), the toon ramp of
// toon_shaders.h's fragment shader (four pixels at a time with SSE2), texture sampling from a mip chain.
// fwidth is the difference to the next pixel in x plus the next in y, evaluated on the same triangle.
#include "soft_rasterizer.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace toonface {

namespace {

float smoothstep(float e0, float e1, float x) {
  const float t = std::clamp((x - e0) / (e1 - e0), 0.f, 1.f);
  return t * t * (3.f - 2.f * t);
}

// GLSL's band() of the toon shader: an anti-aliased step at edge, width fwidth(x).
float ramp_band(float x, float fw, float edge) {
  const float w = std::max(fw, 1e-3f);
  return smoothstep(edge - w, edge + w, x);
}

std::uint8_t to_unorm8(float c) { return static_cast<std::uint8_t>(std::clamp(c, 0.f, 1.f) * 255.f + 0.5f); }

}  // namespace

void SoftRasterizer::set_textures(const std::vector<Image>& textures) {
  textures_.clear();
  for (const Image& texture : textures) {
    std::vector<Level>& levels = textures_.emplace_back();
    if (texture.empty()) continue;
    levels.push_back({texture.width, texture.height, texture.rgba});
    // Box-filtered chain down to 1x1 (what glGenerateMipmap gives for the even sizes of real textures).
    while (levels.back().width > 1 || levels.back().height > 1) {
      const Level& up = levels.back();
      Level down{std::max(1, up.width / 2), std::max(1, up.height / 2), {}};
      down.rgba.resize(size_t(down.width) * down.height * 4);
      for (int y = 0; y < down.height; ++y)
        for (int x = 0; x < down.width; ++x) {
          const int x0 = std::min(2 * x, up.width - 1), x1 = std::min(2 * x + 1, up.width - 1);
          const int y0 = std::min(2 * y, up.height - 1), y1 = std::min(2 * y + 1, up.height - 1);
          for (int c = 0; c < 4; ++c) {
            const int sum = up.rgba[(size_t(y0) * up.width + x0) * 4 + c] +
                            up.rgba[(size_t(y0) * up.width + x1) * 4 + c] +
                            up.rgba[(size_t(y1) * up.width + x0) * 4 + c] +
                            up.rgba[(size_t(y1) * up.width + x1) * 4 + c];
            down.rgba[(size_t(y) * down.width + x) * 4 + c] = static_cast<std::uint8_t>((sum + 2) / 4);
          }
        }
      levels.push_back(std::move(down));
    }
    for (Level& l : levels)
      l.scale_x = float(l.width) / float(levels[0].width),
      l.scale_y = float(l.height) / float(levels[0].height);
  }
}

void SoftRasterizer::set_texel_uvs(const std::vector<float>& uvs) {
  // In texels of each vertex's texture: the shading pass measures the footprint (mip level) in texels
  // whatever the material, four pixels at a time.
  texel_uvs_.resize(uvs.size());
  for (size_t v = 0; v < vertex_texture_.size(); ++v) {
    const int t = vertex_texture_[v];
    const bool has = t >= 0 && t < int(textures_.size()) && !textures_[size_t(t)].empty();
    const float w = has ? float(textures_[size_t(t)][0].width) : 1.f;
    const float h = has ? float(textures_[size_t(t)][0].height) : 1.f;
    texel_uvs_[2 * v] = uvs[2 * v] * w;
    texel_uvs_[2 * v + 1] = uvs[2 * v + 1] * h;
  }
  uvs_ = texel_uvs_.data();
}

void SoftRasterizer::sample(const std::vector<Level>& levels, float u, float v, float rho, float rgba[4]) {
  // LINEAR_MIPMAP_NEAREST: level round(log2(rho)) (level 0 when magnified), bilinear, REPEAT; (u, v) and
  // rho in texels of level 0.
  int level = 0;
  if (rho > 1.f) {
    // floor(log2(rho * sqrt 2)) from the float's exponent: exact, and no log2 per pixel.
    const float r = rho * 1.41421356f;
    std::uint32_t bits;
    std::memcpy(&bits, &r, sizeof bits);
    level = std::min(static_cast<int>((bits >> 23) & 0xff) - 127, static_cast<int>(levels.size()) - 1);
  }
  const Level& l = levels[size_t(level)];
  const float x = u * l.scale_x - 0.5f, y = v * l.scale_y - 0.5f;
  const float fx = std::floor(x), fy = std::floor(y);
  const float ax = x - fx, ay = y - fy;
  // Wrap: masks for power-of-two sizes (real textures), else a positive modulo.
  auto wrap = [](int i, int n) {
    if ((n & (n - 1)) == 0) return i & (n - 1);
    i %= n;
    return i < 0 ? i + n : i;
  };
  const int ix = static_cast<int>(fx), iy = static_cast<int>(fy);
  const int xa = wrap(ix, l.width), xb = wrap(ix + 1, l.width), ya = wrap(iy, l.height),
            yb = wrap(iy + 1, l.height);
  const std::uint8_t* row_a = &l.rgba[size_t(ya) * l.width * 4];
  const std::uint8_t* row_b = &l.rgba[size_t(yb) * l.width * 4];
  const std::uint8_t *p00 = row_a + 4 * xa, *p10 = row_a + 4 * xb, *p01 = row_b + 4 * xa,
                     *p11 = row_b + 4 * xb;
#if defined(__SSE2__)
  // All four channels at once: texel bytes widened to floats, two lerps in x, one in y.
  const __m128i zero = _mm_setzero_si128();
  auto texel = [&](const std::uint8_t* p) {
    std::int32_t bits;
    std::memcpy(&bits, p, sizeof bits);
    const __m128i b8 = _mm_cvtsi32_si128(bits);
    return _mm_cvtepi32_ps(_mm_unpacklo_epi16(_mm_unpacklo_epi8(b8, zero), zero));
  };
  const __m128 wx = _mm_set1_ps(ax), wy = _mm_set1_ps(ay);
  const __m128 t00 = texel(p00), t10 = texel(p10), t01 = texel(p01), t11 = texel(p11);
  const __m128 top = _mm_add_ps(t00, _mm_mul_ps(wx, _mm_sub_ps(t10, t00)));
  const __m128 bottom = _mm_add_ps(t01, _mm_mul_ps(wx, _mm_sub_ps(t11, t01)));
  const __m128 c =
      _mm_mul_ps(_mm_add_ps(top, _mm_mul_ps(wy, _mm_sub_ps(bottom, top))), _mm_set1_ps(1.f / 255.f));
  _mm_storeu_ps(rgba, c);
#else
  for (int c = 0; c < 4; ++c) {
    const float top = p00[c] + ax * (p10[c] - p00[c]), bottom = p01[c] + ax * (p11[c] - p01[c]);
    rgba[c] = (top + ay * (bottom - top)) * (1.f / 255.f);
  }
#endif
}

void SoftRasterizer::setup_planes(int triangle, Band& band) const {
  // Homogeneous barycentrics c_i(px, py) (px, py in NDC) are linear: c_i = k_i + a_i px + b_i py, and
  // so is sum_i c_i attr_i for every attribute; attr = (sum c_i attr_i) / (sum c_i), perspective-correct.
  const int* tri = triangles_ + 3 * size_t(triangle);
  const Clip* c[3] = {&clip_[size_t(tri[0])], &clip_[size_t(tri[1])], &clip_[size_t(tri[2])]};
  float k[3], a[3], b[3];
  for (int i = 0; i < 3; ++i) {
    const Clip& j = *c[(i + 1) % 3];
    const Clip& m = *c[(i + 2) % 3];
    k[i] = j.x * m.y - m.x * j.y;
    a[i] = m.w * j.y - j.w * m.y;
    b[i] = m.x * j.w - j.x * m.w;
  }
  float attr[3][kAttributes];
  for (int i = 0; i < 3; ++i) {
    const Clip& v = *c[i];
    const float* uv = uvs_ ? uvs_ + 2 * size_t(tri[i]) : nullptr;
    const float values[kAttributes] = {
        1.f, v.nx, v.ny, v.nz, -v.vx, -v.vy, -v.vz, uv ? uv[0] : 0.f, uv ? uv[1] : 0.f};
    std::copy(values, values + kAttributes, attr[i]);
  }
  Planes& p = band.planes[size_t(triangle)];
  for (int m = 0; m < kAttributes; ++m) {
    p.k[m] = k[0] * attr[0][m] + k[1] * attr[1][m] + k[2] * attr[2][m];
    p.a[m] = a[0] * attr[0][m] + a[1] * attr[1][m] + a[2] * attr[2][m];
    p.b[m] = b[0] * attr[0][m] + b[1] * attr[1][m] + b[2] * attr[2][m];
  }
  band.plane_frame[size_t(triangle)] = frame_;
}

namespace {

// The band inputs of the toon shader (n.l, n.h, 1 - max(n.v, 0)) at the sums L (L / L[0] is the
// interpolated normal and to-eye vector), and their fwidth: the change to the next pixel in x (L + da)
// plus in y (L + db), with normalize() linearized (error second order in the per-pixel change). flip:
// a double-sided material seen from behind shades its back face with the normal reversed.
struct Terms {
  float ndl, spec, rim;
  float fw_ndl, fw_spec, fw_rim;
};

Terms toon_terms(const float* L, const float* da, const float* db, const Eigen::Vector3f& light_dir,
                 bool flip) {
  auto dot = [](const float* a, const float* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; };
  auto inv_length = [&](const float* v) {
    const float l2 = dot(v, v);
    return l2 > 0 ? 1.f / std::sqrt(l2) : 0.f;
  };
  const float lx = light_dir.x(), ly = light_dir.y(), lz = light_dir.z();
  const float light[3] = {lx, ly, lz};
  const float sign = L[0] > 0 ? 1.f : -1.f;  // the sums carry the sign of L[0]
  float in = sign * inv_length(L + 1);
  const float iv = sign * inv_length(L + 4);
  if (flip && (L[1] * L[4] + L[2] * L[5] + L[3] * L[6]) < 0) in = -in;
  const float n[3] = {L[1] * in, L[2] * in, L[3] * in}, v[3] = {L[4] * iv, L[5] * iv, L[6] * iv};
  const float h0[3] = {lx + v[0], ly + v[1], lz + v[2]};
  const float ih = inv_length(h0);
  const float h[3] = {h0[0] * ih, h0[1] * ih, h0[2] * ih};
  Terms t;
  t.ndl = dot(n, light);
  t.spec = dot(n, h);
  const float ndv = dot(n, v);
  t.rim = 1.f - std::max(ndv, 0.f);
  t.fw_ndl = t.fw_spec = t.fw_rim = 0;
  for (const float* d : {da, db}) {
    // d(normalize(x)) = (dx - u (u . dx)) / |x| with u = normalize(x).
    float dn[3], dv[3], dh[3];
    const float pn = dot(n, d + 1) * in, pv = dot(v, d + 4) * iv;
    for (int k = 0; k < 3; ++k) dn[k] = d[1 + k] * in - n[k] * pn, dv[k] = d[4 + k] * iv - v[k] * pv;
    const float ph = dot(h, dv);
    for (int k = 0; k < 3; ++k) dh[k] = (dv[k] - h[k] * ph) * ih;
    t.fw_ndl += std::abs(dot(dn, light));
    t.fw_spec += std::abs(dot(dn, h) + dot(n, dh));
    if (ndv > 0) t.fw_rim += std::abs(dot(dn, v) + dot(n, dv));
  }
  return t;
}

}  // namespace

bool SoftRasterizer::surface_texel(int triangle, const Planes& p, float ndc_x, float ndc_y,
                                   float rgba[4]) const {
  const BackEndMaterial& m = mesh_.materials[size_t(triangle_material_[size_t(triangle)])];
  const float sx = 2.f / width_, sy = 2.f / height_;
  const float l0 = p.k[0] + p.a[0] * ndc_x + p.b[0] * ndc_y;
  const float lx = l0 + p.a[0] * sx, ly = l0 + p.b[0] * sy;
  if (l0 == 0.f || lx == 0.f || ly == 0.f) return false;
  for (int c = 0; c < 4; ++c) rgba[c] = 1.f;
  if (m.texture < 0 || !uvs_ || textures_[size_t(m.texture)].empty()) return true;
  const float l7 = p.k[7] + p.a[7] * ndc_x + p.b[7] * ndc_y, l8 = p.k[8] + p.a[8] * ndc_x + p.b[8] * ndc_y;
  const float i0 = 1.f / l0, ix = 1.f / lx, iy = 1.f / ly;
  const float u = l7 * i0, v = l8 * i0;
  const float dux = (l7 + p.a[7] * sx) * ix - u, dvx = (l8 + p.a[8] * sx) * ix - v;
  const float duy = (l7 + p.b[7] * sy) * iy - u, dvy = (l8 + p.b[8] * sy) * iy - v;
  sample(textures_[size_t(m.texture)], u, v,
         std::sqrt(std::max(dux * dux + dvx * dvx, duy * duy + dvy * dvy)), rgba);
  return true;
}

inline void SoftRasterizer::light(const BackEndMaterial& m, const ToonShading& shading, const float* texel,
                                  float ndl, float lit, float high, float spec, float rim,
                                  float rgb[3]) const {
  // One mode per call, then its channel loop (the branches stay out of the loop).
  float albedo[3];
  for (int k = 0; k < 3; ++k) albedo[k] = m.base_color[k] * texel[k];
  if (m.unlit) {
    for (int k = 0; k < 3; ++k) rgb[k] = albedo[k] + m.emissive[k];
  } else if (shading.toon) {
    // The toon ramp of the fragment shader.
    static constexpr float shadow_tint[3] = {0.80f, 0.66f, 0.68f};
    for (int k = 0; k < 3; ++k) {
      const float shadow = albedo[k] * shadow_tint[k];
      float col = shadow + (albedo[k] - shadow) * lit;
      const float bright = std::min(albedo[k] * 1.05f + 0.025f, 1.f);
      col += (bright - col) * (0.5f * high);
      col += 0.10f * spec * lit;
      col += (col * 0.85f + 0.15f - col) * (0.25f * rim * lit);
      rgb[k] = col + m.emissive[k];
    }
  } else if (m.mtoon) {
    const float t = std::clamp((ndl - m.shade_lo) / std::max(m.shade_hi - m.shade_lo, 1e-4f), 0.f, 1.f);
    for (int k = 0; k < 3; ++k) {
      const float shade = m.shade_color[k] * texel[k];
      rgb[k] = shade + (albedo[k] - shade) * t + m.emissive[k];
    }
  } else {
    const float diffuse = shading.ambient + (1.f - shading.ambient) * std::max(ndl, 0.f);
    for (int k = 0; k < 3; ++k) rgb[k] = albedo[k] * diffuse + m.emissive[k];
  }
}

bool SoftRasterizer::shade_pixel(int triangle, const Planes& p, int x, int y, const ToonShading& shading,
                                 float rgba[4]) const {
  const BackEndMaterial& m = mesh_.materials[size_t(triangle_material_[size_t(triangle)])];
  const float sx = 2.f / width_, sy = 2.f / height_;  // NDC per pixel
  const float ndc_x = (x + 0.5f) * sx - 1.f, ndc_y = (y + 0.5f) * sy - 1.f;
  // At the pixel centre; one pixel right and one down for the derivatives.
  float L[kAttributes], da[kAttributes], db[kAttributes];
  for (int k = 0; k < kAttributes; ++k) {
    L[k] = p.k[k] + p.a[k] * ndc_x + p.b[k] * ndc_y;
    da[k] = p.a[k] * sx;
    db[k] = p.b[k] * sy;
  }
  float texel[4];
  if (!surface_texel(triangle, p, ndc_x, ndc_y, texel)) return false;
  if (m.texture < 0)
    for (int k = 0; k < 3; ++k) texel[k] = shading.base_color[k];
  const Terms f = toon_terms(L, da, db, shading.light, m.double_sided);
  const float lit = ramp_band(f.ndl, f.fw_ndl, 0.02f), high = ramp_band(f.ndl, f.fw_ndl, 0.8f);
  const float spec = ramp_band(f.spec, f.fw_spec, 0.985f), rim = ramp_band(f.rim, f.fw_rim, 0.88f);
  light(m, shading, texel, f.ndl, lit, high, spec, rim, rgba);
  rgba[3] = m.base_color[3] * texel[3];
  return true;
}

void SoftRasterizer::shade_band(cv::Mat& bgr, const ToonShading& shading, Band& band) const {
#if defined(__SSE2__)
  shade_rows_sse(bgr, shading, band);
#else
  for (int y = band.min_y; y <= band.max_y; ++y) {
    const std::int32_t* ids = ids_.ptr<std::int32_t>(y);
    cv::Vec3b* out = bgr.ptr<cv::Vec3b>(y);
    for (int x = band.min_x; x <= band.max_x; ++x) {
      const int id = ids[x];
      if (id == 0) continue;
      if (band.plane_frame[size_t(id - 1)] != frame_) setup_planes(id - 1, band);
      float rgba[4];
      if (shade_pixel(id - 1, band.planes[size_t(id - 1)], x, y, shading, rgba))
        out[x] = cv::Vec3b(to_unorm8(rgba[2]), to_unorm8(rgba[1]), to_unorm8(rgba[0]));
    }
  }
#endif
}

#if defined(__SSE2__)
namespace {

// Four pixels at once (SSE2 is part of x86-64): the same arithmetic as toon_terms() and ramp_band(), in
// the same order, so the results are the scalar path's (IEEE division and square root).
struct V3 {
  __m128 x, y, z;
};
inline __m128 dot(const V3& a, const V3& b) {
  return _mm_add_ps(_mm_add_ps(_mm_mul_ps(a.x, b.x), _mm_mul_ps(a.y, b.y)), _mm_mul_ps(a.z, b.z));
}
inline V3 scale(const V3& a, __m128 s) {
  return {_mm_mul_ps(a.x, s), _mm_mul_ps(a.y, s), _mm_mul_ps(a.z, s)};
}
inline __m128 inv_length(const V3& v) {
  const __m128 l2 = dot(v, v);
  const __m128 r = _mm_div_ps(_mm_set1_ps(1.f), _mm_sqrt_ps(l2));
  return _mm_and_ps(_mm_cmpgt_ps(l2, _mm_setzero_ps()), r);
}
inline __m128 abs_ps(__m128 x) { return _mm_and_ps(x, _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff))); }
inline __m128 band_ps(__m128 x, __m128 fw, float edge) {
  const __m128 w = _mm_max_ps(fw, _mm_set1_ps(1e-3f));
  const __m128 e0 = _mm_sub_ps(_mm_set1_ps(edge), w), e1 = _mm_add_ps(_mm_set1_ps(edge), w);
  __m128 t = _mm_div_ps(_mm_sub_ps(x, e0), _mm_sub_ps(e1, e0));
  t = _mm_min_ps(_mm_max_ps(t, _mm_setzero_ps()), _mm_set1_ps(1.f));
  return _mm_mul_ps(_mm_mul_ps(t, t), _mm_sub_ps(_mm_set1_ps(3.f), _mm_add_ps(t, t)));
}

}  // namespace

void SoftRasterizer::shade_rows_sse(cv::Mat& bgr, const ToonShading& shading, Band& band) const {
  const float sx = 2.f / width_, sy = 2.f / height_;
  const bool has_uvs = uvs_ != nullptr;
  const int capacity = width_ + 4;  // as finish() sized the batch
  // Per row: the visible pixels' L, da, db (structure of arrays), then the kernel, then texture + light.
  float* in = band.batch.data();
  auto L = [&](int m) { return in + size_t(m) * capacity; };
  auto A = [&](int m) { return in + size_t(kAttributes + m) * capacity; };
  auto B = [&](int m) { return in + size_t(2 * kAttributes + m) * capacity; };
  float* out_lit = in + size_t(3 * kAttributes) * capacity;
  float *out_high = out_lit + capacity, *out_spec = out_high + capacity, *out_rim = out_spec + capacity;
  float *out_u = out_rim + capacity, *out_v = out_u + capacity, *out_rho = out_v + capacity;
  float *out_ndl = out_rho + capacity, *flip = out_ndl + capacity;
  std::vector<int>& xs = band.xs;
  const V3 light_dir{_mm_set1_ps(shading.light.x()), _mm_set1_ps(shading.light.y()),
                     _mm_set1_ps(shading.light.z())};
  const __m128 zero = _mm_setzero_ps(), one = _mm_set1_ps(1.f);
  const __m128 sign_bit = _mm_castsi128_ps(_mm_set1_epi32(int(0x80000000u)));

  for (int y = band.min_y; y <= band.max_y; ++y) {
    const std::int32_t* ids = ids_.ptr<std::int32_t>(y);
    cv::Vec3b* out = bgr.ptr<cv::Vec3b>(y);
    const float ndc_y = (y + 0.5f) * sy - 1.f;
    int count = 0;
    for (int x = band.min_x; x <= band.max_x; ++x) {
      const int id = ids[x];
      if (id == 0) continue;
      if (band.plane_frame[size_t(id - 1)] != frame_) setup_planes(id - 1, band);
      const Planes& p = band.planes[size_t(id - 1)];
      const float ndc_x = (x + 0.5f) * sx - 1.f;
      for (int m = 0; m < kAttributes; ++m) {
        L(m)[count] = p.k[m] + p.a[m] * ndc_x + p.b[m] * ndc_y;
        A(m)[count] = p.a[m] * sx;
        B(m)[count] = p.b[m] * sy;
      }
      flip[count] =
          any_flags_ && material_flags_[size_t(triangle_material_[size_t(id - 1)])].double_sided ? -1.f : 0.f;
      xs[size_t(count++)] = x;
    }
    if (count == 0) continue;
    for (int i = count; i % 4 != 0; ++i) {  // pad with the last pixel (results unused)
      for (int m = 0; m < kAttributes; ++m)
        L(m)[i] = L(m)[count - 1], A(m)[i] = A(m)[count - 1], B(m)[i] = B(m)[count - 1];
      flip[i] = flip[count - 1];
    }

    for (int i = 0; i < count; i += 4) {
      __m128 l[kAttributes], a[kAttributes], b[kAttributes];
      for (int m = 0; m < kAttributes; ++m)
        l[m] = _mm_loadu_ps(L(m) + i), a[m] = _mm_loadu_ps(A(m) + i), b[m] = _mm_loadu_ps(B(m) + i);
      const __m128 positive = _mm_cmpgt_ps(l[0], zero);
      const __m128 sign = _mm_or_ps(_mm_and_ps(positive, one), _mm_andnot_ps(positive, _mm_set1_ps(-1.f)));
      const V3 N{l[1], l[2], l[3]}, Vv{l[4], l[5], l[6]};
      __m128 inn = _mm_mul_ps(sign, inv_length(N));
      const __m128 iv = _mm_mul_ps(sign, inv_length(Vv));
      // Double-sided and seen from behind: the normal reversed (as the scalar path).
      const __m128 back =
          _mm_and_ps(_mm_cmplt_ps(_mm_loadu_ps(flip + i), zero), _mm_cmplt_ps(dot(N, Vv), zero));
      inn = _mm_xor_ps(inn, _mm_and_ps(back, sign_bit));
      const V3 n = scale(N, inn), v = scale(Vv, iv);
      const V3 h0{_mm_add_ps(light_dir.x, v.x), _mm_add_ps(light_dir.y, v.y), _mm_add_ps(light_dir.z, v.z)};
      const __m128 ih = inv_length(h0);
      const V3 h = scale(h0, ih);
      const __m128 ndl = dot(n, light_dir), spec_in = dot(n, h), ndv = dot(n, v);
      const __m128 rim_in = _mm_sub_ps(one, _mm_max_ps(ndv, zero));
      const __m128 front = _mm_cmpgt_ps(ndv, zero);
      __m128 fw_ndl = zero, fw_spec = zero, fw_rim = zero;
      for (const __m128* d : {a, b}) {
        const __m128 pn = _mm_mul_ps(dot(n, V3{d[1], d[2], d[3]}), inn);
        const __m128 pv = _mm_mul_ps(dot(v, V3{d[4], d[5], d[6]}), iv);
        const V3 dn{_mm_sub_ps(_mm_mul_ps(d[1], inn), _mm_mul_ps(n.x, pn)),
                    _mm_sub_ps(_mm_mul_ps(d[2], inn), _mm_mul_ps(n.y, pn)),
                    _mm_sub_ps(_mm_mul_ps(d[3], inn), _mm_mul_ps(n.z, pn))};
        const V3 dv{_mm_sub_ps(_mm_mul_ps(d[4], iv), _mm_mul_ps(v.x, pv)),
                    _mm_sub_ps(_mm_mul_ps(d[5], iv), _mm_mul_ps(v.y, pv)),
                    _mm_sub_ps(_mm_mul_ps(d[6], iv), _mm_mul_ps(v.z, pv))};
        const __m128 ph = dot(h, dv);
        const V3 dh{_mm_mul_ps(_mm_sub_ps(dv.x, _mm_mul_ps(h.x, ph)), ih),
                    _mm_mul_ps(_mm_sub_ps(dv.y, _mm_mul_ps(h.y, ph)), ih),
                    _mm_mul_ps(_mm_sub_ps(dv.z, _mm_mul_ps(h.z, ph)), ih)};
        fw_ndl = _mm_add_ps(fw_ndl, abs_ps(dot(dn, light_dir)));
        fw_spec = _mm_add_ps(fw_spec, abs_ps(_mm_add_ps(dot(dn, h), dot(n, dh))));
        fw_rim = _mm_add_ps(fw_rim, _mm_and_ps(front, abs_ps(_mm_add_ps(dot(dn, v), dot(n, dv)))));
      }
      _mm_storeu_ps(out_ndl + i, ndl);
      _mm_storeu_ps(out_lit + i, band_ps(ndl, fw_ndl, 0.02f));
      _mm_storeu_ps(out_high + i, band_ps(ndl, fw_ndl, 0.8f));
      _mm_storeu_ps(out_spec + i, band_ps(spec_in, fw_spec, 0.985f));
      _mm_storeu_ps(out_rim + i, band_ps(rim_in, fw_rim, 0.88f));
      if (has_uvs) {  // uv in texels: the footprint rho is in texels too
        const __m128 i0 = _mm_div_ps(one, l[0]), ix = _mm_div_ps(one, _mm_add_ps(l[0], a[0]));
        const __m128 iy = _mm_div_ps(one, _mm_add_ps(l[0], b[0]));
        const __m128 u = _mm_mul_ps(l[7], i0), vv = _mm_mul_ps(l[8], i0);
        const __m128 dux = _mm_sub_ps(_mm_mul_ps(_mm_add_ps(l[7], a[7]), ix), u);
        const __m128 dvx = _mm_sub_ps(_mm_mul_ps(_mm_add_ps(l[8], a[8]), ix), vv);
        const __m128 duy = _mm_sub_ps(_mm_mul_ps(_mm_add_ps(l[7], b[7]), iy), u);
        const __m128 dvy = _mm_sub_ps(_mm_mul_ps(_mm_add_ps(l[8], b[8]), iy), vv);
        const __m128 rx = _mm_add_ps(_mm_mul_ps(dux, dux), _mm_mul_ps(dvx, dvx));
        const __m128 ry = _mm_add_ps(_mm_mul_ps(duy, duy), _mm_mul_ps(dvy, dvy));
        _mm_storeu_ps(out_u + i, u);
        _mm_storeu_ps(out_v + i, vv);
        _mm_storeu_ps(out_rho + i, _mm_sqrt_ps(_mm_max_ps(rx, ry)));
      }
    }

    int last_id = 0;  // runs of pixels share a triangle: its material looked up once a run
    const BackEndMaterial* material = nullptr;
    const std::vector<Level>* levels = nullptr;
    bool sampled = false;
    for (int i = 0; i < count; ++i) {
      const float l0 = L(0)[i];
      if (l0 == 0.f || l0 + A(0)[i] == 0.f || l0 + B(0)[i] == 0.f) continue;  // as the scalar path
      const int x = xs[size_t(i)];
      if (ids[x] != last_id) {
        last_id = ids[x];
        material = &mesh_.materials[size_t(triangle_material_[size_t(last_id - 1)])];
        sampled = material->texture >= 0 && has_uvs && !textures_[size_t(material->texture)].empty();
        if (sampled) levels = &textures_[size_t(material->texture)];
      }
      const BackEndMaterial& m = *material;
      float texel[4] = {shading.base_color[0], shading.base_color[1], shading.base_color[2], 1.f};
      if (sampled)
        sample(*levels, out_u[i], out_v[i], out_rho[i], texel);
      else if (m.texture >= 0)
        texel[0] = texel[1] = texel[2] = 1.f;  // a texture that did not decode: the factor alone
      float rgb[3];
      light(m, shading, texel, out_ndl[i], out_lit[i], out_high[i], out_spec[i], out_rim[i], rgb);
      out[x] = cv::Vec3b(to_unorm8(rgb[2]), to_unorm8(rgb[1]), to_unorm8(rgb[0]));
    }
  }
}
#endif

}  // namespace toonface
