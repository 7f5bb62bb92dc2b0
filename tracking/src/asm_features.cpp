#include "asm_features.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace toonface::detail {
namespace {

// atan2 in [0, 2pi) to about 0.3 degree: plenty for 45-degree bins, much cheaper than std::atan2.
inline float fast_angle(float y, float x) {
  float ax = std::abs(x), ay = std::abs(y);
  float mx = std::max(ax, ay), mn = std::min(ax, ay);
  if (mx == 0.f) return 0.f;
  float t = mn / mx, s = t * t;
  float r = ((-0.0464964749f * s + 0.15931422f) * s - 0.327622764f) * s * t + t;
  if (ay > ax) r = 1.57079637f - r;
  if (x < 0) r = 3.14159274f - r;
  if (y < 0) r = 6.28318548f - r;
  return r;
}

}  // namespace

void OrientationIntegral::build(const cv::Mat& image, const cv::Matx23f& image_to_frame, cv::Size size) {
  width_ = size.width;
  height_ = size.height;
  cv::warpAffine(image, crop_, image_to_frame, size, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  if (crop_.channels() == 3)
    cv::cvtColor(crop_, grey_, cv::COLOR_BGR2GRAY);
  else
    grey_ = crop_;
  const int w = width_, h = height_, stride = (w + 1) * 8;
  integral_.assign(static_cast<size_t>(h + 1) * stride, 0.f);
  constexpr float kBinsPerRadian = 8.f / 6.28318548f;
  float row[8];
  for (int y = 0; y < h; ++y) {
    const uchar* p = grey_.ptr<uchar>(y);
    const uchar* up = grey_.ptr<uchar>(std::max(y - 1, 0));
    const uchar* down = grey_.ptr<uchar>(std::min(y + 1, h - 1));
    float* prev = integral_.data() + static_cast<size_t>(y) * stride;
    float* cur = prev + stride;
    std::fill(row, row + 8, 0.f);
    for (int x = 0; x < w; ++x) {
      float gx = static_cast<float>(p[std::min(x + 1, w - 1)]) - static_cast<float>(p[std::max(x - 1, 0)]);
      float gy = static_cast<float>(down[x]) - static_cast<float>(up[x]);
      float mag = std::sqrt(gx * gx + gy * gy);
      if (mag > 0.f) {
        float pos = fast_angle(gy, gx) * kBinsPerRadian;
        int b0 = static_cast<int>(pos);
        float f = pos - static_cast<float>(b0);
        b0 &= 7;
        row[b0] += mag * (1.f - f);
        row[(b0 + 1) & 7] += mag * f;
      }
      float* c = cur + (x + 1) * 8;
      const float* a = prev + (x + 1) * 8;
      for (int k = 0; k < 8; ++k) c[k] = a[k] + row[k];
    }
  }
}

void OrientationIntegral::describe(const Landmarks& points, float cell, int grid, float* out) const {
  const int stride = (width_ + 1) * 8;
  const int corners = grid + 1;
  const int dims = grid * grid * 8;
  // Sum of channels over [0, x) x [0, y) at real (x, y): bilinear lookup in the integral image.
  auto sample = [&](float x, float y, float* s) {
    x = std::clamp(x, 0.f, static_cast<float>(width_) - 1e-3f);
    y = std::clamp(y, 0.f, static_cast<float>(height_) - 1e-3f);
    int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
    float fx = x - x0, fy = y - y0;
    const float* r0 = integral_.data() + static_cast<size_t>(y0) * stride + x0 * 8;
    const float* r1 = r0 + stride;
    float w00 = (1 - fx) * (1 - fy), w01 = fx * (1 - fy), w10 = (1 - fx) * fy, w11 = fx * fy;
    for (int k = 0; k < 8; ++k) s[k] = w00 * r0[k] + w01 * r0[k + 8] + w10 * r1[k] + w11 * r1[k + 8];
  };
  float corner[(8 + 1) * (8 + 1) * 8];  // grid <= 8
  const float half = 0.5f * cell * grid;
  // A floor on the histogram's norm so that flat skin does not get amplified noise.
  const float floor = 4.f * cell * cell * grid * grid;
  for (int i = 0; i < kNumLandmarks; ++i) {
    // +0.5: pixel centres are at integer coordinates, integral corners at pixel edges.
    float x0 = points(i, 0) + 0.5f - half, y0 = points(i, 1) + 0.5f - half;
    for (int cy = 0; cy < corners; ++cy)
      for (int cx = 0; cx < corners; ++cx)
        sample(x0 + cx * cell, y0 + cy * cell, corner + (cy * corners + cx) * 8);
    float* d = out + i * dims;
    double energy = 0;
    for (int cy = 0; cy < grid; ++cy)
      for (int cx = 0; cx < grid; ++cx) {
        const float* a = corner + (cy * corners + cx) * 8;
        const float* b = a + 8;
        const float* c = a + corners * 8;
        const float* e = c + 8;
        float* o = d + (cy * grid + cx) * 8;
        for (int k = 0; k < 8; ++k) {
          o[k] = std::max(e[k] - b[k] - c[k] + a[k], 0.f);
          energy += static_cast<double>(o[k]) * o[k];
        }
      }
    // Unit length (less where the patch is flat), clipped so that one strong edge cannot dominate,
    // then rescaled to the length it had before clipping.
    float inv = 1.f / std::sqrt(static_cast<float>(energy) + floor * floor);
    double before = 0, after = 0;
    for (int k = 0; k < dims; ++k) {
      float v = d[k] * inv;
      before += static_cast<double>(v) * v;
      d[k] = std::min(v, 0.25f);
      after += static_cast<double>(d[k]) * d[k];
    }
    float rescale = after > 0 ? static_cast<float>(std::sqrt(before / after)) : 1.f;
    for (int k = 0; k < dims; ++k) d[k] *= rescale;
  }
}

}  // namespace toonface::detail
