#include "tracking/eye_openness_model.h"

#include "tracking/eye_openness.h"

#include <Eigen/Cholesky>
#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace toonface {

namespace {

constexpr int kEyePx = 32;                                 // eye width in patch pixels
constexpr int kPatchW = kEyePx * 3 / 2, kPatchH = kEyePx;  // 48 x 32, as eye_patch()
constexpr int kThumbW = 12, kThumbH = 8;
constexpr const char* kHeader = "toonface-eye-openness";
constexpr int kVersion = 3;  // 2: our own HOG (version 1 used OpenCV's); 3: the target line

// HOG values for a cell size: blocks of 2 x 2 cells moved by one cell, 9 bins.
constexpr int hog_size(int cell) { return (kPatchW / cell - 1) * (kPatchH / cell - 1) * 4 * 9; }
constexpr int descriptor_size(int cell) { return hog_size(cell) + kThumbW * kThumbH; }

// A HOG descriptor (Dalal & Triggs) of a 48 x 32 patch: central-difference gradients, 9 unsigned
// orientation bins voted by magnitude with linear interpolation between bins, cells of `cell` px,
// blocks of 2 x 2 cells moved by one cell, each block L2-normalized, clipped at 0.2 and renormalized.
void hog(const cv::Mat& patch, int cell, float* out) {
  constexpr int kBins = 9;
  constexpr float kPi = 3.14159265f;
  constexpr float kBinWidth = kPi / kBins;
  const int cw = kPatchW / cell, ch = kPatchH / cell;
  // Central-difference gradients, their magnitudes and orientations, by OpenCV's vectorized loops.
  cv::Mat dx, dy, magnitude, angle;
  cv::Sobel(patch, dx, CV_32F, 1, 0, 1, 1.0, 0.0, cv::BORDER_REPLICATE);
  cv::Sobel(patch, dy, CV_32F, 0, 1, 1, 1.0, 0.0, cv::BORDER_REPLICATE);
  cv::cartToPolar(dx, dy, magnitude, angle);  // radians in [0, 2 pi)
  std::vector<float> cells(static_cast<std::size_t>(cw * ch * kBins), 0.f);
  int column_offset[kPatchW];  // x -> the first bin of x's cell in a row of cells (no division per pixel)
  for (int x = 0; x < kPatchW; ++x) column_offset[x] = (x / cell) * kBins;
  for (int y = 0; y < kPatchH; ++y) {
    const float* mag = magnitude.ptr<float>(y);
    const float* ang = angle.ptr<float>(y);
    float* cell_row = cells.data() + static_cast<std::ptrdiff_t>((y / cell) * cw * kBins);
    for (int x = 0; x < kPatchW; ++x) {
      // Unsigned orientation; bin centres at (k + 0.5) bin widths, so position >= 0.5 and the cast floors.
      const float unsigned_angle = ang[x] >= kPi ? ang[x] - kPi : ang[x];
      const float position = std::min(unsigned_angle * (1.f / kBinWidth), kBins - 1e-4f) + 0.5f;
      const int upper = static_cast<int>(position);  // 0..9
      const float upper_share = position - static_cast<float>(upper);
      float* h = cell_row + column_offset[x];
      h[upper == 0 ? kBins - 1 : upper - 1] += mag[x] * (1.f - upper_share);
      h[upper == kBins ? 0 : upper] += mag[x] * upper_share;
    }
  }
  for (int by = 0; by + 1 < ch; ++by)
    for (int bx = 0; bx + 1 < cw; ++bx) {
      float* block = out;
      for (int cy = by; cy < by + 2; ++cy)
        for (int cx = bx; cx < bx + 2; ++cx)
          for (int k = 0; k < kBins; ++k)
            *out++ = cells[static_cast<std::size_t>((cy * cw + cx) * kBins + k)];
      constexpr int kBlock = 4 * kBins;
      for (int pass = 0; pass < 2; ++pass) {
        float norm = 1e-3f;
        for (int k = 0; k < kBlock; ++k) norm += block[k] * block[k];
        const float inv = 1.f / std::sqrt(norm);
        for (int k = 0; k < kBlock; ++k)
          block[k] = pass == 0 ? std::min(block[k] * inv, 0.2f) : block[k] * inv;
      }
    }
}

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace

double lid_gap_ratio(const Landmarks& u, bool left_eye) {
  return eye_aspect_ratio(PixelLandmarks(u.cast<double>()), left_eye);
}

namespace {

// Mean signed distances of the upper lid points above and the lower lid points below the corners' line,
// over the eye width.
std::pair<double, double> lid_heights(const Landmarks& u, bool left_eye) {
  const int o = left_eye ? 42 : 36;
  const Eigen::Vector2d a = u.row(o).cast<double>().transpose(), b = u.row(o + 3).cast<double>().transpose();
  const double width = (b - a).norm();
  if (!(width > 0)) return {0.0, 0.0};
  const Eigen::Vector2d e = (b - a) / width, down(-e.y(), e.x());
  auto below = [&](int k) { return (u.row(k).cast<double>().transpose() - a).dot(down) / width; };
  return {-0.5 * (below(o + 1) + below(o + 2)), 0.5 * (below(o + 5) + below(o + 4))};
}

}  // namespace

double upper_lid_height(const Landmarks& u, bool left_eye) { return lid_heights(u, left_eye).first; }

cv::Mat canonical_eye_patch(const cv::Mat& image, const Landmarks& landmarks, bool left_eye) {
  cv::Mat patch = eye_patch(image, landmarks, left_eye, kEyePx);
  if (left_eye) cv::flip(patch, patch, 1);
  return patch;
}

Eigen::VectorXf eye_descriptor(const cv::Mat& patch, int cell) {
  if (patch.cols != kPatchW || patch.rows != kPatchH || patch.type() != CV_8UC1)
    throw std::invalid_argument("eye descriptor: the patch must be 48 x 32 8-bit grey");
  if (cell != 4 && cell != 8) throw std::invalid_argument("eye descriptor: the HOG cell must be 4 or 8 px");
  const int hog_values = hog_size(cell);
  Eigen::VectorXf d(descriptor_size(cell));
  hog(patch, cell, d.data());
  // The 12 x 8 thumbnail: means of 4 x 4 pixel blocks, then zero mean and unit variance.
  constexpr int kStep = kPatchW / kThumbW;
  float* thumb = d.data() + hog_values;
  std::fill(thumb, thumb + kThumbW * kThumbH, 0.f);
  for (int y = 0; y < kPatchH; ++y) {
    const uchar* row = patch.ptr<uchar>(y);
    float* t = thumb + (y / kStep) * kThumbW;
    for (int x = 0; x < kPatchW; ++x) t[x / kStep] += row[x];
  }
  const int n = kThumbW * kThumbH;
  float mean = 0.f, var = 0.f;
  for (int i = 0; i < n; ++i) mean += thumb[i] *= 1.f / (kStep * kStep);
  mean /= static_cast<float>(n);
  for (int i = 0; i < n; ++i) var += (thumb[i] - mean) * (thumb[i] - mean);
  const float s = 1.f / std::max(std::sqrt(var / static_cast<float>(n)), 2.f);  // flat patches stay near 0
  for (int i = 0; i < n; ++i) thumb[i] = (thumb[i] - mean) * s;
  return d;
}

Landmarks face_placed_eyes(const Landmarks& mean, const Landmarks& u) {
  // 2D similarity x -> [a -b; b a] x + t by least squares over the stable points (Umeyama).
  std::vector<int> rows;
  for (int k = 17; k <= 35; ++k) rows.push_back(k);
  for (int k : {36, 39, 42, 45}) rows.push_back(k);
  Eigen::RowVector2d mc = Eigen::RowVector2d::Zero(), uc = Eigen::RowVector2d::Zero();
  for (int k : rows) mc += mean.row(k).cast<double>(), uc += u.row(k).cast<double>();
  mc /= static_cast<double>(rows.size());
  uc /= static_cast<double>(rows.size());
  double sxx = 0, sab = 0, sba = 0;
  for (int k : rows) {
    const Eigen::RowVector2d p = mean.row(k).cast<double>() - mc, q = u.row(k).cast<double>() - uc;
    sxx += p.squaredNorm();
    sab += p.x() * q.x() + p.y() * q.y();
    sba += p.x() * q.y() - p.y() * q.x();
  }
  Landmarks out = u;
  if (!(sxx > 0) || !std::isfinite(sab + sba)) return out;
  const double a = sab / sxx, b = sba / sxx;
  for (int k = 36; k < 48; ++k) {
    const Eigen::RowVector2d p = mean.row(k).cast<double>() - mc;
    out.row(k) =
        Eigen::RowVector2d(a * p.x() - b * p.y() + uc.x(), b * p.x() + a * p.y() + uc.y()).cast<float>();
  }
  return out;
}

namespace {

// The box around the six points of the eye starting at point o, grown by pad pixels on every side and
// clipped to an image of the given size: where the synthetic eyes change the picture.
cv::Rect eye_box(const Landmarks& u, int o, float pad, cv::Size size) {
  float x0 = u(o, 0), x1 = x0, y0 = u(o, 1), y1 = y0;
  for (int k = o; k < o + 6; ++k)
    x0 = std::min(x0, u(k, 0)), x1 = std::max(x1, u(k, 0)), y0 = std::min(y0, u(k, 1)),
    y1 = std::max(y1, u(k, 1));
  return cv::Rect(cv::Point(static_cast<int>(x0 - pad), static_cast<int>(y0 - pad)),
                  cv::Point(static_cast<int>(x1 + pad) + 1, static_cast<int>(y1 + pad) + 1)) &
         cv::Rect(cv::Point(0, 0), size);
}

}  // namespace

cv::Mat close_eye(const cv::Mat& image, const Landmarks& u, bool left_eye) {
  if (image.empty() || image.type() != CV_8UC1) throw std::invalid_argument("close eye: needs a grey image");
  const int o = left_eye ? 42 : 36;
  const float width = (u.row(o + 3) - u.row(o)).norm();
  cv::Mat out = image.clone();
  if (!(width > 2.f)) return out;
  const cv::Rect box = eye_box(u, o, 0.4f * width, image.size());
  if (box.width < 4 || box.height < 4) return out;
  cv::Mat roi = out(box);
  auto at = [&](int k) {
    return cv::Point2f(u(k, 0) - static_cast<float>(box.x), u(k, 1) - static_cast<float>(box.y));
  };
  // The eye opening: the polygon of the six eye points, grown a little to take the lid edges too.
  std::vector<cv::Point> polygon;
  for (int k = o; k < o + 6; ++k) polygon.push_back(at(k));
  cv::Mat mask = cv::Mat::zeros(roi.size(), CV_8U);
  cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{polygon}, cv::Scalar(255));
  const int grow = std::max(1, static_cast<int>(std::lround(width / 12.f)));
  cv::dilate(mask, mask, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * grow + 1, 2 * grow + 1)));
  // The lash colour: dark, as the darkest part of the open eye.
  std::vector<uchar> inside;
  for (int y = 0; y < roi.rows; ++y)
    for (int x = 0; x < roi.cols; ++x)
      if (mask.at<uchar>(y, x)) inside.push_back(roi.at<uchar>(y, x));
  if (inside.empty()) return out;
  std::nth_element(inside.begin(), inside.begin() + static_cast<std::ptrdiff_t>(inside.size() / 10),
                   inside.end());
  const uchar lash = inside[inside.size() / 10];
  cv::Mat filled;
  cv::inpaint(roi, mask, filled, std::max(3.0, width / 6.0), cv::INPAINT_TELEA);
  filled.copyTo(roi);
  // The closed lids meet near the lower lid: a curve from corner to corner through points 70% of the
  // way down from the upper lid.
  const cv::Point2f a = at(o), b = at(o + 3);
  const cv::Point2f m1 = 0.3f * at(o + 1) + 0.7f * at(o + 5), m2 = 0.3f * at(o + 2) + 0.7f * at(o + 4);
  std::vector<cv::Point> line;
  constexpr int kShift = 4;  // sub-pixel drawing
  for (const cv::Point2f& p : {a, m1, m2, b})
    line.emplace_back(cv::Point(cvRound(p.x * 16), cvRound(p.y * 16)));
  const int thickness = std::max(1, static_cast<int>(std::lround(width / 30.f)));
  cv::polylines(roi, std::vector<std::vector<cv::Point>>{line}, false, cv::Scalar(lash), thickness,
                cv::LINE_AA, kShift);
  return out;
}

