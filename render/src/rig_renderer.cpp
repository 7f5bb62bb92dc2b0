// Cartoon rendering of a blendshape rig: CPU blending (sparse deltas), seam-welded normals, a toon
// ramp, a screen-space ink outline from depth jumps, offscreen drawing and BGR readback.
#include <render/overlay.h>
#include <render/rig_renderer.h>

#include "depth_edges.h"
#include "gl.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <unordered_map>

namespace toonface {

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// Vertex attributes: 0 position, 1 normal (interleaved, rewritten per frame), 2 uv (static).
const char* kToonVertex = R"(#version 330 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec2 uv;
uniform mat4 model_view;
uniform mat4 projection;
out vec3 v_normal;
out vec3 v_view;
out vec2 v_uv;
void main() {
  vec4 p = model_view * vec4(position, 1.0);
  v_view = p.xyz;
  v_normal = mat3(model_view) * normal;
  v_uv = uv;
  gl_Position = projection * p;
}
)";

// Toon ramp: two tones (lit, cool shadow) with a soft highlight band, a small specular spot and a
// faint rim; band edges are anti-aliased with fwidth so they stay clean at any size.
const char* kToonFragment = R"(#version 330 core
in vec3 v_normal;
in vec3 v_view;
in vec2 v_uv;
uniform sampler2D diffuse;
uniform int textured;
uniform vec3 base_color;
uniform vec3 light;
out vec4 color;
float band(float x, float edge) {
  float w = max(fwidth(x), 1e-3);
  return smoothstep(edge - w, edge + w, x);
}
void main() {
  vec3 albedo = textured == 1 ? texture(diffuse, v_uv).rgb : base_color;
  vec3 n = normalize(v_normal);
  vec3 v = normalize(-v_view);
  float ndl = dot(n, light);
  float lit = band(ndl, 0.02);
  float high = band(ndl, 0.8);
  vec3 shadow = albedo * vec3(0.80, 0.66, 0.68);  // warm shadow: skin stays skin
  vec3 c = mix(shadow, albedo, lit);
  c = mix(c, min(albedo * 1.05 + 0.025, vec3(1.0)), 0.5 * high);
  float spec = band(dot(n, normalize(light + v)), 0.985);
  c += vec3(0.10) * spec * lit;
  float rim = band(1.0 - max(dot(n, v), 0.0), 0.88);
  c = mix(c, c * 0.85 + vec3(0.15), 0.25 * rim * lit);
  color = vec4(c, 1.0);
}
)";

Eigen::Matrix4f perspective(double fov_y_deg, double aspect, double near, double far) {
  const double f = 1.0 / std::tan(fov_y_deg * M_PI / 360.0);
  Eigen::Matrix4f m = Eigen::Matrix4f::Zero();
  m(0, 0) = static_cast<float>(f / aspect);
  m(1, 1) = static_cast<float>(f);
  m(2, 2) = static_cast<float>((far + near) / (near - far));
  m(2, 3) = static_cast<float>(2 * far * near / (near - far));
  m(3, 2) = -1.f;
  return m;
}

struct PositionHash {
  size_t operator()(const Eigen::Vector3d& p) const {
    size_t h = 0;
    for (int k = 0; k < 3; ++k) {
      double v = p[k] == 0.0 ? 0.0 : p[k];  // +0 and -0 alike
      std::uint64_t bits;
      std::memcpy(&bits, &v, sizeof bits);
      h ^= std::hash<std::uint64_t>()(bits) + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
    }
    return h;
  }
};

void check_rig(const BlendshapeRig& rig) {
  const std::string what = "rig '" + rig.name + "'";
  const int n = rig.vertex_count();
  if (n == 0 || rig.neutral.triangle_count() == 0)
    throw std::invalid_argument(what + " has no vertices or no triangles to draw");
  if (!rig.neutral.positions.allFinite())
    throw std::invalid_argument(what + ": neutral has non-finite positions");
  if (rig.neutral.triangles.minCoeff() < 0 || rig.neutral.triangles.maxCoeff() >= n)
    throw std::invalid_argument(what + ": a triangle index is out of range");
  if (rig.neutral.has_uvs() && rig.neutral.uvs.rows() != n)
    throw std::invalid_argument(what + ": " + std::to_string(rig.neutral.uvs.rows()) + " uvs for " +
                                std::to_string(n) + " vertices");
  for (const ShapeSet* set : {&rig.expressions, &rig.identities}) {
    if (set->names.size() != set->deltas.size())
      throw std::invalid_argument(what + ": shape names and deltas differ in count");
    for (int i = 0; i < set->size(); ++i)
      if (set->deltas[i].rows() != n || !set->deltas[i].allFinite())
        throw std::invalid_argument(what + ": shape '" + set->names[i] + "' has " +
                                    std::to_string(set->deltas[i].rows()) +
                                    " rows or non-finite offsets (needs " + std::to_string(n) + ")");
  }
  if (!rig.texture.empty() &&
      rig.texture.rgba.size() != static_cast<size_t>(rig.texture.width) * rig.texture.height * 4)
    throw std::invalid_argument(what + ": texture is not width x height RGBA");
}

}  // namespace

