// RigRenderer's CPU back end, shading pass: per visible pixel the attributes from homogeneous
// barycentrics (perspective-correct, valid for near-clipped triangles too), the toon ramp of
// toon_shaders.h's fragment shader, texture sampling from a mip chain. fwidth (the anti-aliasing width of
// the ramp's band edges, and the texture footprint) is the screen-space slope at the pixel: of the
// vertices' lighting terms interpolated, not of the per-pixel normalizations (the same to first order on
// smooth surfaces, and far less work). With SSE2 a row's pixels are shaded in runs of one triangle, four
// at a time, with the triangle's planes broadcast.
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

[[maybe_unused]] std::uint8_t to_unorm8(float c) {
  return static_cast<std::uint8_t>(std::clamp(c, 0.f, 1.f) * 255.f + 0.5f);
}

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

int SoftRasterizer::mip_level(const std::vector<Level>& levels, float rho) {
  if (!(rho > 1.f)) return 0;
  // floor(log2(rho * sqrt 2)) from the float's exponent: exact, and no log2 per pixel.
  const float r = rho * 1.41421356f;
  std::uint32_t bits;
  std::memcpy(&bits, &r, sizeof bits);
  return std::min(static_cast<int>((bits >> 23) & 0xff) - 127, static_cast<int>(levels.size()) - 1);
}

__attribute__((always_inline)) inline void SoftRasterizer::sample(const std::vector<Level>& levels, float u,
                                                                  float v, float rho, float rgba[4]) {
  // LINEAR_MIPMAP_NEAREST: level round(log2(rho)) (level 0 when magnified), bilinear, REPEAT; (u, v) and
  // rho in texels of level 0.
  const Level& l = levels[size_t(mip_level(levels, rho))];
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
        1.f, v.nx, v.ny, v.nz, -v.vx, -v.vy, -v.vz, v.ndl, v.ndh, v.ndv, uv ? uv[0] : 0.f, uv ? uv[1] : 0.f};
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

// The fwidth (|d/dx| + |d/dy| per pixel) of the attribute m = L[m] / L[0] at a pixel: the slope of a ratio
// of planes, (d L[m] - value d L[0]) / L[0], with da, db the planes' steps to the next pixel.
float slope(const float* L, const float* da, const float* db, float i0, int m) {
  const float value = L[m] * i0;
  return (std::abs(da[m] - value * da[0]) + std::abs(db[m] - value * db[0])) * std::abs(i0);
}

// The band inputs of the toon shader (n.l, n.h, 1 - max(n.v, 0)) at the sums L (L / L[0] is the
// interpolated normal and to-eye vector) and their fwidth, from the vertex terms' slopes. flip: a
// double-sided material seen from behind shades its back face with the normal reversed.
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
  const float i0 = 1.f / L[0];
  t.fw_ndl = slope(L, da, db, i0, 7);
  t.fw_spec = slope(L, da, db, i0, 8);
  t.fw_rim = ndv > 0 ? slope(L, da, db, i0, 9) : 0.f;
  return t;
}

}  // namespace

