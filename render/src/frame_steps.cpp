// The steps both renderers share (see frame_steps.h).
#include "frame_steps.h"

#include <render/overlay.h>

#include "depth_edges.h"
#include "gl_back_end.h"
#include "soft_rasterizer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

namespace toonface {

void check_render_options(const RenderOptions& options) {
  if (options.width <= 0 || options.height <= 0 || options.width > 8192 || options.height > 8192)
    throw std::invalid_argument("render size " + std::to_string(options.width) + "x" +
                                std::to_string(options.height) + " is out of range (1..8192)");
  if (!(options.field_of_view_deg > 1 && options.field_of_view_deg < 170))
    throw std::invalid_argument("field of view must be in (1, 170) degrees");
  if (!(options.margin > 0.1)) throw std::invalid_argument("framing margin must be > 0.1");
  if (options.cpu_threads < 1 || options.cpu_threads > 64)
    throw std::invalid_argument("cpu_threads must be in 1..64, got " + std::to_string(options.cpu_threads));
  if (!(options.light.norm() > 0)) throw std::invalid_argument("light direction must be non-zero");
}

std::unique_ptr<RenderBackEnd> make_back_end(GlContext& context, const BackEndMesh& mesh,
                                             const RenderOptions& options) {
  if (options.backend == RenderBackend::cpu)
    return std::make_unique<SoftRasterizer>(mesh, options.width, options.height, options.cpu_threads);
  return std::make_unique<GlBackEnd>(context, mesh, options.width, options.height);
}

Eigen::Matrix4f flipped_perspective(double fov_y_deg, double aspect, double near, double far) {
  const double f = 1.0 / std::tan(fov_y_deg * M_PI / 360.0);
  Eigen::Matrix4f m = Eigen::Matrix4f::Zero();
  m(0, 0) = static_cast<float>(f / aspect);
  m(1, 1) = -static_cast<float>(f);
  m(2, 2) = static_cast<float>((far + near) / (near - far));
  m(2, 3) = static_cast<float>(2 * far * near / (near - far));
  m(3, 2) = -1.f;
  return m;
}

namespace {

// The model box's corners in pixels, padded, clipped to the image (all of it when a corner is behind
// the camera).
cv::Rect screen_box(const Eigen::Matrix4f& clip_from_model, const Eigen::Vector3f& lo,
                    const Eigen::Vector3f& hi, int w, int h, int pad) {
  float x0 = float(w), y0 = float(h), x1 = 0, y1 = 0;
  for (int corner = 0; corner < 8; ++corner) {
    Eigen::Vector4f p(corner & 1 ? hi.x() : lo.x(), corner & 2 ? hi.y() : lo.y(),
                      corner & 4 ? hi.z() : lo.z(), 1.f);
    Eigen::Vector4f c = clip_from_model * p;
    if (c.w() <= 1e-6f) return {0, 0, w, h};
    const float x = (c.x() / c.w() * 0.5f + 0.5f) * w, y = (c.y() / c.w() * 0.5f + 0.5f) * h;
    x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
  }
  cv::Rect box(int(std::floor(x0)) - pad, int(std::floor(y0)) - pad, int(std::ceil(x1 - x0)) + 2 * pad + 1,
               int(std::ceil(y1 - y0)) + 2 * pad + 1);
  return box & cv::Rect(0, 0, w, h);
}

}  // namespace

double draw_overlay(cv::Mat& image, const RenderOverlay& overlay) {
  const auto start = std::chrono::steady_clock::now();
  draw_camera_inset(image, overlay.camera, overlay.landmarks);
  draw_text_lines(image, overlay.text);
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

InkStyle default_ink(const RenderOptions& options) {
  InkStyle ink;
  ink.radius_px = options.outline_px * options.height / 300.f;
  return ink;
}

void ink_outline(cv::Mat& image, RenderBackEnd& back_end, const InkStyle& ink,
                 const Eigen::Matrix4f& clip_from_model, const Eigen::Vector3f& lo, const Eigen::Vector3f& hi,
                 float near, float far, float threshold) {
  const float radius = ink.radius_px;
  const cv::Rect box =
      screen_box(clip_from_model, lo, hi, image.cols, image.rows, int(std::ceil(radius)) + 2);
  if (!(radius > 0) || box.area() <= 0) return;
  DepthEdgeParams params;
  params.near = near;
  params.far = far;
  params.threshold = threshold;
  params.radius_px = radius;
  params.ink = ink.bgr;
  ink_depth_edges(image, back_end.read_depth(box), box, params);
}

}  // namespace toonface