Eigen::Matrix3d rotation_matrix(const HeadPose& pose) {
  return (Eigen::AngleAxisd(pose.yaw, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(pose.pitch, Eigen::Vector3d::UnitX()) *
          Eigen::AngleAxisd(pose.roll, Eigen::Vector3d::UnitZ()))
      .toRotationMatrix();
}

RigRenderer::SparseShape RigRenderer::sparsify(const Points& delta, double tolerance) {
  SparseShape shape;
  for (Eigen::Index v = 0; v < delta.rows(); ++v) {
    if (delta.row(v).cwiseAbs().maxCoeff() <= tolerance) continue;
    shape.vertices.push_back(static_cast<int>(v));
    for (int k = 0; k < 3; ++k) shape.offsets.push_back(static_cast<float>(delta(v, k)));
  }
  return shape;
}

RigRenderer::RigRenderer(GlContext& context, const BlendshapeRig& rig, const RenderOptions& options)
    : context_(context), options_(options), rig_name_(rig.name) {
  check_rig(rig);
  if (options.width <= 0 || options.height <= 0 || options.width > 8192 || options.height > 8192)
    throw std::invalid_argument("render size " + std::to_string(options.width) + "x" +
                                std::to_string(options.height) + " is out of range (1..8192)");
  if (!(options.field_of_view_deg > 1 && options.field_of_view_deg < 170))
    throw std::invalid_argument("field of view must be in (1, 170) degrees");
  if (!(options.margin > 0.1)) throw std::invalid_argument("framing margin must be > 0.1");
  if (!(options.light.norm() > 0)) throw std::invalid_argument("light direction must be non-zero");

  // CPU data.
  const int n = rig.vertex_count();
  const Points& p0 = rig.neutral.positions;
  base_.resize(3 * size_t(n));
  for (int v = 0; v < n; ++v)
    for (int k = 0; k < 3; ++k) base_[3 * v + k] = static_cast<float>(p0(v, k));
  neutral_ = base_;
  positions_ = base_;
  vertex_data_.resize(6 * size_t(n));
  triangles_.resize(3 * size_t(rig.neutral.triangle_count()));
  for (int t = 0; t < rig.neutral.triangle_count(); ++t)
    for (int k = 0; k < 3; ++k)
      triangles_[3 * t + k] = static_cast<std::uint32_t>(rig.neutral.triangles(t, k));

  const Eigen::Vector3d lo = p0.colwise().minCoeff(), hi = p0.colwise().maxCoeff();
  const Eigen::Vector3d extent = hi - lo;
  const double tolerance = 1e-6 * std::max(extent.norm(), 1e-12);
  for (const auto& delta : rig.expressions.deltas) shapes_.push_back(sparsify(delta, tolerance));
  for (const auto& delta : rig.identities.deltas) identities_.push_back(sparsify(delta, tolerance));

  // Weld vertices at equal positions (UV seams split them) so normals and the outline stay smooth.
  weld_.resize(n);
  std::unordered_map<Eigen::Vector3d, int, PositionHash> first_at;
  first_at.reserve(size_t(n));
  for (int v = 0; v < n; ++v)
    weld_[v] = first_at.emplace(Eigen::Vector3d(p0.row(v).transpose()), v).first->second;
  normal_sums_.assign(3 * size_t(n), 0.f);

  // Framing: the neutral's box centred, fit in both directions with a margin.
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

  // GL data.
  context_.make_current();
  try {
    toon_program_ = gl::make_program(kToonVertex, kToonFragment, "toon shader");
    glGenVertexArrays(1, &vao_);
    glBindVertexArray(vao_);
    glGenBuffers(1, &dynamic_vbo_);
    glBindBuffer(GL_ARRAY_BUFFER, dynamic_vbo_);
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(vertex_data_.size() * sizeof(float)), nullptr, GL_DYNAMIC_DRAW);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float),
                          reinterpret_cast<void*>(3 * sizeof(float)));
    glEnableVertexAttribArray(0);
    glEnableVertexAttribArray(1);
    if (rig.neutral.has_uvs()) {
      std::vector<float> uvs(2 * size_t(n));
      for (int v = 0; v < n; ++v) {
        uvs[2 * v] = static_cast<float>(rig.neutral.uvs(v, 0));
        uvs[2 * v + 1] = static_cast<float>(1.0 - rig.neutral.uvs(v, 1));  // image rows run top-down
      }
      glGenBuffers(1, &uv_vbo_);
      glBindBuffer(GL_ARRAY_BUFFER, uv_vbo_);
      glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(uvs.size() * sizeof(float)), uvs.data(), GL_STATIC_DRAW);
      glVertexAttribPointer(2, 2, GL_FLOAT, GL_FALSE, 2 * sizeof(float), nullptr);
      glEnableVertexAttribArray(2);
    }
    glGenBuffers(1, &ebo_);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ebo_);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(triangles_.size() * sizeof(std::uint32_t)),
                 triangles_.data(), GL_STATIC_DRAW);
    glBindVertexArray(0);

    if (!rig.texture.empty() && rig.neutral.has_uvs()) {
      glGenTextures(1, &texture_);
      glBindTexture(GL_TEXTURE_2D, texture_);
      glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
      glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, rig.texture.width, rig.texture.height, 0, GL_RGBA,
                   GL_UNSIGNED_BYTE, rig.texture.rgba.data());
      glGenerateMipmap(GL_TEXTURE_2D);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_NEAREST);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
    }
    create_framebuffers();
    gl::check_error("RigRenderer setup");
  } catch (...) {
    destroy_gl();
    throw;
  }
}