bool SoftRasterizer::surface_texel(int triangle, const Planes& p, float ndc_x, float ndc_y,
                                   float rgba[4]) const {
  const BackEndMaterial& m = mesh_.materials[size_t(triangle_material_[size_t(triangle)])];
  const float sx = 2.f / width_, sy = 2.f / height_;
  float L[kAttributes], da[kAttributes], db[kAttributes];
  for (int k : {0, 10, 11}) {
    L[k] = p.k[k] + p.a[k] * ndc_x + p.b[k] * ndc_y;
    da[k] = p.a[k] * sx;
    db[k] = p.b[k] * sy;
  }
  if (L[0] == 0.f) return false;
  for (int c = 0; c < 4; ++c) rgba[c] = 1.f;
  if (m.texture < 0 || !uvs_ || textures_[size_t(m.texture)].empty()) return true;
  const float i0 = 1.f / L[0];
  const float u = L[10] * i0, v = L[11] * i0;
  const float dux = (da[10] - u * da[0]) * i0, dvx = (da[11] - v * da[0]) * i0;
  const float duy = (db[10] - u * db[0]) * i0, dvy = (db[11] - v * db[0]) * i0;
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

// Four pixels at once (SSE2 is part of x86-64): the arithmetic of toon_terms(), ramp_band(), light() and
// to_unorm8(), in the same order.
struct V3 {
  __m128 x, y, z;
};
inline __m128 dot(const V3& a, const V3& b) {
  return _mm_add_ps(_mm_add_ps(_mm_mul_ps(a.x, b.x), _mm_mul_ps(a.y, b.y)), _mm_mul_ps(a.z, b.z));
}
inline V3 scale(const V3& a, __m128 s) {
  return {_mm_mul_ps(a.x, s), _mm_mul_ps(a.y, s), _mm_mul_ps(a.z, s)};
}
// The hardware's 12-bit estimates refined by one Newton step (about 22 bits): a quarter of the cost of
// IEEE division and square root, far below a colour step.
inline __m128 reciprocal(__m128 x) {
  const __m128 r = _mm_rcp_ps(x);
  return _mm_mul_ps(r, _mm_sub_ps(_mm_set1_ps(2.f), _mm_mul_ps(x, r)));
}
inline __m128 inv_length(const V3& v) {
  const __m128 l2 = dot(v, v);
  const __m128 r = _mm_rsqrt_ps(l2);
  const __m128 refined = _mm_mul_ps(
      r, _mm_sub_ps(_mm_set1_ps(1.5f), _mm_mul_ps(_mm_mul_ps(_mm_set1_ps(0.5f), l2), _mm_mul_ps(r, r))));
  return _mm_and_ps(_mm_cmpgt_ps(l2, _mm_setzero_ps()), refined);
}
inline __m128 abs_ps(__m128 x) { return _mm_and_ps(x, _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff))); }
// ramp_band() given w = max(fw, 1e-3) and 1 / (2 w).
inline __m128 band_ps(__m128 x, __m128 w, __m128 inv_2w, float edge) {
  __m128 t = _mm_mul_ps(_mm_add_ps(_mm_sub_ps(x, _mm_set1_ps(edge)), w), inv_2w);
  t = _mm_min_ps(_mm_max_ps(t, _mm_setzero_ps()), _mm_set1_ps(1.f));
  return _mm_mul_ps(_mm_mul_ps(t, t), _mm_sub_ps(_mm_set1_ps(3.f), _mm_add_ps(t, t)));
}
struct BandWidth {
  __m128 w, inv_2w;
};
inline BandWidth band_width(__m128 fw) {
  const __m128 w = _mm_max_ps(fw, _mm_set1_ps(1e-3f));
  return {w, _mm_mul_ps(_mm_set1_ps(0.5f), reciprocal(w))};
}
inline __m128 lerp_ps(__m128 a, __m128 b, __m128 t) { return _mm_add_ps(a, _mm_mul_ps(_mm_sub_ps(b, a), t)); }
// slope() for four pixels: fwidth of L[m] / L[0], value given.
inline __m128 slope_ps(__m128 da_m, __m128 db_m, __m128 da0, __m128 db0, __m128 i0, __m128 value) {
  return _mm_mul_ps(_mm_add_ps(abs_ps(_mm_sub_ps(da_m, _mm_mul_ps(value, da0))),
                               abs_ps(_mm_sub_ps(db_m, _mm_mul_ps(value, db0)))),
                    abs_ps(i0));
}

