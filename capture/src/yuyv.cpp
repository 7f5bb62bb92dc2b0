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

// OpenCV's fixed-point BT.601 limited-range constants (color_yuv.simd.hpp), so that k == 1 and k > 1
// agree with cv::cvtColor(COLOR_YUV2BGR_YUYV).
constexpr int cy = 1220542, cub = 2116026, cug = -409993, cvg = -852492, cvr = 1673527, shift = 20;

inline std::uint8_t clamp_u8(int value) {
  return static_cast<std::uint8_t>(std::clamp(value >> shift, 0, 255));
}

inline void to_bgr(int y, int u, int v, std::uint8_t* out) {
  u -= 128;
  v -= 128;
  const int yy = std::max(0, y - 16) * cy + (1 << (shift - 1));
  out[0] = clamp_u8(yy + cub * u);
  out[1] = clamp_u8(yy + cvg * v + cug * u);
  out[2] = clamp_u8(yy + cvr * v);
}

// k == 2, the common case (720p -> 360p): each output pixel is one YUYV macropixel on two rows.
void half(const std::uint8_t* data, std::size_t stride, cv::Mat& out) {
  for (int y = 0; y < out.rows; ++y) {
    const std::uint8_t* r0 = data + 2 * y * stride;
    const std::uint8_t* r1 = r0 + stride;
    std::uint8_t* o = out.ptr<std::uint8_t>(y);
    for (int x = 0; x < out.cols; ++x, r0 += 4, r1 += 4, o += 3) {
      const int luma = (r0[0] + r0[2] + r1[0] + r1[2] + 2) >> 2;
      to_bgr(luma, (r0[1] + r1[1] + 1) >> 1, (r0[3] + r1[3] + 1) >> 1, o);
    }
  }
}

// Any k: sums of each block's Y, U and V over k rows, then one conversion per output pixel.
void shrink(const std::uint8_t* data, std::size_t stride, int k, cv::Mat& out) {
  std::vector<int> sum_y(out.cols), sum_u(out.cols), sum_v(out.cols);
  const int n = k * k;
  for (int y = 0; y < out.rows; ++y) {
    std::fill(sum_y.begin(), sum_y.end(), 0);
    std::fill(sum_u.begin(), sum_u.end(), 0);
    std::fill(sum_v.begin(), sum_v.end(), 0);
    for (int row = 0; row < k; ++row) {
      const std::uint8_t* r = data + static_cast<std::size_t>(y * k + row) * stride;
      for (int x = 0; x < out.cols; ++x)
        for (int c = x * k; c < x * k + k; ++c) {
          const std::uint8_t* pair = r + (c / 2) * 4;
          sum_y[x] += r[2 * c];
          sum_u[x] += pair[1];
          sum_v[x] += pair[3];
        }
    }
    std::uint8_t* o = out.ptr<std::uint8_t>(y);
    for (int x = 0; x < out.cols; ++x, o += 3)
      to_bgr((sum_y[x] + n / 2) / n, (sum_u[x] + n / 2) / n, (sum_v[x] + n / 2) / n, o);
  }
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
  if (k == 2)
    half(data, bytes_per_line, out);
  else
    shrink(data, bytes_per_line, k, out);
  return out;
}

}  // namespace toonface