void RigRenderer::create_framebuffers() {
  const int w = options_.width, h = options_.height;
  glGenFramebuffers(1, &fbo_);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glGenRenderbuffers(1, &color_rb_);
  glBindRenderbuffer(GL_RENDERBUFFER, color_rb_);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, w, h);
  glGenRenderbuffers(1, &depth_rb_);
  glBindRenderbuffer(GL_RENDERBUFFER, depth_rb_);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, w, h);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color_rb_);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_rb_);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    throw std::runtime_error("RigRenderer: the offscreen framebuffer is incomplete (" + std::to_string(w) +
                             "x" + std::to_string(h) + ")");
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

void RigRenderer::destroy_gl() {
  glDeleteFramebuffers(1, &fbo_);
  glDeleteRenderbuffers(1, &color_rb_);
  glDeleteRenderbuffers(1, &depth_rb_);
  glDeleteTextures(1, &texture_);
  glDeleteBuffers(1, &ebo_);
  glDeleteBuffers(1, &uv_vbo_);
  glDeleteBuffers(1, &dynamic_vbo_);
  glDeleteVertexArrays(1, &vao_);
  glDeleteProgram(toon_program_);
  fbo_ = color_rb_ = depth_rb_ = texture_ = ebo_ = uv_vbo_ = dynamic_vbo_ = vao_ = toon_program_ = 0;
}

RigRenderer::~RigRenderer() {
  try {
    context_.make_current();
    destroy_gl();
  } catch (...) {
    // The context is gone: its objects went with it.
  }
}

void RigRenderer::set_identity(const Eigen::VectorXd& identity) {
  if (identity.size() > static_cast<Eigen::Index>(identities_.size()))
    throw std::invalid_argument("rig '" + rig_name_ + "' has " + std::to_string(identities_.size()) +
                                " identity modes, got " + std::to_string(identity.size()) + " coefficients");
  if (!identity.allFinite()) throw std::invalid_argument("identity coefficients must be finite");
  std::vector<float> base = neutral_;
  for (Eigen::Index k = 0; k < identity.size(); ++k) {
    const float a = static_cast<float>(identity[k]);
    if (a == 0.f) continue;
    const SparseShape& s = identities_[k];
    for (size_t j = 0; j < s.vertices.size(); ++j)
      for (int c = 0; c < 3; ++c) base[3 * size_t(s.vertices[j]) + c] += a * s.offsets[3 * j + c];
  }
  base_ = std::move(base);
  dirty_ = true;
}