cv::Mat squeeze_eye(const cv::Mat& image, const Landmarks& u, bool left_eye, std::mt19937& rng) {
  if (image.empty() || image.type() != CV_8UC1)
    throw std::invalid_argument("squeeze eye: needs a grey image");
  cv::Mat out = close_eye(image, u, left_eye);
  const int o = left_eye ? 42 : 36;
  // The eye's frame: t along the corners' line from point o, n across it (downwards in the image).
  const Eigen::Vector2f a = u.row(o).transpose(), axis = (u.row(o + 3) - u.row(o)).transpose();
  const float width = axis.norm();
  if (!(width > 4.f)) return out;
  const Eigen::Vector2f e = axis / width, normal(-e.y(), e.x());
  auto local_n = [&](int k) { return (u.row(k).transpose() - a).dot(normal); };
  // Where close_eye() drew the lash line, as a height over t (its four points, linearly between).
  const float n1 = 0.3f * local_n(o + 1) + 0.7f * local_n(o + 5),
              n2 = 0.3f * local_n(o + 2) + 0.7f * local_n(o + 4);
  const float n3 = local_n(o + 3);
  auto lash = [&](float s) {  // s = t / width in [0, 1]
    if (s < 1.f / 3) return 3 * s * n1;
    if (s < 2.f / 3) return n1 + (3 * s - 1) * (n2 - n1);
    return n2 + (3 * s - 2) * (n3 - n2);
  };
  std::uniform_real_distribution<float> unit(0.f, 1.f);
  auto uniform = [&](float lo, float hi) { return lo + (hi - lo) * unit(rng); };
  // The creases go into a mask that darkens the picture, so they keep the skin's own texture.
  const cv::Rect box = eye_box(u, o, 0.6f * width, image.size());
  if (box.width < 4 || box.height < 4) return out;
  cv::Mat mask = cv::Mat::zeros(box.size(), CV_8U);
  constexpr int kShift = 4;  // sub-pixel drawing
  auto pixel = [&](float t, float n) {
    const Eigen::Vector2f p = a + t * e + n * normal;
    return cv::Point(cvRound((p.x() - static_cast<float>(box.x)) * 16),
                     cvRound((p.y() - static_cast<float>(box.y)) * 16));
  };
  const int thickness = std::max(1, static_cast<int>(std::lround(width / 20.f)));
  auto draw = [&](const std::vector<cv::Point>& line, float strength) {
    cv::polylines(mask, std::vector<std::vector<cv::Point>>{line}, false, cv::Scalar(255.0 * strength),
                  thickness, cv::LINE_AA, kShift);
  };
  // Lid folds above the lash line, arched like the upper lid, and below it, bowed like the lower one.
  const int above = std::uniform_int_distribution<int>(1, 3)(rng),
            below = std::uniform_int_distribution<int>(0, 2)(rng);
  for (int side = 0; side < 2; ++side)
    for (int k = 0; k < (side == 0 ? above : below); ++k) {
      const float lift = width * (side == 0 ? 0.09f + 0.07f * static_cast<float>(k)
                                            : 0.10f + 0.07f * static_cast<float>(k)) +
                         width * uniform(-0.02f, 0.02f);
      const float s0 = uniform(0.05f, 0.3f), s1 = uniform(0.7f, 0.95f);
      std::vector<cv::Point> line;
      for (int i = 0; i <= 12; ++i) {
        const float s = s0 + (s1 - s0) * static_cast<float>(i) / 12.f;
        const float bow = 0.6f + 0.4f * std::sin(3.14159265f * s);
        line.push_back(pixel(s * width, lash(s) + (side == 0 ? -1.f : 1.f) * lift * bow));
      }
      draw(line, uniform(0.5f, 1.f));
    }
  // Crow's feet: short lines fanning out from the outer corner (point 36 of the right eye, 45 of the left).
  const float outer = left_eye ? width : 0.f, out_dir = left_eye ? 1.f : -1.f;
  const int feet = std::uniform_int_distribution<int>(0, 3)(rng);
  for (int k = 0; k < feet; ++k) {
    const float angle = uniform(-0.6f, 0.6f), start = width * uniform(0.05f, 0.12f),
                length = width * uniform(0.15f, 0.3f);
    const float ct = std::cos(angle), st = std::sin(angle);
    draw({pixel(outer + out_dir * start * ct, start * st),
          pixel(outer + out_dir * (start + length) * ct, (start + length) * st)},
         uniform(0.4f, 0.9f));
  }
  cv::GaussianBlur(mask, mask, cv::Size(), std::max(0.5, width / 60.0));
  const float depth = uniform(0.3f, 0.6f);  // how much darker a fold's bottom is than the skin
  cv::Mat roi = out(box);
  for (int y = 0; y < roi.rows; ++y) {
    uchar* row = roi.ptr<uchar>(y);
    const uchar* m = mask.ptr<uchar>(y);
    for (int x = 0; x < roi.cols; ++x)
      row[x] = cv::saturate_cast<uchar>(static_cast<float>(row[x]) *
                                        (1.f - depth * static_cast<float>(m[x]) / 255.f));
  }
  return out;
}

