#include "asm_features.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstring>
#include <stdexcept>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
// An AVX2 variant of the hot loops, chosen at run time (the build targets plain x86-64).
#if defined(__x86_64__) && defined(__GNUC__)
#define TOONFACE_ASM_AVX2 1
#include <immintrin.h>
#else
#define TOONFACE_ASM_AVX2 0
#endif

namespace toonface::detail {
namespace {

constexpr int kMaxGrid = 8;
constexpr float kBinsPerRadian = 8.f / 6.28318548f;
// |gradient| <= sqrt(2) * 255 with central differences of 8-bit pixels: a vote is at most this many units.
constexpr double kMaxVote = 361.;

// Clamps a corner coordinate into [0, hi]; NaN goes to 0 (a broken shape must not read out of bounds).
inline float clamp_corner(float v, float hi) { return v > 0.f ? std::min(v, hi) : 0.f; }

// The integral corners describe() samples along one axis for the cells starting at v0: index and
// fraction of each of the grid + 1 cell edges. Ascending (cell > 0).
inline void cell_edges(float v0, float cell, int grid, float hi, int* index, float* frac) {
  for (int c = 0; c <= grid; ++c) {
    float v = clamp_corner(v0 + c * cell, hi);
    index[c] = static_cast<int>(v);
    frac[c] = v - static_cast<float>(index[c]);
  }
}

// Each pixel's vote: its magnitude split linearly between the two orientation bins nearest to its
// angle. `bin` gets the lower bin, `votes` the pair of votes (lower bin, next bin) in fixed point
// (units of 1 / scale). The gradient is gx = right - left, gy = down - up. Every variant below does
// the same float operations, so all give bit-identical votes; the SIMD ones need n a multiple of 8
// (the caller ignores the padding's votes).
void votes_scalar(const uchar* left, const uchar* right, const uchar* up, const uchar* down, int n,
                  float scale, int32_t* bin, int32_t* votes) {
  for (int j = 0; j < n; ++j) {
    const float gx = static_cast<float>(right[j]) - static_cast<float>(left[j]);
    const float gy = static_cast<float>(down[j]) - static_cast<float>(up[j]);
    const float mag = std::sqrt(gx * gx + gy * gy);
    bin[j] = votes[2 * j] = votes[2 * j + 1] = 0;
    if (mag > 0.f) {
      const float pos = fast_angle(gy, gx) * kBinsPerRadian;
      const int b = static_cast<int>(pos);
      const float f = pos - static_cast<float>(b);
      bin[j] = b & 7;
      votes[2 * j] = static_cast<int32_t>(std::nearbyint(mag * (1.f - f) * scale));
      votes[2 * j + 1] = static_cast<int32_t>(std::nearbyint(mag * f * scale));
    }
  }
}

// One integral row: cur = prev + the running sums of this row's votes (8 channels per pixel).
void integrate_scalar(const int32_t* bin, const int32_t* votes, int n, const uint32_t* prev, uint32_t* cur) {
  uint32_t row[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  for (int j = 0; j < n; ++j) {
    row[bin[j]] += static_cast<uint32_t>(votes[2 * j]);
    row[(bin[j] + 1) & 7] += static_cast<uint32_t>(votes[2 * j + 1]);
    for (int k = 0; k < 8; ++k) cur[(j + 1) * 8 + k] = prev[(j + 1) * 8 + k] + row[k];
  }
}

#if defined(__SSE2__)
void votes_sse2(const uchar* left, const uchar* right, const uchar* up, const uchar* down, int n, float scale,
                int32_t* bin, int32_t* votes) {
  auto widen = [](const uchar* p) {  // 4 bytes -> 4 int32 lanes
    int32_t bytes;
    std::memcpy(&bytes, p, 4);
    const __m128i z = _mm_setzero_si128();
    return _mm_unpacklo_epi16(_mm_unpacklo_epi8(_mm_cvtsi32_si128(bytes), z), z);
  };
  const __m128 sign = _mm_set1_ps(-0.f), zero = _mm_setzero_ps(), one = _mm_set1_ps(1.f);
  const __m128 c0 = _mm_set1_ps(-0.0464964749f), c1 = _mm_set1_ps(0.15931422f),
               c2 = _mm_set1_ps(0.327622764f);
  const __m128 half_pi = _mm_set1_ps(1.57079637f), pi = _mm_set1_ps(3.14159274f),
               two_pi = _mm_set1_ps(6.28318548f);
  const __m128 per_radian = _mm_set1_ps(kBinsPerRadian), vscale = _mm_set1_ps(scale);
  const __m128i seven = _mm_set1_epi32(7);
  auto select = [](__m128 mask, __m128 a, __m128 b) {
    return _mm_or_ps(_mm_and_ps(mask, a), _mm_andnot_ps(mask, b));
  };
  for (int j = 0; j < n; j += 4) {
    // Exact: the differences of two bytes are small integers.
    const __m128 x = _mm_cvtepi32_ps(_mm_sub_epi32(widen(right + j), widen(left + j)));
    const __m128 y = _mm_cvtepi32_ps(_mm_sub_epi32(widen(down + j), widen(up + j)));
    const __m128 mag = _mm_sqrt_ps(_mm_add_ps(_mm_mul_ps(x, x), _mm_mul_ps(y, y)));
    const __m128 ax = _mm_andnot_ps(sign, x), ay = _mm_andnot_ps(sign, y);
    const __m128 t = _mm_div_ps(_mm_min_ps(ax, ay), _mm_max_ps(ax, ay));  // NaN where mag = 0: masked
    const __m128 s = _mm_mul_ps(t, t);
    __m128 r = _mm_sub_ps(_mm_mul_ps(_mm_add_ps(_mm_mul_ps(c0, s), c1), s), c2);
    r = _mm_add_ps(_mm_mul_ps(_mm_mul_ps(r, s), t), t);
    r = select(_mm_cmpgt_ps(ay, ax), _mm_sub_ps(half_pi, r), r);
    r = select(_mm_cmplt_ps(x, zero), _mm_sub_ps(pi, r), r);
    r = select(_mm_cmplt_ps(y, zero), _mm_sub_ps(two_pi, r), r);
    const __m128 pos = _mm_mul_ps(r, per_radian);
    const __m128i b = _mm_cvttps_epi32(pos);
    const __m128 f = _mm_sub_ps(pos, _mm_cvtepi32_ps(b));
    const __m128i valid = _mm_castps_si128(_mm_cmpgt_ps(mag, zero));
    const __m128 w0 = _mm_mul_ps(mag, _mm_sub_ps(one, f)), w1 = _mm_mul_ps(mag, f);
    const __m128i v0 = _mm_and_si128(valid, _mm_cvtps_epi32(_mm_mul_ps(w0, vscale)));
    const __m128i v1 = _mm_and_si128(valid, _mm_cvtps_epi32(_mm_mul_ps(w1, vscale)));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(bin + j), _mm_and_si128(b, seven));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(votes + 2 * j), _mm_unpacklo_epi32(v0, v1));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(votes + 2 * j + 4), _mm_unpackhi_epi32(v0, v1));
  }
}

