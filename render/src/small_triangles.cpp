// The four-pixel (SSE2) raster loop of small opaque triangles.
#include "small_triangles.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace toonface::detail {

#if defined(__SSE2__)

bool raster_small_sse2(const SmallTriangle& t, const DepthIdTarget& target) {
  __m128i off[3], step[3];
  for (int k = 0; k < 3; ++k) {
    const std::int32_t d = t.step_x[k];
    off[k] = _mm_set_epi32(3 * d, 2 * d, d, 0);
    step[k] = _mm_set1_epi32(4 * d);
  }
  const __m128 z_lanes = _mm_mul_ps(_mm_set_ps(3, 2, 1, 0), _mm_set1_ps(t.dz_dx));
  const __m128 z_step = _mm_set1_ps(4 * t.dz_dx);
  const __m128i lane = _mm_set_epi32(3, 2, 1, 0), id4 = _mm_set1_epi32(t.id), minus_one = _mm_set1_epi32(-1);
  const __m128 zero = _mm_setzero_ps();
  int drew = 0;
  for (int py = t.y0; py <= t.y1; ++py) {
    const int row = py - t.y0;
    __m128i w[3];
    for (int k = 0; k < 3; ++k) w[k] = _mm_add_epi32(_mm_set1_epi32(t.edge[k] + row * t.step_y[k]), off[k]);
    __m128 z = _mm_add_ps(_mm_set1_ps(t.z + float(row) * t.dz_dy), z_lanes);
    float* depth = target.depth + size_t(py) * target.stride;
    std::int32_t* ids = target.ids + size_t(py) * target.stride;
    for (int px = t.x0; px <= t.x1; px += 4) {
      // Inside all three edges (no sign bit) and left of the box's right end.
      const __m128i inside =
          _mm_and_si128(_mm_cmpgt_epi32(_mm_or_si128(_mm_or_si128(w[0], w[1]), w[2]), minus_one),
                        _mm_cmplt_epi32(lane, _mm_set1_epi32(t.x1 - px + 1)));
      if (_mm_movemask_epi8(inside)) {
        const __m128 d = _mm_loadu_ps(depth + px);
        const __m128 pass =
            _mm_and_ps(_mm_castsi128_ps(inside), _mm_and_ps(_mm_cmplt_ps(z, d), _mm_cmpge_ps(z, zero)));
        if (const int m = _mm_movemask_ps(pass)) {
          drew |= m;
          _mm_storeu_ps(depth + px, _mm_or_ps(_mm_and_ps(pass, z), _mm_andnot_ps(pass, d)));
          const __m128i old_ids = _mm_loadu_si128(reinterpret_cast<const __m128i*>(ids + px));
          const __m128i keep = _mm_castps_si128(pass);
          _mm_storeu_si128(reinterpret_cast<__m128i*>(ids + px),
                           _mm_or_si128(_mm_and_si128(keep, id4), _mm_andnot_si128(keep, old_ids)));
        }
      }
      for (int k = 0; k < 3; ++k) w[k] = _mm_add_epi32(w[k], step[k]);
      z = _mm_add_ps(z, z_step);
    }
  }
  return drew != 0;
}

#endif

}  // namespace toonface::detail