// light() for four pixels: texel and rgb per channel (R, G, B), four pixels each.
void light_ps(const BackEndMaterial& m, const ToonShading& shading, const __m128* texel, __m128 ndl,
              __m128 lit, __m128 high, __m128 spec, __m128 rim, __m128* rgb) {
  __m128 albedo[3];
  for (int k = 0; k < 3; ++k) albedo[k] = _mm_mul_ps(_mm_set1_ps(m.base_color[k]), texel[k]);
  if (m.unlit) {
    for (int k = 0; k < 3; ++k) rgb[k] = _mm_add_ps(albedo[k], _mm_set1_ps(m.emissive[k]));
  } else if (shading.toon) {
    static constexpr float shadow_tint[3] = {0.80f, 0.66f, 0.68f};
    const __m128 half_high = _mm_mul_ps(_mm_set1_ps(0.5f), high);
    const __m128 spec_lit = _mm_mul_ps(_mm_mul_ps(_mm_set1_ps(0.10f), spec), lit);
    const __m128 rim_lit = _mm_mul_ps(_mm_mul_ps(_mm_set1_ps(0.25f), rim), lit);
    for (int k = 0; k < 3; ++k) {
      const __m128 shadow = _mm_mul_ps(albedo[k], _mm_set1_ps(shadow_tint[k]));
      __m128 col = lerp_ps(shadow, albedo[k], lit);
      const __m128 bright = _mm_min_ps(
          _mm_add_ps(_mm_mul_ps(albedo[k], _mm_set1_ps(1.05f)), _mm_set1_ps(0.025f)), _mm_set1_ps(1.f));
      col = lerp_ps(col, bright, half_high);
      col = _mm_add_ps(col, spec_lit);
      col = lerp_ps(col, _mm_add_ps(_mm_mul_ps(col, _mm_set1_ps(0.85f)), _mm_set1_ps(0.15f)), rim_lit);
      rgb[k] = _mm_add_ps(col, _mm_set1_ps(m.emissive[k]));
    }
  } else if (m.mtoon) {
    const __m128 t = _mm_min_ps(_mm_max_ps(_mm_div_ps(_mm_sub_ps(ndl, _mm_set1_ps(m.shade_lo)),
                                                      _mm_set1_ps(std::max(m.shade_hi - m.shade_lo, 1e-4f))),
                                           _mm_setzero_ps()),
                                _mm_set1_ps(1.f));
    for (int k = 0; k < 3; ++k) {
      const __m128 shade = _mm_mul_ps(_mm_set1_ps(m.shade_color[k]), texel[k]);
      rgb[k] = _mm_add_ps(lerp_ps(shade, albedo[k], t), _mm_set1_ps(m.emissive[k]));
    }
  } else {
    const __m128 diffuse =
        _mm_add_ps(_mm_set1_ps(shading.ambient),
                   _mm_mul_ps(_mm_set1_ps(1.f - shading.ambient), _mm_max_ps(ndl, _mm_setzero_ps())));
    for (int k = 0; k < 3; ++k)
      rgb[k] = _mm_add_ps(_mm_mul_ps(albedo[k], diffuse), _mm_set1_ps(m.emissive[k]));
  }
}

}  // namespace