// Lane masks per bin: kBinMask[b][0..1] select channel b (lanes 0-3, 4-7), [2..3] channel b + 1.
struct BinMasks {
  alignas(16) int32_t m[8][4][4];
  BinMasks() {
    for (int b = 0; b < 8; ++b)
      for (int k = 0; k < 8; ++k) {
        m[b][k / 4][k % 4] = k == b ? -1 : 0;
        m[b][2 + k / 4][k % 4] = k == ((b + 1) & 7) ? -1 : 0;
      }
  }
};
const BinMasks kBinMasks;

void integrate_sse2(const int32_t* bin, const int32_t* votes, int n, const uint32_t* prev, uint32_t* cur) {
  __m128i lo = _mm_setzero_si128(), hi = _mm_setzero_si128();
  for (int j = 0; j < n; ++j) {
    const __m128i pair = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(votes + 2 * j));
    const __m128i v0 = _mm_shuffle_epi32(pair, 0x00), v1 = _mm_shuffle_epi32(pair, 0x55);
    const __m128i* m = reinterpret_cast<const __m128i*>(kBinMasks.m[bin[j]]);
    lo = _mm_add_epi32(lo, _mm_or_si128(_mm_and_si128(m[0], v0), _mm_and_si128(m[2], v1)));
    hi = _mm_add_epi32(hi, _mm_or_si128(_mm_and_si128(m[1], v0), _mm_and_si128(m[3], v1)));
    const __m128i* a = reinterpret_cast<const __m128i*>(prev + (j + 1) * 8);
    __m128i* c = reinterpret_cast<__m128i*>(cur + (j + 1) * 8);
    _mm_storeu_si128(c, _mm_add_epi32(_mm_loadu_si128(a), lo));
    _mm_storeu_si128(c + 1, _mm_add_epi32(_mm_loadu_si128(a + 1), hi));
  }
}
#endif

