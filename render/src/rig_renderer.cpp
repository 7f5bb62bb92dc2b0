// RigRenderer: framing, the per-frame flow (blend when the weights change, pick the pieces to draw, draw
// on the back end, ink the depth jumps, overlay), the same for both back ends. Blending lives in
// avatar's RigBlender, rasterizing in the back ends (gl_back_end.h, soft_rasterizer.h), the hidden-piece
// probes in hidden_parts.h, the ink line in depth_edges.h.
#include <render/overlay.h>
#include <render/rig_renderer.h>

#include "frame_steps.h"
#include "hidden_parts.h"
#include "render_back_end.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

namespace toonface {

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

}  // namespace

RenderBackend default_render_backend() {
  const char* value = std::getenv("TOONFACE_RENDER_BACKEND");
  if (!value || !*value || std::strcmp(value, "cpu") == 0) return RenderBackend::cpu;
  if (std::strcmp(value, "gl") == 0) return RenderBackend::gl;
  throw std::invalid_argument(std::string("TOONFACE_RENDER_BACKEND must be 'cpu' or 'gl', got '") + value +
                              "'");
}

Eigen::Matrix3d rotation_matrix(const RenderPose& pose) {
  return (Eigen::AngleAxisd(pose.yaw, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(pose.pitch, Eigen::Vector3d::UnitX()) *
          Eigen::AngleAxisd(pose.roll, Eigen::Vector3d::UnitZ()))
      .toRotationMatrix();
}

RigRenderer::RigRenderer(GlContext& context, const BlendshapeRig& rig, const RenderOptions& options)
    : options_(options), rig_name_(rig.name), blender_(rig) {
  check_render_options(options);

  // Pieces: triangles sorted so that each is one range; the blender sums normals in that order too.
  mesh_ = std::make_unique<BackEndMesh>();
  BackEndMesh& mesh = *mesh_;
  const int n = rig.vertex_count();
  mesh.vertex_count = n;
  mesh.triangles = sort_by_piece(rig.neutral.triangles, blender_.weld(), mesh.piece_first);
  blender_.set_triangles(mesh.triangles);
  if (rig.neutral.has_uvs()) {
    mesh.uvs.resize(2 * size_t(n));
    for (int v = 0; v < n; ++v) {
      mesh.uvs[2 * size_t(v)] = static_cast<float>(rig.neutral.uvs(v, 0));
      mesh.uvs[2 * size_t(v) + 1] = static_cast<float>(1.0 - rig.neutral.uvs(v, 1));  // image rows top-down
    }
    mesh.textures = {rig.texture};
  }
  mesh.materials.resize(1);
  if (!rig.texture.empty() && rig.neutral.has_uvs()) mesh.materials[0].texture = 0;
  hidden_ = std::make_unique<HiddenParts>();

  // Framing: the neutral's box centred, fit in both directions with a margin.
  const Points& p0 = rig.neutral.positions;
  const Eigen::Vector3d lo = p0.colwise().minCoeff(), hi = p0.colwise().maxCoeff();
  const Eigen::Vector3d extent = hi - lo;
  center_ = (0.5 * (lo + hi)).cast<float>();
  head_height_ = static_cast<float>(std::max(extent.y(), 1e-9));
  const double aspect = double(options.width) / options.height;
  const double tan_half = std::tan(options.field_of_view_deg * M_PI / 360.0);
  const double half_h = 0.5 * extent.y() * options.margin, half_w = 0.5 * extent.x() * options.margin;
  const double half_depth = 0.5 * extent.z();
  camera_distance_ =
      static_cast<float>(std::max(half_h / tan_half, half_w / (tan_half * aspect)) + half_depth);
  const double radius = 0.5 * extent.norm();
  near_ = static_cast<float>(std::max(camera_distance_ - 3 * radius, 0.02 * camera_distance_));
  far_ = static_cast<float>(camera_distance_ + 3 * radius);

  backend_ = make_back_end(context, mesh, options_);
  learn_hidden_parts();
}

RigRenderer::~RigRenderer() = default;

int RigRenderer::hidden_part_count() const { return hidden_->count(); }
int RigRenderer::part_count() const { return mesh_->piece_count(); }
bool RigRenderer::textured() const { return mesh_->textured(); }

void RigRenderer::set_identity(const Eigen::VectorXd& identity) {
  blender_.set_identity(identity);
  dirty_ = true;
  learn_pending_ = true;  // the identity moves the pieces: learn again before the next frame
}

void RigRenderer::blend(const Eigen::VectorXd& weights) {
  blender_.blend(weights);
  const PointsF& positions = blender_.positions();
  // One pass over the rows (Eigen's column reductions of a row-major matrix stride through memory).
  box_min_ = box_max_ = positions.row(0).transpose();
  for (Eigen::Index v = 1; v < positions.rows(); ++v) {
    box_min_ = box_min_.cwiseMin(positions.row(v).transpose());
    box_max_ = box_max_.cwiseMax(positions.row(v).transpose());
  }
  backend_->set_vertices(positions, blender_.normals());
}

std::vector<int> RigRenderer::probe(const Eigen::VectorXd& weights, const RenderPose& pose) {
  // Pixels per piece in an ID render at the output size (no shading, no outline).
  blend(weights);
  return backend_->count_piece_pixels(model_view_matrix(pose), projection_matrix());
}

void RigRenderer::learn_hidden_parts() {
  learn_pending_ = false;
  if (options_.skip_hidden_parts)
    hidden_->learn(
        part_count(), expression_count(),
        [this](const Eigen::VectorXd& weights, const RenderPose& pose) { return probe(weights, pose); });
  else
    hidden_->clear();
  dirty_ = true;  // the probes left their blends in the back end
}

Eigen::Matrix4f RigRenderer::model_view_matrix(const RenderPose& pose) const {
  // Pivot at the head's centre, pose rotation, then translation in head heights; the camera sits on
  // +z looking at the origin.
  Eigen::Affine3f model_view = Eigen::Affine3f::Identity();
  model_view.translate(Eigen::Vector3f(0, 0, -camera_distance_));
  model_view.translate((pose.translation * head_height_).cast<float>());
  model_view.rotate(rotation_matrix(pose).cast<float>());
  model_view.translate(-center_);
  return model_view.matrix();
}

Eigen::Matrix4f RigRenderer::projection_matrix() const {
  // Flip y so that GL's bottom-up rows read back top-down into the cv::Mat (winding flips with it).
  return flipped_perspective(options_.field_of_view_deg, double(options_.width) / options_.height, near_,
                             far_);
}

cv::Mat RigRenderer::render(const Eigen::VectorXd& weights, const RenderPose& pose) {
  if (weights.size() != static_cast<Eigen::Index>(expression_count()))
    throw std::invalid_argument("rig '" + rig_name_ + "' has " + std::to_string(expression_count()) +
                                " expressions, got " + std::to_string(weights.size()) + " weights");
  if (!weights.allFinite()) throw std::invalid_argument("blendshape weights must be finite");
  if (!std::isfinite(pose.yaw) || !std::isfinite(pose.pitch) || !std::isfinite(pose.roll) ||
      !pose.translation.allFinite())
    throw std::invalid_argument("head pose must be finite");
  timings_ = {};
  if (learn_pending_) learn_hidden_parts();

  auto start = Clock::now();
  if (dirty_ || last_weights_.size() != weights.size() || last_weights_ != weights) {
    blend(weights);
    last_weights_ = weights;
    dirty_ = false;
    timings_.blend_ms = ms_since(start);
  }

  start = Clock::now();
  const Eigen::Matrix4f mv = model_view_matrix(pose), projection = projection_matrix();
  ToonShading shading;
  shading.light = options_.light.normalized().cast<float>();
  shading.base_color = options_.base_color;
  shading.background = options_.background;
  const std::vector<TriangleRun> runs =
      drawn_runs(hidden_->pieces_to_draw(part_count(), weights, pose), mesh_->piece_first);
  for (const TriangleRun& run : runs) timings_.triangles_drawn += run.count;
  backend_->draw(mv, projection, runs, shading);
  timings_.draw_ms = ms_since(start);

  // Read back, then ink the depth jumps inside the head's box.
  start = Clock::now();
  cv::Mat image = backend_->read_color();
  if (options_.outline)
    ink_outline(image, *backend_, default_ink(options_), projection * mv, box_min_, box_max_, near_, far_,
                0.03f * head_height_);
  timings_.readback_ms = ms_since(start);
  return image;
}

cv::Mat RigRenderer::render(const Eigen::VectorXd& weights, const RenderPose& pose,
                            const RenderOverlay& overlay) {
  cv::Mat image = render(weights, pose);
  timings_.overlay_ms = draw_overlay(image, overlay);
  return image;
}

}  // namespace toonface