void SoftRasterizer::sample4(const std::vector<Level>& levels, const float* u, const float* v, float rho,
                             int valid, float* rgb) {
  // sample() for four pixels of one mip level (the first valid pixel's: GL picks one per 2x2 quad too).
  const Level& l = levels[size_t(mip_level(levels, rho))];
  const bool pow2 = (l.width & (l.width - 1)) == 0 && (l.height & (l.height - 1)) == 0;
  if (!pow2) {  // a positive modulo per pixel: sample() each
    for (int i = 0; i < 4; ++i) {
      float rgba[4] = {1, 1, 1, 1};
      if (valid & (1 << i)) sample(levels, u[i], v[i], rho, rgba);
      for (int k = 0; k < 3; ++k) rgb[4 * k + i] = rgba[k];
    }
    return;
  }
  const __m128 x = _mm_sub_ps(_mm_mul_ps(_mm_loadu_ps(u), _mm_set1_ps(l.scale_x)), _mm_set1_ps(0.5f));
  const __m128 y = _mm_sub_ps(_mm_mul_ps(_mm_loadu_ps(v), _mm_set1_ps(l.scale_y)), _mm_set1_ps(0.5f));
  auto floor_ps = [](__m128 a) {  // SSE2 has no floor: truncate, then one down where that rounded up
    const __m128 t = _mm_cvtepi32_ps(_mm_cvttps_epi32(a));
    return _mm_sub_ps(t, _mm_and_ps(_mm_cmpgt_ps(t, a), _mm_set1_ps(1.f)));
  };
  const __m128 fx = floor_ps(x), fy = floor_ps(y);
  const __m128 ax = _mm_sub_ps(x, fx), ay = _mm_sub_ps(y, fy);
  const __m128i mx = _mm_set1_epi32(l.width - 1), my = _mm_set1_epi32(l.height - 1), one = _mm_set1_epi32(1);
  const __m128i ix = _mm_cvttps_epi32(fx), iy = _mm_cvttps_epi32(fy);
  alignas(16) std::int32_t xa[4], xb[4], ya[4], yb[4];
  _mm_store_si128(reinterpret_cast<__m128i*>(xa), _mm_and_si128(ix, mx));
  _mm_store_si128(reinterpret_cast<__m128i*>(xb), _mm_and_si128(_mm_add_epi32(ix, one), mx));
  _mm_store_si128(reinterpret_cast<__m128i*>(ya), _mm_and_si128(iy, my));
  _mm_store_si128(reinterpret_cast<__m128i*>(yb), _mm_and_si128(_mm_add_epi32(iy, one), my));
  alignas(16) std::uint32_t t00[4] = {}, t10[4] = {}, t01[4] = {}, t11[4] = {};
  const std::uint8_t* texels = l.rgba.data();
  for (int i = 0; i < 4; ++i) {
    if (!(valid & (1 << i))) continue;
    const std::uint8_t* row_a = texels + size_t(ya[i]) * l.width * 4;
    const std::uint8_t* row_b = texels + size_t(yb[i]) * l.width * 4;
    std::memcpy(&t00[i], row_a + 4 * xa[i], 4);
    std::memcpy(&t10[i], row_a + 4 * xb[i], 4);
    std::memcpy(&t01[i], row_b + 4 * xa[i], 4);
    std::memcpy(&t11[i], row_b + 4 * xb[i], 4);
  }
  const __m128i q00 = _mm_load_si128(reinterpret_cast<const __m128i*>(t00));
  const __m128i q10 = _mm_load_si128(reinterpret_cast<const __m128i*>(t10));
  const __m128i q01 = _mm_load_si128(reinterpret_cast<const __m128i*>(t01));
  const __m128i q11 = _mm_load_si128(reinterpret_cast<const __m128i*>(t11));
  const __m128i byte = _mm_set1_epi32(0xff);
  for (int k = 0; k < 3; ++k) {  // channel k of the four pixels: two lerps in x, one in y (as sample())
    auto channel = [&](__m128i q) { return _mm_cvtepi32_ps(_mm_and_si128(_mm_srli_epi32(q, 8 * k), byte)); };
    const __m128 c00 = channel(q00), c10 = channel(q10), c01 = channel(q01), c11 = channel(q11);
    const __m128 top = _mm_add_ps(c00, _mm_mul_ps(ax, _mm_sub_ps(c10, c00)));
    const __m128 bottom = _mm_add_ps(c01, _mm_mul_ps(ax, _mm_sub_ps(c11, c01)));
    _mm_storeu_ps(rgb + 4 * k, _mm_mul_ps(_mm_add_ps(top, _mm_mul_ps(ay, _mm_sub_ps(bottom, top))),
                                          _mm_set1_ps(1.f / 255.f)));
  }
}

void SoftRasterizer::shade_rows_sse(cv::Mat& bgr, const ToonShading& shading, Band& band) const {
  for (int y = band.min_y; y <= band.max_y; ++y) {
    const std::int32_t* ids = ids_.ptr<std::int32_t>(y);
    std::uint8_t* out = bgr.ptr<std::uint8_t>(y);
    for (int x = band.min_x; x <= band.max_x;) {  // runs of pixels of one triangle
      const int id = ids[x];
      if (id == 0) {
        ++x;
        continue;
      }
      int end = x + 1;
      while (end <= band.max_x && ids[end] == id) ++end;
      shade_run_sse(out, y, x, end, id - 1, shading, band);
      x = end;
    }
  }
}