#if TOONFACE_ASM_AVX2
__attribute__((target("avx2"))) inline __m256i widen(const uchar* p) {  // 8 bytes -> 8 int32 lanes
  return _mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(p)));
}

__attribute__((target("avx2"))) void votes_avx2(const uchar* left, const uchar* right, const uchar* up,
                                                const uchar* down, int n, float scale, int32_t* bin,
                                                int32_t* votes) {
  const __m256 sign = _mm256_set1_ps(-0.f), zero = _mm256_setzero_ps(), one = _mm256_set1_ps(1.f);
  const __m256 c0 = _mm256_set1_ps(-0.0464964749f), c1 = _mm256_set1_ps(0.15931422f),
               c2 = _mm256_set1_ps(0.327622764f);
  const __m256 half_pi = _mm256_set1_ps(1.57079637f), pi = _mm256_set1_ps(3.14159274f),
               two_pi = _mm256_set1_ps(6.28318548f);
  const __m256 per_radian = _mm256_set1_ps(kBinsPerRadian), vscale = _mm256_set1_ps(scale);
  const __m256i seven = _mm256_set1_epi32(7);
  for (int j = 0; j < n; j += 8) {
    const __m256 x = _mm256_cvtepi32_ps(_mm256_sub_epi32(widen(right + j), widen(left + j)));
    const __m256 y = _mm256_cvtepi32_ps(_mm256_sub_epi32(widen(down + j), widen(up + j)));
    const __m256 mag = _mm256_sqrt_ps(_mm256_add_ps(_mm256_mul_ps(x, x), _mm256_mul_ps(y, y)));
    const __m256 ax = _mm256_andnot_ps(sign, x), ay = _mm256_andnot_ps(sign, y);
    const __m256 t = _mm256_div_ps(_mm256_min_ps(ax, ay), _mm256_max_ps(ax, ay));
    const __m256 s = _mm256_mul_ps(t, t);
    __m256 r = _mm256_sub_ps(_mm256_mul_ps(_mm256_add_ps(_mm256_mul_ps(c0, s), c1), s), c2);
    r = _mm256_add_ps(_mm256_mul_ps(_mm256_mul_ps(r, s), t), t);
    r = _mm256_blendv_ps(r, _mm256_sub_ps(half_pi, r), _mm256_cmp_ps(ay, ax, _CMP_GT_OQ));
    r = _mm256_blendv_ps(r, _mm256_sub_ps(pi, r), _mm256_cmp_ps(x, zero, _CMP_LT_OQ));
    r = _mm256_blendv_ps(r, _mm256_sub_ps(two_pi, r), _mm256_cmp_ps(y, zero, _CMP_LT_OQ));
    const __m256 pos = _mm256_mul_ps(r, per_radian);
    const __m256i b = _mm256_cvttps_epi32(pos);
    const __m256 f = _mm256_sub_ps(pos, _mm256_cvtepi32_ps(b));
    const __m256i valid = _mm256_castps_si256(_mm256_cmp_ps(mag, zero, _CMP_GT_OQ));
    const __m256 w0 = _mm256_mul_ps(mag, _mm256_sub_ps(one, f)), w1 = _mm256_mul_ps(mag, f);
    const __m256i v0 = _mm256_and_si256(valid, _mm256_cvtps_epi32(_mm256_mul_ps(w0, vscale)));
    const __m256i v1 = _mm256_and_si256(valid, _mm256_cvtps_epi32(_mm256_mul_ps(w1, vscale)));
    const __m256i lo = _mm256_unpacklo_epi32(v0, v1), hi = _mm256_unpackhi_epi32(v0, v1);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(bin + j), _mm256_and_si256(b, seven));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(votes + 2 * j), _mm256_permute2x128_si256(lo, hi, 0x20));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(votes + 2 * j + 8),
                        _mm256_permute2x128_si256(lo, hi, 0x31));
  }
}