void RigRenderer::blend(const Eigen::VectorXd& weights) {
  positions_ = base_;
  for (size_t i = 0; i < shapes_.size(); ++i) {
    const float w = static_cast<float>(weights[Eigen::Index(i)]);
    if (w == 0.f) continue;
    const SparseShape& s = shapes_[i];
    const float* offset = s.offsets.data();
    for (int v : s.vertices) {
      float* p = &positions_[3 * size_t(v)];
      p[0] += w * offset[0];
      p[1] += w * offset[1];
      p[2] += w * offset[2];
      offset += 3;
    }
  }
  compute_normals();
}

void RigRenderer::compute_normals() {
  // Area-weighted face normals summed on each weld group's representative vertex.
  std::fill(normal_sums_.begin(), normal_sums_.end(), 0.f);
  const float* p = positions_.data();
  for (size_t t = 0; t < triangles_.size(); t += 3) {
    const std::uint32_t a = triangles_[t], b = triangles_[t + 1], c = triangles_[t + 2];
    const float e1[3] = {p[3 * b] - p[3 * a], p[3 * b + 1] - p[3 * a + 1], p[3 * b + 2] - p[3 * a + 2]};
    const float e2[3] = {p[3 * c] - p[3 * a], p[3 * c + 1] - p[3 * a + 1], p[3 * c + 2] - p[3 * a + 2]};
    const float n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                        e1[0] * e2[1] - e1[1] * e2[0]};
    for (std::uint32_t v : {a, b, c}) {
      float* s = &normal_sums_[3 * size_t(weld_[v])];
      s[0] += n[0];
      s[1] += n[1];
      s[2] += n[2];
    }
  }
  const size_t n = weld_.size();
  float lo[3] = {p[0], p[1], p[2]}, hi[3] = {p[0], p[1], p[2]};
  for (size_t v = 0; v < n; ++v) {
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], p[3 * v + k]);
      hi[k] = std::max(hi[k], p[3 * v + k]);
    }
    const float* s = &normal_sums_[3 * size_t(weld_[v])];
    const float length = std::sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
    const float inv = length > 0 ? 1.f / length : 0.f;
    float* out = &vertex_data_[6 * v];
    out[0] = p[3 * v];
    out[1] = p[3 * v + 1];
    out[2] = p[3 * v + 2];
    out[3] = s[0] * inv;
    out[4] = s[1] * inv;
    out[5] = s[2] * inv;
  }
  box_min_ = Eigen::Vector3f(lo[0], lo[1], lo[2]);
  box_max_ = Eigen::Vector3f(hi[0], hi[1], hi[2]);
}

cv::Rect RigRenderer::screen_box(const Eigen::Matrix4f& clip_from_model, int pad) const {
  // The posed rig's box corners in pixels (current positions: expressions may leave the neutral's box).
  const int w = options_.width, h = options_.height;
  float x0 = float(w), y0 = float(h), x1 = 0, y1 = 0;
  for (int corner = 0; corner < 8; ++corner) {
    Eigen::Vector4f p(corner & 1 ? box_max_.x() : box_min_.x(), corner & 2 ? box_max_.y() : box_min_.y(),
                      corner & 4 ? box_max_.z() : box_min_.z(), 1.f);
    Eigen::Vector4f c = clip_from_model * p;
    if (c.w() <= 1e-6f) return {0, 0, w, h};  // behind the camera: no bound, ink everything
    const float x = (c.x() / c.w() * 0.5f + 0.5f) * w, y = (c.y() / c.w() * 0.5f + 0.5f) * h;
    x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
  }
  cv::Rect box(int(std::floor(x0)) - pad, int(std::floor(y0)) - pad, int(std::ceil(x1 - x0)) + 2 * pad + 1,
               int(std::ceil(y1 - y0)) + 2 * pad + 1);
  return box & cv::Rect(0, 0, w, h);
}

