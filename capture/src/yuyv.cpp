// YUYV -> BGR8 with the block average done on Y, U and V before the colour conversion: one pass over
// the camera buffer, writing only the small image.
#include "capture/yuyv.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

namespace toonface {

namespace {

// OpenCV's BT.601 limited-range conversion (color_yuv.simd.hpp: 1.164, 2.018, -0.391, -0.813, 1.596),
// in 13-bit fixed point so that every product of a 16-bit sample fits the 16 x 16 -> 32-bit multiplies
// the compiler vectorises (OpenCV's own 20-bit constants need 32-bit multiplies: measured 1.5x slower
// here). Within 1 of OpenCV's result.
constexpr int shift = 13, ky = 9535, kub = 16531, kug = -3203, kvg = -6660, kvr = 13074;

inline std::uint8_t clamp_u8(int value) { return static_cast<std::uint8_t>(std::clamp(value, 0, 255)); }

// One output row from planar samples (y already less 16 and >= 0, u and v less 128) into planar B, G
// and R rows: planar stores vectorise, BGR's 3-byte stores do not (cv::merge interleaves them after).
void convert_row(const std::int16_t* __restrict y, const std::int16_t* __restrict u,
                 const std::int16_t* __restrict v, std::uint8_t* __restrict b, std::uint8_t* __restrict g,
                 std::uint8_t* __restrict r, int n) {
  for (int x = 0; x < n; ++x) {
    const int yy = y[x] * ky + (1 << (shift - 1));
    b[x] = clamp_u8((yy + kub * u[x]) >> shift);
    g[x] = clamp_u8((yy + kvg * v[x] + kug * u[x]) >> shift);
    r[x] = clamp_u8((yy + kvr * v[x]) >> shift);
  }
}

// Planar Y, U, V of one output line (reused line after line) and the planar B, G, R image.
struct Planes {
  explicit Planes(cv::Size size)
      : y(size.width), u(size.width), v(size.width), b(size, CV_8U), g(size, CV_8U), r(size, CV_8U) {}
  void convert(int row) {
    convert_row(y.data(), u.data(), v.data(), b.ptr<std::uint8_t>(row), g.ptr<std::uint8_t>(row),
                r.ptr<std::uint8_t>(row), b.cols);
  }
  void merge_into(cv::Mat& out) const { cv::merge(std::vector<cv::Mat>{b, g, r}, out); }
  std::vector<std::int16_t> y, u, v;
  cv::Mat b, g, r;
};

// k == 2, the common case (720p -> 360p): each output pixel is one YUYV macropixel on two rows.
void half(const std::uint8_t* data, std::size_t stride, cv::Mat& out) {
  Planes p(out.size());
  for (int row = 0; row < out.rows; ++row) {
    const std::uint8_t* __restrict r0 = data + 2 * row * stride;
    const std::uint8_t* __restrict r1 = r0 + stride;
    std::int16_t* __restrict py = p.y.data();
    std::int16_t* __restrict pu = p.u.data();
    std::int16_t* __restrict pv = p.v.data();
    for (int x = 0; x < out.cols; ++x) {
      const int luma = (r0[4 * x] + r0[4 * x + 2] + r1[4 * x] + r1[4 * x + 2] + 2) >> 2;
      py[x] = static_cast<std::int16_t>(std::max(0, luma - 16));
      pu[x] = static_cast<std::int16_t>(((r0[4 * x + 1] + r1[4 * x + 1] + 1) >> 1) - 128);
      pv[x] = static_cast<std::int16_t>(((r0[4 * x + 3] + r1[4 * x + 3] + 1) >> 1) - 128);
    }
    p.convert(row);
  }
  p.merge_into(out);
}

// Any k: sums of each block's Y, U and V over k rows, then one conversion per output pixel.
void shrink(const std::uint8_t* data, std::size_t stride, int k, cv::Mat& out) {
  std::vector<int> sum_y(out.cols), sum_u(out.cols), sum_v(out.cols);
  Planes p(out.size());
  const int n = k * k;
  for (int y = 0; y < out.rows; ++y) {
    std::fill(sum_y.begin(), sum_y.end(), 0);
    std::fill(sum_u.begin(), sum_u.end(), 0);
    std::fill(sum_v.begin(), sum_v.end(), 0);
    for (int row = 0; row < k; ++row) {
      const std::uint8_t* r = data + static_cast<std::size_t>(y * k + row) * stride;
      if (k % 2 == 0) {  // whole macropixels: k / 2 of them per output pixel, each two pixels' chroma
        const std::uint8_t* q = r;
        for (int x = 0; x < out.cols; ++x)
          for (int m = 0; m < k / 2; ++m, q += 4) {
            sum_y[x] += q[0] + q[2];
            sum_u[x] += 2 * q[1];
            sum_v[x] += 2 * q[3];
          }
      } else {  // blocks straddle macropixels: pixel by pixel, each with its pair's chroma
        for (int x = 0; x < out.cols; ++x)
          for (int c = x * k; c < x * k + k; ++c) {
            const std::uint8_t* pair = r + (c / 2) * 4;
            sum_y[x] += r[2 * c];
            sum_u[x] += pair[1];
            sum_v[x] += pair[3];
          }
      }
    }
    for (int x = 0; x < out.cols; ++x) {
      p.y[x] = static_cast<std::int16_t>(std::max(0, (sum_y[x] + n / 2) / n - 16));
      p.u[x] = static_cast<std::int16_t>((sum_u[x] + n / 2) / n - 128);
      p.v[x] = static_cast<std::int16_t>((sum_v[x] + n / 2) / n - 128);
    }
    p.convert(y);
  }
  p.merge_into(out);
}

}  // namespace

int yuyv_shrink_factor(cv::Size source, cv::Size fit) {
  if (source.width <= 0 || source.height <= 0) throw std::invalid_argument("YUYV image of empty size");
  if (fit.width < 0 || fit.height < 0) throw std::invalid_argument("YUYV fit size must not be negative");
  // length / k <= bound (rounded down)  <=>  k >= length / (bound + 1) + 1.
  auto least = [](int length, int bound) { return bound == 0 ? 1 : length / (bound + 1) + 1; };
  return std::max(least(source.width, fit.width), least(source.height, fit.height));
}

cv::Size yuyv_output_size(cv::Size source, cv::Size fit) {
  const int k = yuyv_shrink_factor(source, fit);
  return {source.width / k, source.height / k};
}

cv::Mat yuyv_to_bgr(const std::uint8_t* data, cv::Size size, std::size_t bytes_per_line, cv::Size fit) {
  if (!data || size.width < 2 || size.width % 2 != 0 || size.height < 1)
    throw std::invalid_argument("YUYV image needs an even width >= 2 and a height >= 1, not " +
                                std::to_string(size.width) + "x" + std::to_string(size.height));
  if (bytes_per_line < static_cast<std::size_t>(size.width) * 2)
    throw std::invalid_argument("YUYV line of " + std::to_string(bytes_per_line) + " bytes is shorter than " +
                                std::to_string(size.width) + " pixels");
  const int k = yuyv_shrink_factor(size, fit);
  if (k == 1) {
    cv::Mat bgr;
    cv::cvtColor(cv::Mat(size, CV_8UC2, const_cast<std::uint8_t*>(data), bytes_per_line), bgr,
                 cv::COLOR_YUV2BGR_YUYV);
    return bgr;
  }
  cv::Mat out(size.height / k, size.width / k, CV_8UC3);
  if (k == 2) {
    half(data, bytes_per_line, out);
  } else if (k % 2 == 0) {
    // 2x2 blocks in the pass, then OpenCV's integer-factor area average (SIMD) on the half-size image:
    // measured 0.82 -> 0.48 ms for 720p -> 320x180 against summing the k x k blocks here.
    cv::Mat half_size(out.rows * k / 2, out.cols * k / 2, CV_8UC3);
    half(data, bytes_per_line, half_size);
    cv::resize(half_size, out, out.size(), 0.0, 0.0, cv::INTER_AREA);
  } else {
    shrink(data, bytes_per_line, k, out);
  }
  return out;
}

}  // namespace toonface