// Per bin, the lane permutation that puts the vote pair (v0, v1, 0, ...) into channels b and b + 1.
struct BinPermutations {
  alignas(32) int32_t p[8][8];
  BinPermutations() {
    for (int b = 0; b < 8; ++b)
      for (int k = 0; k < 8; ++k) p[b][k] = k == b ? 0 : k == ((b + 1) & 7) ? 1 : 2;
  }
};
const BinPermutations kBinPermutations;

__attribute__((target("avx2"))) void integrate_avx2(const int32_t* bin, const int32_t* votes, int n,
                                                    const uint32_t* prev, uint32_t* cur) {
  __m256i acc = _mm256_setzero_si256();
  for (int j = 0; j < n; ++j) {
    const __m256i pair =
        _mm256_zextsi128_si256(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(votes + 2 * j)));
    const __m256i order = _mm256_load_si256(reinterpret_cast<const __m256i*>(kBinPermutations.p[bin[j]]));
    acc = _mm256_add_epi32(acc, _mm256_permutevar8x32_epi32(pair, order));
    const __m256i above = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(prev + (j + 1) * 8));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(cur + (j + 1) * 8), _mm256_add_epi32(above, acc));
  }
}
#endif

// The sum of v[k]^2 in double precision (each square is exact), in a fixed order. n is a multiple of 8.
double sum_squares(const float* v, int n) {
#if defined(__SSE2__)
  __m128d a0 = _mm_setzero_pd(), a1 = _mm_setzero_pd(), a2 = _mm_setzero_pd(), a3 = _mm_setzero_pd();
  for (int k = 0; k < n; k += 8) {
    const __m128 x = _mm_loadu_ps(v + k), y = _mm_loadu_ps(v + k + 4);
    const __m128d x0 = _mm_cvtps_pd(x), x1 = _mm_cvtps_pd(_mm_movehl_ps(x, x));
    const __m128d y0 = _mm_cvtps_pd(y), y1 = _mm_cvtps_pd(_mm_movehl_ps(y, y));
    a0 = _mm_add_pd(a0, _mm_mul_pd(x0, x0));
    a1 = _mm_add_pd(a1, _mm_mul_pd(x1, x1));
    a2 = _mm_add_pd(a2, _mm_mul_pd(y0, y0));
    a3 = _mm_add_pd(a3, _mm_mul_pd(y1, y1));
  }
  const __m128d s = _mm_add_pd(_mm_add_pd(a0, a1), _mm_add_pd(a2, a3));
  return _mm_cvtsd_f64(_mm_add_sd(s, _mm_unpackhi_pd(s, s)));
#else
  double a[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  for (int k = 0; k < n; k += 8)
    for (int j = 0; j < 8; ++j) a[j] += static_cast<double>(v[k + j]) * v[k + j];
  return ((a[0] + a[2]) + (a[4] + a[6])) + ((a[1] + a[3]) + (a[5] + a[7]));  // the SSE2 order
#endif
}

}  // namespace

SimdLevel best_simd_level() {
#if TOONFACE_ASM_AVX2
  if (__builtin_cpu_supports("avx2")) return SimdLevel::avx2;
#endif
#if defined(__SSE2__)
  return SimdLevel::sse2;
#else
  return SimdLevel::scalar;
#endif
}

void OrientationIntegral::set_simd_level(SimdLevel level) { simd_ = std::min(level, best_simd_level()); }