cv::Mat narrow_eye(const cv::Mat& image, const Landmarks& u, bool left_eye, double factor) {
  if (image.empty() || image.type() != CV_8UC1) throw std::invalid_argument("narrow eye: needs a grey image");
  if (!(factor > 0.0 && factor <= 1.0))
    throw std::invalid_argument("narrow eye: the factor must be in (0, 1]");
  const int o = left_eye ? 42 : 36;
  cv::Mat out = image.clone();
  // The eye's frame: t along the corners' line, n across it (downwards in the image).
  const Eigen::Vector2f a = u.row(o).transpose(), axis = (u.row(o + 3) - u.row(o)).transpose();
  const float width = axis.norm();
  if (!(width > 4.f)) return out;
  const Eigen::Vector2f e = axis / width, normal(-e.y(), e.x());
  auto local = [&](int k) {
    const Eigen::Vector2f d = u.row(k).transpose() - a;
    return Eigen::Vector2f(d.dot(e), d.dot(normal));
  };
  // The lids as polylines over t: upper o, o+1, o+2, o+3; lower o, o+5, o+4, o+3.
  const std::array<Eigen::Vector2f, 4> upper = {local(o), local(o + 1), local(o + 2), local(o + 3)};
  const std::array<Eigen::Vector2f, 4> lower = {local(o), local(o + 5), local(o + 4), local(o + 3)};
  auto at = [](const std::array<Eigen::Vector2f, 4>& lid, float t) {
    for (int i = 0; i < 3; ++i)
      if (t <= lid[i + 1].x() || i == 2) {
        const float span = lid[i + 1].x() - lid[i].x();
        const float w = span > 1e-6f ? std::clamp((t - lid[i].x()) / span, 0.f, 1.f) : 0.f;
        return lid[i].y() + w * (lid[i + 1].y() - lid[i].y());
      }
    return lid[3].y();
  };
  const float band = 0.5f * width;  // how far above and below the lids the skin follows them
  const cv::Rect box = eye_box(u, o, band + 0.3f * width, image.size());
  if (box.width < 4 || box.height < 4) return out;
  cv::Mat map_x(box.size(), CV_32F), map_y(box.size(), CV_32F);
  const auto f = static_cast<float>(factor);
  for (int y = 0; y < box.height; ++y)
    for (int x = 0; x < box.width; ++x) {
      const Eigen::Vector2f p(static_cast<float>(x + box.x), static_cast<float>(y + box.y));
      const Eigen::Vector2f d = p - a;
      const float t = d.dot(e), n = d.dot(normal);
      Eigen::Vector2f src = p;
      if (t > 0.f && t < width) {
        const float nu = at(upper, t), nl = at(lower, t);
        const float centre = 0.5f * (nu + nl), half = std::max(0.5f * (nl - nu), 0.f);
        const float dn = n - centre, dist = std::abs(dn);
        float from = dist;  // the middle band of the opening stays; the lids close in over the rest
        if (dist > f * half && dist <= half + band)
          from = half + (dist - f * half) * band / std::max(half + band - f * half, 1e-6f);
        src = a + t * e + (centre + std::copysign(from, dn)) * normal;
      }
      map_x.at<float>(y, x) = src.x();
      map_y.at<float>(y, x) = src.y();
    }
  cv::Mat roi = out(box);
  cv::remap(image, roi, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  return out;
}

namespace {

// The patches of one eye of \p picture placed at \p placed: as it is and with `jitters` copies whose
// corners are moved by `sd` pixels, each (mirrored) also flipped, all labelled \p gap and \p upper_lid.
void add_patches(std::vector<EyeSample>& out, const cv::Mat& picture, double gap, double upper_lid,
                 const Landmarks& placed, bool left, int jitters, float sd, bool mirrored,
                 std::normal_distribution<float>& noise, std::mt19937& rng) {
  const int o = left ? 42 : 36;
  for (int j = 0; j <= jitters; ++j) {
    Landmarks u = placed;
    if (j > 0)
      for (int k : {o, o + 3}) u.row(k) += Eigen::RowVector2f(noise(rng), noise(rng)) * sd;
    EyeSample s{canonical_eye_patch(picture, u, left), gap, upper_lid};
    if (mirrored) {
      // The mirror image of a face turns this eye into the other eye: vertically the same, flipped left
      // to right, then into the canonical orientation again: the patch flipped.
      EyeSample m{cv::Mat(), gap, upper_lid};
      cv::flip(s.patch, m.patch, 1);
      out.push_back(std::move(m));
    }
    out.push_back(std::move(s));
  }
}

}  // namespace

std::vector<EyeSample> eye_samples(const cv::Mat& image, const Landmarks& truth,
                                   const EyeSampleOptions& options, std::mt19937& rng) {
  std::vector<EyeSample> out;
  std::normal_distribution<float> noise(0.f, 1.f);
  for (bool left : {false, true}) {
    const int o = left ? 42 : 36;
    const double gap = lid_gap_ratio(truth, left);
    const auto [up, low] = lid_heights(truth, left);
    const float sd = static_cast<float>(options.jitter_sd) * (truth.row(o + 3) - truth.row(o)).norm();
    // The eye as it is, and (synthetic_closed) painted closed, the lash line 70% of the way down.
    struct Version {
      cv::Mat picture;
      double gap, upper_lid;
    };
    std::vector<Version> versions = {{image, gap, up}};
    if (options.synthetic_closed && gap > 0.2)
      versions.push_back({close_eye(image, truth, left), 0.0, 0.3 * up - 0.7 * low});
    if (options.synthetic_squeezed && gap > 0.2)
      versions.push_back({squeeze_eye(image, truth, left, rng), 0.0, 0.3 * up - 0.7 * low});
    if (options.synthetic_narrow && gap > 0.25) {
      // A squint: the lids closed in to 25-60% of the opening around its middle, which is still seen.
      const double factor = std::uniform_real_distribution<double>(0.25, 0.6)(rng);
      versions.push_back({narrow_eye(image, truth, left, factor), factor * gap,
                          0.5 * (up - low) + factor * 0.5 * (up + low)});
    }
    for (std::size_t v = 0; v < versions.size(); ++v)
      for (int placed = 0; placed < (options.mean_shape ? 2 : 1); ++placed)
        // The painted copies without jitters: a fifth of the patches, not half.
        add_patches(out, versions[v].picture, versions[v].gap, versions[v].upper_lid,
                    placed ? face_placed_eyes(*options.mean_shape, truth) : truth, left,
                    v == 0 ? options.jitters : 0, sd, options.mirrored, noise, rng);
  }
  return out;
}

std::vector<EyeSample> eye_samples_at(const cv::Mat& image, const Landmarks& placement, double right_gap,
                                      double left_gap, const EyeSampleOptions& options, std::mt19937& rng) {
  std::vector<EyeSample> out;
  std::normal_distribution<float> noise(0.f, 1.f);
  for (bool left : {false, true}) {
    const int o = left ? 42 : 36;
    const float sd = static_cast<float>(options.jitter_sd) * (placement.row(o + 3) - placement.row(o)).norm();
    add_patches(out, image, left ? left_gap : right_gap, std::numeric_limits<double>::quiet_NaN(), placement,
                left, options.jitters, sd, options.mirrored, noise, rng);
  }
  return out;
}

void EyeOpennessModel::train_network(const Eigen::MatrixXf& x, const Eigen::VectorXf& y,
                                     const Eigen::VectorXf& w, const EyeTrainOptions& options,
                                     EyeOpennessModel& m) {
  // One hidden ReLU layer, output g = bias + v . relu(W z + c); Adam on the weighted squared error of
  // the standardized target, with L2 weight decay.
  const auto d = x.rows(), n = x.cols(), h = static_cast<Eigen::Index>(options.hidden);
  const float y_scale = std::max(std::sqrt((y.array() - m.bias_).square().matrix().dot(w) / w.sum()), 1e-3f);
  std::mt19937 rng(options.seed);
  std::normal_distribution<float> normal(0.f, 1.f);
  Eigen::MatrixXf w1(h, d);
  for (Eigen::Index i = 0; i < w1.size(); ++i)
    w1.data()[i] = normal(rng) * std::sqrt(2.f / static_cast<float>(d));
  Eigen::VectorXf b1 = Eigen::VectorXf::Constant(h, 0.01f), v(h);
  for (Eigen::Index i = 0; i < h; ++i) v[i] = normal(rng) / std::sqrt(static_cast<float>(h));
  float b2 = 0.f;
  // Adam moments.
  Eigen::MatrixXf mw1 = Eigen::MatrixXf::Zero(h, d), sw1 = mw1;
  Eigen::VectorXf mb1 = Eigen::VectorXf::Zero(h), sb1 = mb1, mv = mb1, sv = mb1;
  float mb2 = 0, sb2 = 0;
  const float lr = static_cast<float>(options.learning_rate),
              decay = static_cast<float>(options.weight_decay);
  constexpr float kBeta1 = 0.9f, kBeta2 = 0.999f, kEps = 1e-8f;
  constexpr Eigen::Index kBatch = 128;
  std::vector<Eigen::Index> order(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) order[static_cast<std::size_t>(i)] = i;
  int step = 0;
  Eigen::MatrixXf xb(d, kBatch);
  Eigen::VectorXf tb(kBatch), wb(kBatch);
  auto adam = [&](auto& param, auto& mom, auto& sec, const auto& grad, float c1, float c2) {
    mom = kBeta1 * mom + (1 - kBeta1) * grad;
    sec = kBeta2 * sec + (1 - kBeta2) * grad.cwiseProduct(grad);
    param -= (lr * (mom / c1).array() / ((sec / c2).array().sqrt() + kEps)).matrix();
  };
  for (int epoch = 0; epoch < options.epochs; ++epoch) {
    std::shuffle(order.begin(), order.end(), rng);
    for (Eigen::Index start = 0; start + kBatch <= n; start += kBatch) {
      for (Eigen::Index j = 0; j < kBatch; ++j) {
        const Eigen::Index i = order[static_cast<std::size_t>(start + j)];
        xb.col(j) = x.col(i);
        tb[j] = (y[i] - m.bias_) / y_scale;
        wb[j] = w[i];
      }
      const float wsum = wb.sum();
      const Eigen::MatrixXf pre = (w1 * xb).colwise() + b1;
      const Eigen::MatrixXf act = pre.cwiseMax(0.f);
      const Eigen::RowVectorXf out = (v.transpose() * act).array() + b2;
      const Eigen::RowVectorXf dy = 2.f * (out - tb.transpose()).cwiseProduct(wb.transpose()) / wsum;
      const Eigen::VectorXf gv = act * dy.transpose() + decay * v;
      const float gb2 = dy.sum();
      const Eigen::MatrixXf dpre = ((v * dy).array() * (pre.array() > 0.f).cast<float>()).matrix();
      const Eigen::MatrixXf gw1 = dpre * xb.transpose() + decay * w1;
      const Eigen::VectorXf gb1 = dpre.rowwise().sum();
      ++step;
      const float c1 = 1 - std::pow(kBeta1, static_cast<float>(step)),
                  c2 = 1 - std::pow(kBeta2, static_cast<float>(step));
      adam(w1, mw1, sw1, gw1, c1, c2);
      adam(b1, mb1, sb1, gb1, c1, c2);
      adam(v, mv, sv, gv, c1, c2);
      mb2 = kBeta1 * mb2 + (1 - kBeta1) * gb2;
      sb2 = kBeta2 * sb2 + (1 - kBeta2) * gb2 * gb2;
      b2 -= lr * (mb2 / c1) / (std::sqrt(sb2 / c2) + kEps);
    }
  }
  // Fold the target's scale into the output layer.
  m.hidden_weights_ = w1;
  m.hidden_bias_ = b1;
  m.weights_ = v * y_scale;
  m.bias_ += b2 * y_scale;
}

EyeOpennessModel EyeOpennessModel::train(const std::vector<EyeSample>& samples,
                                         const EyeTrainOptions& options) {
  if (samples.size() < 50) throw std::invalid_argument("eye model: fewer than 50 training samples");
  if (!(options.ridge > 0)) throw std::invalid_argument("eye model: the ridge penalty must be positive");
  if (!(options.closed_weight > 0))
    throw std::invalid_argument("eye model: the closed-eye weight must be positive");
  const auto n = static_cast<Eigen::Index>(samples.size());
  EyeOpennessModel m;
  m.cell_ = options.cell;
  m.target_ = options.target;
  Eigen::MatrixXf x(descriptor_size(options.cell == 4 ? 4 : 8), n);
  Eigen::VectorXf y(n), w(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const EyeSample& s = samples[static_cast<std::size_t>(i)];
    x.col(i) = eye_descriptor(s.patch, options.cell);
    const double target = options.target == EyeTarget::upper_lid ? s.upper_lid : s.gap;
    if (!std::isfinite(target))
      throw std::invalid_argument("eye model: a sample has no upper lid height (video frames have none)");
    y[i] = static_cast<float>(target);
    w[i] = s.gap < 0.1 ? static_cast<float>(options.closed_weight) : 1.f;
  }
  const float total = w.sum();
  m.mean_ = x * w / total;
  x.colwise() -= m.mean_;
  m.inv_scale_ = (x.array().square().matrix() * w / total).cwiseSqrt().unaryExpr([](float s) {
    return s > 1e-6f ? 1.f / s : 0.f;
  });
  x = m.inv_scale_.asDiagonal() * x;
  m.bias_ = y.dot(w) / total;
  if (options.hidden > 0) {
    train_network(x, y, w, options, m);
  } else {
    // (X W X^T + ridge sum(w) I) v = X W (y - mean), in double for the normal equations.
    const Eigen::MatrixXd xd = x.cast<double>();
    const Eigen::VectorXd wd = w.cast<double>();
    Eigen::MatrixXd a = xd * wd.asDiagonal() * xd.transpose();
    a.diagonal().array() += options.ridge * static_cast<double>(total);
    const Eigen::VectorXd b = xd * (wd.array() * (y.array() - m.bias_).cast<double>()).matrix();
    m.weights_ = a.llt().solve(b).cast<float>();
  }
  if (!m.weights_.allFinite() || !m.hidden_weights_.allFinite())
    throw std::runtime_error("eye model: training diverged (non-finite weights)");
  std::vector<double> closed, open;
  for (const EyeSample& s : samples) {
    if (s.gap < 0.05) closed.push_back(m.predict(s.patch));
    if (s.gap > 0.25) open.push_back(m.predict(s.patch));
  }
  if (closed.empty() || open.empty())
    throw std::invalid_argument(
        "eye model: the samples need both closed (gap < 0.05) and open (> 0.25) eyes");
  m.closed_ = static_cast<float>(median(closed));
  m.open_ = static_cast<float>(median(open));
  if (!(m.open_ > m.closed_ + 0.02f))
    throw std::runtime_error("eye model: training does not separate closed from open eyes");
  return m;
}

void EyeOpennessModel::set_references(double closed, double open) {
  if (!(open > closed) || !std::isfinite(open) || !std::isfinite(closed))
    throw std::invalid_argument("eye model: the open reference must be above the closed one");
  closed_ = static_cast<float>(closed);
  open_ = static_cast<float>(open);
}

double EyeOpennessModel::predict(const cv::Mat& patch) const {
  const Eigen::VectorXf d = eye_descriptor(patch, cell_);
  const Eigen::VectorXf z = inv_scale_.cwiseProduct(d - mean_);
  const double g = hidden_weights_.size() == 0
                       ? bias_ + weights_.dot(z)
                       : bias_ + weights_.dot((hidden_weights_ * z + hidden_bias_).cwiseMax(0.f));
  return std::isfinite(g) ? g : 0.0;
}

EyeOpenness EyeOpennessModel::measure(const cv::Mat& image, const Landmarks& landmarks,
                                      EyePlacement placement) const {
  const EyeOpenness gap = measure_raw(image, landmarks, placement);
  return {openness(gap.left), openness(gap.right)};
}

double EyeOpennessModel::openness(double gap) const {
  return std::max(0.0, (gap - closed_) / static_cast<double>(open_ - closed_));
}

EyeOpenness EyeOpennessModel::measure_raw(const cv::Mat& image, const Landmarks& landmarks,
                                          EyePlacement placement) const {
  if (image.empty()) throw std::invalid_argument("eye openness: empty image");
  if (!landmarks.middleRows(17, 31).allFinite())
    throw std::invalid_argument("eye openness: eye points not finite");
  if (!has_mean_shape_) placement = EyePlacement::own;
  // A colour frame: only the grey of the eyes' neighbourhood (converting the whole frame per eye
  // would cost more than the model).
  cv::Mat grey = image;
  Landmarks local = landmarks;
  if (image.channels() == 3) {
    Eigen::RowVector2f lo = landmarks.middleRows(17, 31).colwise().minCoeff();
    Eigen::RowVector2f hi = landmarks.middleRows(17, 31).colwise().maxCoeff();
    const float margin = 0.5f * (hi - lo).maxCoeff() + 4.f;
    const cv::Rect box = cv::Rect(cv::Point(static_cast<int>(std::floor(lo.x() - margin)),
                                            static_cast<int>(std::floor(lo.y() - margin))),
                                  cv::Point(static_cast<int>(std::ceil(hi.x() + margin)),
                                            static_cast<int>(std::ceil(hi.y() + margin)))) &
                         cv::Rect(0, 0, image.cols, image.rows);
    // The eyes are outside the frame: no sign of a closed eye (BlinkEstimator takes the larger closure).
    if (box.width < 2 || box.height < 2) return {open_, open_};
    cv::cvtColor(image(box), grey, cv::COLOR_BGR2GRAY);
    local.col(0).array() -= static_cast<float>(box.x);
    local.col(1).array() -= static_cast<float>(box.y);
  }
  const Landmarks placed = placement == EyePlacement::own ? local : face_placed_eyes(mean_shape_, local);
  auto gap = [&](bool left) {
    const double g =
        predict(canonical_eye_patch(grey, placement == EyePlacement::face ? placed : local, left));
    return placement == EyePlacement::both ? 0.5 * (g + predict(canonical_eye_patch(grey, placed, left))) : g;
  };
  return {gap(true), gap(false)};
}

void EyeOpennessModel::save(const std::string& path) const {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write eye model '" + path + "'");
  // A lid-gap model is written as version 2 (no target line), so that it reads as before and re-trains to
  // the same bytes.
  const bool says_target = target_ != EyeTarget::lid_gap;
  out << kHeader << ' ' << (says_target ? kVersion : 2) << '\n'
      << "cell " << cell_ << "\ndescriptor " << mean_.size() << '\n';
  if (says_target) out << "target upper_lid\n";
  out.precision(9);
  out << "bias " << bias_ << "\nclosed " << closed_ << "\nopen " << open_ << '\n';
  auto row = [&out](const char* name, const Eigen::VectorXf& v) {
    out << name;
    for (float f : v) out << ' ' << f;
    out << '\n';
  };
  row("mean", mean_);
  row("inv_scale", inv_scale_);
  out << "hidden " << hidden_weights_.rows() << '\n';
  if (hidden_weights_.size() > 0) {
    for (Eigen::Index r = 0; r < hidden_weights_.rows(); ++r)
      row("hidden_row", hidden_weights_.row(r).transpose());
    row("hidden_bias", hidden_bias_);
  }
  row("weights", weights_);
  if (has_mean_shape_) {
    out << "mean_shape";
    for (int k = 0; k < kNumLandmarks; ++k) out << ' ' << mean_shape_(k, 0) << ' ' << mean_shape_(k, 1);
    out << '\n';
  }
  if (!out) throw std::runtime_error("failed writing eye model '" + path + "'");
}

EyeOpennessModel EyeOpennessModel::load(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("eye model '" + path + "' not found or unreadable");
  auto bad = [&path](const std::string& why) {
    return std::runtime_error("eye model '" + path + "' is corrupt (" + why + ")");
  };
  std::string header;
  int version = 0;
  if (!(in >> header) || header != kHeader)
    throw std::runtime_error("'" + path + "' is not a toonface eye model (bad header)");
  if (!(in >> version) || version < 2 || version > kVersion) throw bad("unsupported version");
  auto key = [&](const char* name) {
    std::string k;
    if (!(in >> k) || k != name) throw bad(std::string("expected '") + name + "'");
  };
  auto number = [&]() {
    float f;
    if (!(in >> f) || !std::isfinite(f)) throw bad("missing or non-finite value");
    return f;
  };
  EyeOpennessModel m;
  key("cell");
  if (!(in >> m.cell_) || (m.cell_ != 4 && m.cell_ != 8)) throw bad("HOG cell size");
  key("descriptor");
  int size = 0;
  if (!(in >> size) || size != descriptor_size(m.cell_)) throw bad("descriptor size");
  if (version >= 3) {
    key("target");
    std::string target;
    in >> target;
    if (target == "upper_lid")
      m.target_ = EyeTarget::upper_lid;
    else if (target != "lid_gap")
      throw bad("target");
  }
  key("bias");
  m.bias_ = number();
  key("closed");
  m.closed_ = number();
  key("open");
  m.open_ = number();
  if (!(m.open_ > m.closed_)) throw bad("open reference not above closed");
  auto vector = [&](const char* name, Eigen::VectorXf& v) {
    key(name);
    v.resize(size);
    for (int i = 0; i < size; ++i) v[i] = number();
  };
  vector("mean", m.mean_);
  vector("inv_scale", m.inv_scale_);
  key("hidden");
  int hidden = -1;
  if (!(in >> hidden) || hidden < 0 || hidden > 1024) throw bad("hidden unit count");
  auto values = [&](const char* name, Eigen::VectorXf& v, int count) {
    key(name);
    v.resize(count);
    for (int i = 0; i < count; ++i) v[i] = number();
  };
  if (hidden > 0) {
    m.hidden_weights_.resize(hidden, size);
    Eigen::VectorXf r;
    for (int i = 0; i < hidden; ++i) {
      values("hidden_row", r, size);
      m.hidden_weights_.row(i) = r.transpose();
    }
    values("hidden_bias", m.hidden_bias_, hidden);
  }
  values("weights", m.weights_, hidden > 0 ? hidden : size);
  std::string rest;
  if (in >> rest) {
    if (rest != "mean_shape") throw bad("trailing data");
    for (int k = 0; k < kNumLandmarks; ++k) m.mean_shape_(k, 0) = number(), m.mean_shape_(k, 1) = number();
    m.has_mean_shape_ = true;
    if (in >> rest) throw bad("trailing data");
  }
  return m;
}

std::string default_eye_model_path() { return std::string(TOONFACE_TRACKING_MODEL_DIR) + "/eyes.tfeye"; }

}  // namespace toonface