cv::Mat RigRenderer::render(const Eigen::VectorXd& weights, const HeadPose& pose) {
  if (weights.size() != static_cast<Eigen::Index>(shapes_.size()))
    throw std::invalid_argument("rig '" + rig_name_ + "' has " + std::to_string(shapes_.size()) +
                                " expressions, got " + std::to_string(weights.size()) + " weights");
  if (!weights.allFinite()) throw std::invalid_argument("blendshape weights must be finite");
  if (!std::isfinite(pose.yaw) || !std::isfinite(pose.pitch) || !std::isfinite(pose.roll) ||
      !pose.translation.allFinite())
    throw std::invalid_argument("head pose must be finite");
  context_.make_current();

  auto start = Clock::now();
  timings_ = {};
  if (dirty_ || last_weights_.size() != weights.size() || last_weights_ != weights) {
    blend(weights);
    glBindBuffer(GL_ARRAY_BUFFER, dynamic_vbo_);
    glBufferSubData(GL_ARRAY_BUFFER, 0, GLsizeiptr(vertex_data_.size() * sizeof(float)), vertex_data_.data());
    last_weights_ = weights;
    dirty_ = false;
    timings_.blend_ms = ms_since(start);
  }

  // model: pivot at the head's centre, pose rotation, then translation in head heights; the camera
  // sits on +z looking at the origin.
  start = Clock::now();
  Eigen::Affine3f model_view = Eigen::Affine3f::Identity();
  model_view.translate(Eigen::Vector3f(0, 0, -camera_distance_));
  model_view.translate((pose.translation * head_height_).cast<float>());
  model_view.rotate(rotation_matrix(pose).cast<float>());
  model_view.translate(-center_);
  // Flip y so that GL's bottom-up rows read back top-down into the cv::Mat (winding flips with it).
  Eigen::Matrix4f projection =
      perspective(options_.field_of_view_deg, double(options_.width) / options_.height, near_, far_);
  projection.row(1) *= -1.f;
  const Eigen::Matrix4f mv = model_view.matrix();
  const Eigen::Vector3f light = options_.light.normalized().cast<float>();
  const float base_color[3] = {options_.base_color[0], options_.base_color[1], options_.base_color[2]};

  // The shaded rig. Back faces are culled: half the triangles never rasterize.
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glViewport(0, 0, options_.width, options_.height);
  const cv::Vec3b& bg = options_.background;
  glClearColor(bg[2] / 255.f, bg[1] / 255.f, bg[0] / 255.f, 1.f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glEnable(GL_CULL_FACE);
  glCullFace(GL_BACK);
  glFrontFace(GL_CW);  // counter-clockwise triangles appear clockwise after the y flip
  glBindVertexArray(vao_);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, texture_);
  glUseProgram(toon_program_);
  glUniformMatrix4fv(gl::uniform(toon_program_, "model_view"), 1, GL_FALSE, mv.data());
  glUniformMatrix4fv(gl::uniform(toon_program_, "projection"), 1, GL_FALSE, projection.data());
  glUniform1i(gl::uniform(toon_program_, "textured"), texture_ != 0);
  glUniform3fv(gl::uniform(toon_program_, "base_color"), 1, base_color);
  glUniform3f(gl::uniform(toon_program_, "light"), light.x(), light.y(), light.z());
  glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(triangles_.size()), GL_UNSIGNED_INT, nullptr);
  glBindVertexArray(0);
  glFrontFace(GL_CCW);
  glDisable(GL_CULL_FACE);
  glDisable(GL_DEPTH_TEST);
  timings_.draw_ms = ms_since(start);

  // Read back (llvmpipe finishes drawing here), then ink the depth jumps inside the head's box.
  start = Clock::now();
  cv::Mat image(options_.height, options_.width, CV_8UC3);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo_);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, options_.width, options_.height, GL_BGR, GL_UNSIGNED_BYTE, image.data);
  const float radius = options_.outline_px * options_.height / 300.f;
  const cv::Rect box = screen_box(projection * mv, int(std::ceil(radius)) + 2);
  if (options_.outline && radius > 0 && box.area() > 0) {
    depth_.create(options_.height, options_.width, CV_32F);
    cv::Mat roi = depth_(box);
    glPixelStorei(GL_PACK_ROW_LENGTH, options_.width);
    glReadPixels(box.x, box.y, box.width, box.height, GL_DEPTH_COMPONENT, GL_FLOAT, roi.data);
    glPixelStorei(GL_PACK_ROW_LENGTH, 0);
    DepthEdgeParams params;
    params.near = near_;
    params.far = far_;
    params.threshold = 0.03f * head_height_;
    params.radius_px = radius;
    ink_depth_edges(image, depth_, box, params);
  }
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  gl::check_error("RigRenderer::render");
  timings_.readback_ms = ms_since(start);
  return image;
}

cv::Mat RigRenderer::render(const Eigen::VectorXd& weights, const HeadPose& pose,
                            const RenderOverlay& overlay) {
  cv::Mat image = render(weights, pose);
  auto start = Clock::now();
  draw_camera_inset(image, overlay.camera, overlay.landmarks);
  draw_text_lines(image, overlay.text);
  timings_.overlay_ms = ms_since(start);
  return image;
}

}  // namespace toonface