void OrientationIntegral::build(const cv::Mat& image, const cv::Matx23f& image_to_frame, cv::Size size,
                                const Landmarks& points, float extent, int margin) {
  width_ = size.width;
  height_ = size.height;
  // The corners describe() can read: each point's cells, +-1 for the float rounding of their edges.
  const float half = 0.5f * extent + static_cast<float>(margin) + 1.f;
  const float hi_x = static_cast<float>(width_) - 1e-3f, hi_y = static_cast<float>(height_) - 1e-3f;
  int x0 = INT_MAX, x1 = INT_MIN, y0 = INT_MAX, y1 = INT_MIN;
  for (int i = 0; i < kNumLandmarks; ++i) {
    const float px = points(i, 0) + 0.5f, py = points(i, 1) + 0.5f;
    x0 = std::min(x0, static_cast<int>(clamp_corner(px - half, hi_x)));
    x1 = std::max(x1, static_cast<int>(clamp_corner(px + half, hi_x)) + 1);
    y0 = std::min(y0, static_cast<int>(clamp_corner(py - half, hi_y)));
    y1 = std::max(y1, static_cast<int>(clamp_corner(py + half, hi_y)) + 1);
  }
  build_region(image, image_to_frame, cv::Rect(x0, y0, x1 - x0, y1 - y0), extent);
}

void OrientationIntegral::build(const cv::Mat& image, const cv::Matx23f& image_to_frame, cv::Size size,
                                float extent) {
  width_ = size.width;
  height_ = size.height;
  build_region(image, image_to_frame, cv::Rect(0, 0, width_, height_), extent);
}

