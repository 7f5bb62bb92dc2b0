#pragma once
// Private: the CPU back end's inner loop for opaque triangles under 64 px (nearly all of a head's), four
// pixels at a time with SSE2. (Two rows of four with AVX2 was tried: 0-3% faster, not worth a second
// loop; the time is in the per-triangle set-up.)
#include <cstddef>
#include <cstdint>

namespace toonface::detail {

/// \brief One triangle's set-up, in 32-bit fixed point (|values| < 2^30 for triangles under 64 px).
///
/// Represents: the three edge functions at the centre of pixel (x0, y0) (>= 0 inside, ties already
/// biased), their change per pixel to the right (step_x) and per row down (step_y), and the depth plane
/// z(x0 + i, y0 + j) = z + i dz_dx + j dz_dy.
struct SmallTriangle {
  std::int32_t edge[3], step_x[3], step_y[3];
  float z, dz_dx, dz_dy;
  int x0, x1, y0, y1;  ///< the pixels to test: [x0, x1] x [y0, y1], inside the target
  std::int32_t id;     ///< written where the depth test passes
};

/// \brief The target: depth (float) and ids rows of `stride` elements, padded by at least 3 elements past
/// the last column (four-pixel loads and stores never leave a row).
struct DepthIdTarget {
  float* depth;
  std::int32_t* ids;
  std::size_t stride;
};

/// \brief Depth-tests (LESS, and z >= 0) and writes the covered pixels of \p t. Returns whether any
/// pixel was written.
bool raster_small_sse2(const SmallTriangle& t, const DepthIdTarget& target);

}  // namespace toonface::detail