void SoftRasterizer::shade_run_sse(std::uint8_t* out, int y, int x0, int x1, int triangle,
                                   const ToonShading& shading, Band& band) const {
  if (band.plane_frame[size_t(triangle)] != frame_) setup_planes(triangle, band);
  const Planes& p = band.planes[size_t(triangle)];
  const BackEndMaterial& m = mesh_.materials[size_t(triangle_material_[size_t(triangle)])];
  const bool sampled = m.texture >= 0 && uvs_ && !textures_[size_t(m.texture)].empty();
  __m128 flat[3];  // without a texture the shading's colour; with one that did not decode, the factor alone
  for (int k = 0; k < 3; ++k) flat[k] = _mm_set1_ps(m.texture >= 0 ? 1.f : shading.base_color[k]);
  const float sx = 2.f / width_, sy = 2.f / height_;
  const float ndc_y = (y + 0.5f) * sy - 1.f;
  // The triangle's planes along this row, L[m](ndc_x) = row[m] + a[m] ndc_x, and their steps per pixel.
  __m128 row[kAttributes], a[kAttributes], da[kAttributes], db[kAttributes];
  for (int k = 0; k < kAttributes; ++k) {
    row[k] = _mm_set1_ps(p.k[k] + p.b[k] * ndc_y);
    a[k] = _mm_set1_ps(p.a[k]);
    da[k] = _mm_set1_ps(p.a[k] * sx);
    db[k] = _mm_set1_ps(p.b[k] * sy);
  }
  const V3 light_dir{_mm_set1_ps(shading.light.x()), _mm_set1_ps(shading.light.y()),
                     _mm_set1_ps(shading.light.z())};
  const __m128 zero = _mm_setzero_ps(), one = _mm_set1_ps(1.f);
  const __m128 sign_bit = _mm_castsi128_ps(_mm_set1_epi32(int(0x80000000u)));
  const __m128 lanes = _mm_set_ps(3.5f, 2.5f, 1.5f, 0.5f);
  for (int x = x0; x < x1; x += 4) {
    const int n = std::min(4, x1 - x);
    const __m128 ndc_x =
        _mm_sub_ps(_mm_mul_ps(_mm_add_ps(_mm_set1_ps(float(x)), lanes), _mm_set1_ps(sx)), one);
    __m128 L[kAttributes];
    for (int k = 0; k < kAttributes; ++k) L[k] = _mm_add_ps(row[k], _mm_mul_ps(a[k], ndc_x));
    const int valid = _mm_movemask_ps(_mm_cmpneq_ps(L[0], zero)) & ((1 << n) - 1);  // degenerate: not drawn
    if (valid == 0) continue;
    // The normal and to-eye vector, normalized (the sums carry the sign of L[0]).
    const __m128 positive = _mm_cmpgt_ps(L[0], zero);
    const __m128 sign = _mm_or_ps(_mm_and_ps(positive, one), _mm_andnot_ps(positive, _mm_set1_ps(-1.f)));
    const V3 N{L[1], L[2], L[3]}, Vv{L[4], L[5], L[6]};
    __m128 inn = _mm_mul_ps(sign, inv_length(N));
    const __m128 iv = _mm_mul_ps(sign, inv_length(Vv));
    if (m.double_sided)  // seen from behind: the normal reversed
      inn = _mm_xor_ps(inn, _mm_and_ps(_mm_cmplt_ps(dot(N, Vv), zero), sign_bit));
    const V3 nrm = scale(N, inn), v = scale(Vv, iv);
    const V3 h0{_mm_add_ps(light_dir.x, v.x), _mm_add_ps(light_dir.y, v.y), _mm_add_ps(light_dir.z, v.z)};
    const V3 h = scale(h0, inv_length(h0));
    const __m128 ndl = dot(nrm, light_dir), spec_in = dot(nrm, h), ndv = dot(nrm, v);
    const __m128 rim_in = _mm_sub_ps(one, _mm_max_ps(ndv, zero));
    // fwidth from the vertex terms' slopes.
    const __m128 i0 = reciprocal(L[0]);
    const __m128 fw_ndl = slope_ps(da[7], db[7], da[0], db[0], i0, _mm_mul_ps(L[7], i0));
    const __m128 fw_spec = slope_ps(da[8], db[8], da[0], db[0], i0, _mm_mul_ps(L[8], i0));
    const __m128 fw_rim =
        _mm_and_ps(_mm_cmpgt_ps(ndv, zero), slope_ps(da[9], db[9], da[0], db[0], i0, _mm_mul_ps(L[9], i0)));
    const BandWidth bw_ndl = band_width(fw_ndl), bw_spec = band_width(fw_spec), bw_rim = band_width(fw_rim);
    const __m128 lit = band_ps(ndl, bw_ndl.w, bw_ndl.inv_2w, 0.02f);
    const __m128 high = band_ps(ndl, bw_ndl.w, bw_ndl.inv_2w, 0.8f);
    const __m128 spec = band_ps(spec_in, bw_spec.w, bw_spec.inv_2w, 0.985f);
    const __m128 rim = band_ps(rim_in, bw_rim.w, bw_rim.inv_2w, 0.88f);

    __m128 texel[3] = {flat[0], flat[1], flat[2]};
    if (sampled) {  // uv in texels: the footprint rho is in texels too
      const __m128 u = _mm_mul_ps(L[10], i0), vv = _mm_mul_ps(L[11], i0);
      const __m128 dux = _mm_mul_ps(_mm_sub_ps(da[10], _mm_mul_ps(u, da[0])), i0);
      const __m128 dvx = _mm_mul_ps(_mm_sub_ps(da[11], _mm_mul_ps(vv, da[0])), i0);
      const __m128 duy = _mm_mul_ps(_mm_sub_ps(db[10], _mm_mul_ps(u, db[0])), i0);
      const __m128 dvy = _mm_mul_ps(_mm_sub_ps(db[11], _mm_mul_ps(vv, db[0])), i0);
      const __m128 rx = _mm_add_ps(_mm_mul_ps(dux, dux), _mm_mul_ps(dvx, dvx));
      const __m128 ry = _mm_add_ps(_mm_mul_ps(duy, duy), _mm_mul_ps(dvy, dvy));
      alignas(16) float us[4], vs[4], rhos[4], rgb[12];
      _mm_store_ps(us, u);
      _mm_store_ps(vs, vv);
      _mm_store_ps(rhos, _mm_sqrt_ps(_mm_max_ps(rx, ry)));
      sample4(textures_[size_t(m.texture)], us, vs, rhos[__builtin_ctz(unsigned(valid))], valid, rgb);
      for (int k = 0; k < 3; ++k) texel[k] = _mm_loadu_ps(rgb + 4 * k);
    }
    __m128 rgb[3];
    light_ps(m, shading, texel, ndl, lit, high, spec, rim, rgb);
    // to_unorm8, stored B, G, R.
    alignas(16) std::int32_t bytes[3][4];
    for (int k = 0; k < 3; ++k)
      _mm_store_si128(
          reinterpret_cast<__m128i*>(bytes[k]),
          _mm_cvttps_epi32(_mm_add_ps(
              _mm_mul_ps(_mm_min_ps(_mm_max_ps(rgb[k], zero), one), _mm_set1_ps(255.f)), _mm_set1_ps(0.5f))));
    for (int i = 0; i < n; ++i)
      if (valid & (1 << i)) {
        std::uint8_t* o = out + 3 * size_t(x + i);
        o[0] = std::uint8_t(bytes[2][i]), o[1] = std::uint8_t(bytes[1][i]), o[2] = std::uint8_t(bytes[0][i]);
      }
  }
}
#endif

}  // namespace toonface