void OrientationIntegral::build_region(const cv::Mat& image, const cv::Matx23f& image_to_frame,
                                       cv::Rect region, float extent) {
  if (width_ < 1 || height_ < 1 || region.width < 1 || region.height < 1)
    throw std::invalid_argument("ASM features: empty frame");
  if (!(extent > 0.f) || !std::isfinite(extent)) throw std::invalid_argument("ASM features: bad cell size");
  region_ = region;
  // Fixed point: the largest 2^k with every sum over one landmark's corner span exact in 31 bits.
  max_box_ = static_cast<int>(std::ceil(extent)) + 3;
  const double box_votes = static_cast<double>(max_box_) * max_box_ * kMaxVote;
  int k = 16;
  while (k > 0 && box_votes * std::ldexp(1., k) >= 2147483647.) --k;
  if (box_votes * std::ldexp(1., k) >= 2147483647.)
    throw std::invalid_argument("ASM features: descriptor cells too large");
  const float scale = std::ldexp(1.f, k);
  unit_ = std::ldexp(1.f, -k);

  // Resample the region and one pixel around it (the central differences), clipped to the frame.
  const int wx0 = std::max(region.x - 1, 0), wy0 = std::max(region.y - 1, 0);
  const int ww = std::min(region.x + region.width + 1, width_) - wx0;
  const int wh = std::min(region.y + region.height + 1, height_) - wy0;
  // cv::warpAffine's own fixed-point map (AB_BITS = 10, INTER_BITS = 5) for just these pixels, then
  // cv::remap: the same pixels as warping the whole frame (warpAffine builds this map and remaps).
  double M[6] = {image_to_frame(0, 0), image_to_frame(0, 1), image_to_frame(0, 2),
                 image_to_frame(1, 0), image_to_frame(1, 1), image_to_frame(1, 2)};
  {
    double d = M[0] * M[4] - M[1] * M[3];
    d = d != 0 ? 1. / d : 0;
    const double a11 = M[4] * d, a22 = M[0] * d;
    M[0] = a11;
    M[1] *= -d;
    M[3] *= -d;
    M[4] = a22;
    const double b1 = -M[0] * M[2] - M[1] * M[5], b2 = -M[3] * M[2] - M[4] * M[5];
    M[2] = b1;
    M[5] = b2;
  }
  constexpr int kAbBits = 10, kInterBits = 5, kTab = 1 << kInterBits;
  constexpr double kAbScale = 1 << kAbBits;
  constexpr int kRoundDelta = (1 << kAbBits) / kTab / 2;
  map_xy_.resize(static_cast<size_t>(ww) * wh * 2);
  map_a_.resize(static_cast<size_t>(ww) * wh);
  adelta_.resize(static_cast<size_t>(ww));
  bdelta_.resize(static_cast<size_t>(ww));
  for (int x = 0; x < ww; ++x) {
    adelta_[x] = cv::saturate_cast<int>(M[0] * (x + wx0) * kAbScale);
    bdelta_[x] = cv::saturate_cast<int>(M[3] * (x + wx0) * kAbScale);
  }
  for (int y = 0; y < wh; ++y) {
    const int X0 = cv::saturate_cast<int>((M[1] * (y + wy0) + M[2]) * kAbScale) + kRoundDelta;
    const int Y0 = cv::saturate_cast<int>((M[4] * (y + wy0) + M[5]) * kAbScale) + kRoundDelta;
    short* xy = map_xy_.data() + static_cast<size_t>(y) * ww * 2;
    unsigned short* a = map_a_.data() + static_cast<size_t>(y) * ww;
    for (int x = 0; x < ww; ++x) {
      const int X = (X0 + adelta_[x]) >> (kAbBits - kInterBits),
                Y = (Y0 + bdelta_[x]) >> (kAbBits - kInterBits);
      xy[2 * x] = cv::saturate_cast<short>(X >> kInterBits);
      xy[2 * x + 1] = cv::saturate_cast<short>(Y >> kInterBits);
      a[x] = static_cast<unsigned short>((Y & (kTab - 1)) * kTab + (X & (kTab - 1)));
    }
  }
  const cv::Mat map1(wh, ww, CV_16SC2, map_xy_.data()), map2(wh, ww, CV_16UC1, map_a_.data());
  crop_.resize(static_cast<size_t>(ww) * wh * image.channels() + 16);  // +16: the gradients read 8 at a time
  cv::Mat crop(wh, ww, CV_8UC(image.channels()), crop_.data());
  cv::remap(image, crop, map1, map2, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  cv::Mat grey = crop;
  if (image.channels() == 3) {
    grey_.resize(static_cast<size_t>(ww) * wh + 16);
    grey = cv::Mat(wh, ww, CV_8UC1, grey_.data());
    cv::cvtColor(crop, grey, cv::COLOR_BGR2GRAY);
  }

  // Gradients (central differences, replicated at the frame's edges), votes, integral.
  const int rw = region.width, rh = region.height, padded = (rw + 7) / 8 * 8;
  const size_t stride = static_cast<size_t>(rw + 1) * 8;
  row_.resize(static_cast<size_t>(padded) + 8);
  bin_.resize(static_cast<size_t>(padded));
  votes_.resize(2 * static_cast<size_t>(padded));
  integral_.resize(static_cast<size_t>(rh + 1) * stride);
  std::fill(integral_.begin(), integral_.begin() + static_cast<std::ptrdiff_t>(stride), 0u);
  for (int r = 0; r < rh; ++r) {
    const int y = region.y + r;
    const uchar* p = grey.ptr<uchar>(y - wy0);
    const uchar* up = grey.ptr<uchar>(std::max(y - 1, 0) - wy0);
    const uchar* down = grey.ptr<uchar>(std::min(y + 1, height_ - 1) - wy0);
    // This row from one pixel left of the region to one right of it, replicated at the frame's edges.
    uchar* e = row_.data();
    e[0] = p[std::max(region.x - 1, 0) - wx0];
    std::memcpy(e + 1, p + (region.x - wx0), static_cast<size_t>(rw));
    e[rw + 1] = p[std::min(region.x + rw, width_ - 1) - wx0];
    const uchar* u = up + (region.x - wx0);
    const uchar* v = down + (region.x - wx0);
    switch (simd_) {
#if TOONFACE_ASM_AVX2
      case SimdLevel::avx2:
        votes_avx2(e, e + 2, u, v, padded, scale, bin_.data(), votes_.data());
        break;
#endif
#if defined(__SSE2__)
      case SimdLevel::sse2:
        votes_sse2(e, e + 2, u, v, padded, scale, bin_.data(), votes_.data());
        break;
#endif
      default:
        votes_scalar(e, e + 2, u, v, rw, scale, bin_.data(), votes_.data());
    }
    uint32_t* cur = integral_.data() + static_cast<size_t>(r + 1) * stride;
    std::fill(cur, cur + 8, 0u);
    switch (simd_) {
#if TOONFACE_ASM_AVX2
      case SimdLevel::avx2:
        integrate_avx2(bin_.data(), votes_.data(), rw, cur - stride, cur);
        break;
#endif
#if defined(__SSE2__)
      case SimdLevel::sse2:
        integrate_sse2(bin_.data(), votes_.data(), rw, cur - stride, cur);
        break;
#endif
      default:
        integrate_scalar(bin_.data(), votes_.data(), rw, cur - stride, cur);
    }
  }
}

struct OrientationIntegral::CellCorners {
  int ix[kNumLandmarks][kMaxGrid + 1], iy[kNumLandmarks][kMaxGrid + 1];
  float fx[kNumLandmarks][kMaxGrid + 1], fy[kNumLandmarks][kMaxGrid + 1];
};

bool OrientationIntegral::cell_corners(const Landmarks& points, float cell, int grid, CellCorners& c) const {
  if (grid < 1 || grid > kMaxGrid || integral_.empty()) return false;
  const float hi_x = static_cast<float>(width_) - 1e-3f, hi_y = static_cast<float>(height_) - 1e-3f;
  const float half = 0.5f * cell * grid;
  for (int i = 0; i < kNumLandmarks; ++i) {
    // +0.5: pixel centres are at integer coordinates, integral corners at pixel edges.
    cell_edges(points(i, 0) + 0.5f - half, cell, grid, hi_x, c.ix[i], c.fx[i]);
    cell_edges(points(i, 1) + 0.5f - half, cell, grid, hi_y, c.iy[i], c.fy[i]);
    const int* ix = c.ix[i];
    const int* iy = c.iy[i];
    if (ix[0] < region_.x || ix[grid] + 1 > region_.x + region_.width || iy[0] < region_.y ||
        iy[grid] + 1 > region_.y + region_.height || ix[grid] + 1 - ix[0] > max_box_ ||
        iy[grid] + 1 - iy[0] > max_box_)
      return false;
  }
  return true;
}

bool OrientationIntegral::covers(const Landmarks& points, float cell, int grid) const {
  CellCorners c;
  return cell_corners(points, cell, grid, c);
}

namespace {

// One landmark's descriptor from the integral (see describe()). Inlined into one function per
// instruction set: the compiler vectorizes the 8-channel loops with the wider registers; the float
// operations and their order are the same, so every variant gives the same descriptor.
struct LandmarkCells {
  const uint32_t* integral;  // at corner (ix[0], iy[0]) ...
  size_t stride;             // ... with this row stride (8 channels per corner)
  const int* ix;             // the cell edges' corners, relative to ix[0] / iy[0]
  const int* iy;
  const float* fx;
  const float* fy;
  int grid;
  float unit, floor;
};

__attribute__((always_inline)) inline void describe_landmark(const LandmarkCells& c, float* d) {
  const int corners = c.grid + 1, dims = c.grid * c.grid * 8;
  float corner[(kMaxGrid + 1) * (kMaxGrid + 1) * 8];
  // Sum of the channels over [ix[0], x) x [iy[0], y) at the real corner (x, y): bilinear in the
  // integral taken from this landmark's first corner. Exact integers, small enough for floats;
  // the shift of origin cancels in the cells' differences below.
  const uint32_t* origin = c.integral;
  for (int cy = 0; cy < corners; ++cy) {
    const uint32_t* left0 = origin + static_cast<size_t>(c.iy[cy]) * c.stride;
    const uint32_t* left1 = left0 + c.stride;
    const float wy1 = c.fy[cy], wy0 = 1 - wy1;
    for (int cx = 0; cx < corners; ++cx) {
      const uint32_t* top0 = origin + static_cast<size_t>(c.ix[cx]) * 8;
      const uint32_t* top1 = top0 + 8;
      const uint32_t* r0 = left0 + static_cast<size_t>(c.ix[cx]) * 8;
      const uint32_t* r1 = r0 + c.stride;
      const float wx1 = c.fx[cx], wx0 = 1 - wx1;
      const float w00 = wx0 * wy0, w01 = wx1 * wy0, w10 = wx0 * wy1, w11 = wx1 * wy1;
      float* s = corner + (cy * corners + cx) * 8;
      for (int k = 0; k < 8; ++k) {
        const uint32_t l00 = r0[k] - left0[k] - top0[k] + origin[k];
        const uint32_t l01 = r0[k + 8] - left0[k] - top1[k] + origin[k];
        const uint32_t l10 = r1[k] - left1[k] - top0[k] + origin[k];
        const uint32_t l11 = r1[k + 8] - left1[k] - top1[k] + origin[k];
        s[k] = (w00 * static_cast<float>(static_cast<int32_t>(l00)) +
                w01 * static_cast<float>(static_cast<int32_t>(l01)) +
                w10 * static_cast<float>(static_cast<int32_t>(l10)) +
                w11 * static_cast<float>(static_cast<int32_t>(l11))) *
               c.unit;
      }
    }
  }
  for (int cy = 0; cy < c.grid; ++cy)
    for (int cx = 0; cx < c.grid; ++cx) {
      const float* a = corner + (cy * corners + cx) * 8;
      const float* b = a + 8;
      const float* e = a + corners * 8;
      const float* f = e + 8;
      float* o = d + (cy * c.grid + cx) * 8;
      for (int k = 0; k < 8; ++k) o[k] = std::max(f[k] - b[k] - e[k] + a[k], 0.f);
    }
  // Unit length (less where the patch is flat), clipped so that one strong edge cannot dominate,
  // then rescaled to the length it had before clipping.
  const float inv = 1.f / std::sqrt(static_cast<float>(sum_squares(d, dims)) + c.floor * c.floor);
  for (int k = 0; k < dims; ++k) d[k] *= inv;
  const double before = sum_squares(d, dims);
  for (int k = 0; k < dims; ++k) d[k] = std::min(d[k], 0.25f);
  const double after = sum_squares(d, dims);
  const float rescale = after > 0 ? static_cast<float>(std::sqrt(before / after)) : 1.f;
  for (int k = 0; k < dims; ++k) d[k] *= rescale;
}

void describe_landmark_default(const LandmarkCells& c, float* d) { describe_landmark(c, d); }
#if TOONFACE_ASM_AVX2
__attribute__((target("avx2"))) void describe_landmark_avx2(const LandmarkCells& c, float* d) {
  describe_landmark(c, d);
}
#endif

}  // namespace

void OrientationIntegral::describe(const Landmarks& points, float cell, int grid, float* out) const {
  if (!try_describe(points, cell, grid, out))
    throw std::logic_error("ASM features: describe() outside the integrated region");
}

bool OrientationIntegral::try_describe(const Landmarks& points, float cell, int grid, float* out) const {
  // Every landmark's cell edges first: nothing is written unless all of them are covered.
  CellCorners corners;
  if (!cell_corners(points, cell, grid, corners)) return false;
  const size_t stride = static_cast<size_t>(region_.width + 1) * 8;
  const int dims = grid * grid * 8;
  auto& ix = corners.ix;
  auto& iy = corners.iy;
  auto& fx = corners.fx;
  auto& fy = corners.fy;
  // A floor on the histogram's norm so that flat skin does not get amplified noise.
  const float floor = 4.f * cell * cell * grid * grid;
  for (int i = 0; i < kNumLandmarks; ++i) {
    const int x0 = ix[i][0], y0 = iy[i][0];
    for (int k = 0; k <= grid; ++k) {
      ix[i][k] -= x0;
      iy[i][k] -= y0;
    }
    const uint32_t* origin = integral_.data() + static_cast<size_t>(y0 - region_.y) * stride +
                             static_cast<size_t>(x0 - region_.x) * 8;
    const LandmarkCells c{origin, stride, ix[i], iy[i], fx[i], fy[i], grid, unit_, floor};
#if TOONFACE_ASM_AVX2
    if (simd_ == SimdLevel::avx2) {
      describe_landmark_avx2(c, out + i * dims);
      continue;
    }
#endif
    describe_landmark_default(c, out + i * dims);
  }
  return true;
}

}  // namespace toonface::detail
