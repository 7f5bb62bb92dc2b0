// Cartoon rendering of a blendshape rig: CPU blending (sparse deltas), seam-welded normals, a toon
// ramp, a screen-space ink outline from depth jumps, offscreen drawing and BGR readback.
#include <render/overlay.h>
#include <render/rig_renderer.h>

#include "depth_edges.h"
#include "gl.h"
#include "soft_rasterizer.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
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

// Flat piece IDs for the hidden-part probes (see learn_hidden_parts()).
const char* kIdFragment = R"(#version 330 core
uniform vec4 id_color;
out vec4 color;
void main() { color = id_color; }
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

/// Calls \p draw_run(first_triangle, count) once per run of consecutive parts that are drawn (\p draw
/// has one flag per part, \p part_first the parts' first triangles and the total at the end), so that
/// each run is one draw call.
template <class F>
void for_each_drawn_run(const std::vector<char>& draw, const std::vector<int>& part_first, F&& draw_run) {
  const int parts = static_cast<int>(draw.size());
  for (int k = 0; k < parts;) {
    if (!draw[size_t(k)]) {
      ++k;
      continue;
    }
    int end = k + 1;
    while (end < parts && draw[size_t(end)]) ++end;
    draw_run(part_first[size_t(k)], part_first[size_t(end)] - part_first[size_t(k)]);
    k = end;
  }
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
  if (options.cpu_threads < 1 || options.cpu_threads > 64)
    throw std::invalid_argument("cpu_threads must be in 1..64, got " + std::to_string(options.cpu_threads));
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
  find_parts();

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
    id_program_ = gl::make_program(kToonVertex, kIdFragment, "piece ID shader");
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
      uvs_.resize(2 * size_t(n));
      for (int v = 0; v < n; ++v) {
        uvs_[2 * v] = static_cast<float>(rig.neutral.uvs(v, 0));
        uvs_[2 * v + 1] = static_cast<float>(1.0 - rig.neutral.uvs(v, 1));  // image rows run top-down
      }
      glGenBuffers(1, &uv_vbo_);
      glBindBuffer(GL_ARRAY_BUFFER, uv_vbo_);
      glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(uvs_.size() * sizeof(float)), uvs_.data(), GL_STATIC_DRAW);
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
    if (options_.backend == RenderBackend::cpu) {
      soft_ = std::make_unique<SoftRasterizer>(options_.width, options_.height, options_.cpu_threads);
      if (!rig.texture.empty() && rig.neutral.has_uvs()) soft_->set_texture(rig.texture);
    }
    learn_hidden_parts();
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
  glDeleteProgram(id_program_);
  fbo_ = color_rb_ = depth_rb_ = texture_ = ebo_ = uv_vbo_ = dynamic_vbo_ = vao_ = toon_program_ = 0;
  id_program_ = 0;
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
  learn_pending_ = true;  // the identity moves the pieces: learn again before the next frame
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
  Eigen::Matrix4f projection =
      perspective(options_.field_of_view_deg, double(options_.width) / options_.height, near_, far_);
  projection.row(1) *= -1.f;
  return projection;
}

void RigRenderer::find_parts() {
  // Connected pieces over the welded vertices (union-find), then triangles sorted by piece so that
  // each piece is one contiguous index range.
  const size_t n = weld_.size(), triangle_count = triangles_.size() / 3;
  std::vector<int> parent(n);
  for (size_t v = 0; v < n; ++v) parent[v] = static_cast<int>(v);
  auto find = [&](int v) {
    while (parent[size_t(v)] != v) v = parent[size_t(v)] = parent[size_t(parent[size_t(v)])];
    return v;
  };
  for (size_t t = 0; t < triangle_count; ++t) {
    const int a = find(weld_[triangles_[3 * t]]);
    for (int k = 1; k < 3; ++k) {
      const int b = find(weld_[triangles_[3 * t + k]]);
      if (a != b) parent[size_t(b)] = a;
    }
  }
  std::vector<int> piece_of_root(n, -1), triangle_piece(triangle_count);
  int pieces = 0;
  for (size_t t = 0; t < triangle_count; ++t) {
    int& piece = piece_of_root[size_t(find(weld_[triangles_[3 * t]]))];
    if (piece < 0) piece = pieces++;
    triangle_piece[t] = piece;
  }
  part_first_.assign(size_t(pieces) + 1, 0);
  for (int piece : triangle_piece) ++part_first_[size_t(piece) + 1];
  for (int k = 0; k < pieces; ++k) part_first_[size_t(k) + 1] += part_first_[size_t(k)];
  std::vector<int> next(part_first_.begin(), part_first_.end() - 1);
  std::vector<std::uint32_t> sorted(triangles_.size());
  for (size_t t = 0; t < triangle_count; ++t) {
    const int slot = next[size_t(triangle_piece[t])]++;
    for (int k = 0; k < 3; ++k) sorted[3 * size_t(slot) + k] = triangles_[3 * t + k];
  }
  triangles_ = std::move(sorted);
  triangle_part_.resize(triangle_count);
  for (int k = 0; k < pieces; ++k)
    std::fill(triangle_part_.begin() + part_first_[size_t(k)],
              triangle_part_.begin() + part_first_[size_t(k) + 1], k);
}

std::vector<int> RigRenderer::probe_visible_cpu(const Eigen::VectorXd& weights, const RenderPose& pose) {
  blend(weights);
  soft_->begin(vertex_data_.data(), uvs_.empty() ? nullptr : uvs_.data(), static_cast<int>(weld_.size()),
               triangles_.data(), model_view_matrix(pose), projection_matrix());
  soft_->draw(0, static_cast<int>(triangles_.size() / 3));
  soft_->finish(nullptr);
  std::vector<int> counts(size_t(part_count()), 0);
  const cv::Mat& ids = soft_->ids();
  for (const std::int32_t *p = ids.ptr<std::int32_t>(), *end = p + ids.total(); p != end; ++p)
    if (*p > 0) ++counts[size_t(triangle_part_[size_t(*p - 1)])];
  return counts;
}

std::vector<int> RigRenderer::probe_visible(const Eigen::VectorXd& weights, const RenderPose& pose) {
  // Pixels per piece in an ID render at the output size (no shading, no outline).
  if (soft_) return probe_visible_cpu(weights, pose);
  blend(weights);
  glBindBuffer(GL_ARRAY_BUFFER, dynamic_vbo_);
  glBufferSubData(GL_ARRAY_BUFFER, 0, GLsizeiptr(vertex_data_.size() * sizeof(float)), vertex_data_.data());
  const Eigen::Matrix4f mv = model_view_matrix(pose), projection = projection_matrix();
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glViewport(0, 0, options_.width, options_.height);
  glClearColor(0, 0, 0, 0);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glEnable(GL_CULL_FACE);
  glCullFace(GL_BACK);
  glFrontFace(GL_CW);
  glBindVertexArray(vao_);
  glUseProgram(id_program_);
  glUniformMatrix4fv(gl::uniform(id_program_, "model_view"), 1, GL_FALSE, mv.data());
  glUniformMatrix4fv(gl::uniform(id_program_, "projection"), 1, GL_FALSE, projection.data());
  const GLint id_color = gl::uniform(id_program_, "id_color");
  const int pieces = part_count();
  for (int k = 0; k < pieces; ++k) {
    const int id = k + 1;  // 0 = background
    glUniform4f(id_color, float(id & 255) / 255.f, float((id >> 8) & 255) / 255.f, float(id >> 16) / 255.f,
                1.f);
    glDrawElements(GL_TRIANGLES, 3 * (part_first_[size_t(k) + 1] - part_first_[size_t(k)]), GL_UNSIGNED_INT,
                   reinterpret_cast<void*>(3 * size_t(part_first_[size_t(k)]) * sizeof(std::uint32_t)));
  }
  glBindVertexArray(0);
  glFrontFace(GL_CCW);
  glDisable(GL_CULL_FACE);
  glDisable(GL_DEPTH_TEST);
  cv::Mat ids(options_.height, options_.width, CV_8UC4);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, options_.width, options_.height, GL_RGBA, GL_UNSIGNED_BYTE, ids.data);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  std::vector<int> counts(size_t(pieces), 0);
  for (const cv::Vec4b *p = ids.ptr<cv::Vec4b>(), *end = p + ids.total(); p != end; ++p) {
    const int id = (*p)[0] | ((*p)[1] << 8) | ((*p)[2] << 16);
    if (id > 0 && id <= pieces) ++counts[size_t(id - 1)];
  }
  return counts;
}

void RigRenderer::learn_hidden_parts() {
  learn_pending_ = false;
  hidden_.clear();
  hidden_flag_.assign(size_t(part_count()), 0);
  if (!options_.skip_hidden_parts || part_count() < 2) return;
  const RenderPose poses[] = {{0, 0, 0}, {0.7, 0, 0}, {-0.7, 0, 0}, {0, 0.5, 0}, {0, -0.5, 0}};
  const int expressions = expression_count();
  Eigen::VectorXd weights = Eigen::VectorXd::Zero(expressions);
  // Pieces some pose shows at rest are always drawn.
  std::vector<char> seen(size_t(part_count()), 0);
  for (const RenderPose& pose : poses) {
    const std::vector<int> counts = probe_visible(weights, pose);
    for (size_t k = 0; k < counts.size(); ++k) seen[k] |= counts[k] > 0;
  }
  std::vector<int> index_of(size_t(part_count()), -1);
  for (int k = 0; k < part_count(); ++k)
    if (!seen[size_t(k)]) {
      index_of[size_t(k)] = static_cast<int>(hidden_.size());
      hidden_.push_back({k, {}});
      hidden_flag_[size_t(k)] = 1;
    }
  if (hidden_.empty()) {
    dirty_ = true;
    return;
  }
  // Which hidden pieces a weight of one expression shows in any pose.
  auto revealed_at = [&](int expression, double w) {
    weights.setZero();
    weights[expression] = w;
    std::vector<char> shown(hidden_.size(), 0);
    for (const RenderPose& pose : poses) {
      const std::vector<int> counts = probe_visible(weights, pose);
      for (size_t h = 0; h < hidden_.size(); ++h) shown[h] |= counts[size_t(hidden_[h].part)] > 0;
    }
    return shown;
  };
  const float ladder[] = {0.125f, 0.25f, 0.5f};
  for (int i = 0; i < expressions; ++i) {
    const std::vector<char> at_one = revealed_at(i, 1.0);
    if (std::find(at_one.begin(), at_one.end(), 1) == at_one.end()) continue;
    // Largest probed weight that still hides each piece (0: even 1/8 shows it).
    std::vector<float> hides(hidden_.size(), 0.f);
    std::vector<char> shown(hidden_.size(), 0);
    for (float w : ladder) {
      const std::vector<char> now = revealed_at(i, w);
      for (size_t h = 0; h < hidden_.size(); ++h) {
        shown[h] |= now[h];
        if (!shown[h]) hides[h] = w;
      }
    }
    for (size_t h = 0; h < hidden_.size(); ++h)
      if (at_one[h]) hidden_[h].revealers.push_back({i, hides[h]});
  }
  dirty_ = true;  // the probes left their blends in the buffers
}

bool RigRenderer::needs_part(size_t hidden, const Eigen::VectorXd& weights) const {
  double sum = 0;
  for (const auto& [i, hides] : hidden_[hidden].revealers) {
    const double w = weights[i];
    if (w <= 0) continue;
    if (hides == 0.f) return true;
    sum += w / hides;
  }
  return sum >= 0.7;  // shapes add up: two half-revealing weights together may reveal
}

std::vector<char> RigRenderer::parts_to_draw(const Eigen::VectorXd& weights, const RenderPose& pose) const {
  // Pieces hidden at rest only when the weights may reveal them.
  const bool probed_range = (weights.size() == 0 || (weights.minCoeff() >= 0 && weights.maxCoeff() <= 1)) &&
                            std::abs(pose.yaw) <= 0.7 && std::abs(pose.pitch) <= 0.5;
  std::vector<char> draw(size_t(part_count()), 1);
  if (!hidden_.empty() && probed_range) {
    bool any_hidden = false;
    for (size_t h = 0; h < hidden_.size(); ++h) {
      if (hidden_[h].revealers.empty()) continue;
      draw[size_t(hidden_[h].part)] = needs_part(h, weights);
      any_hidden |= draw[size_t(hidden_[h].part)] != 0;
    }
    for (const HiddenPart& part : hidden_)  // never shown by a probe: drawn with the other hidden pieces
      if (part.revealers.empty()) draw[size_t(part.part)] = any_hidden;
  }
  return draw;
}

cv::Mat RigRenderer::render_cpu(const Eigen::VectorXd& weights, const RenderPose& pose) {
  auto start = Clock::now();
  if (dirty_ || last_weights_.size() != weights.size() || last_weights_ != weights) {
    blend(weights);
    last_weights_ = weights;
    dirty_ = false;
    timings_.blend_ms = ms_since(start);
  }
  start = Clock::now();
  const Eigen::Matrix4f mv = model_view_matrix(pose), projection = projection_matrix();
  soft_->begin(vertex_data_.data(), uvs_.empty() ? nullptr : uvs_.data(), static_cast<int>(weld_.size()),
               triangles_.data(), mv, projection);
  for_each_drawn_run(parts_to_draw(weights, pose), part_first_, [&](int first, int count) {
    soft_->draw(first, count);
    timings_.triangles_drawn += count;
  });
  SoftShading shading;
  shading.light = options_.light.normalized().cast<float>();
  shading.base_color = options_.base_color;
  shading.background = options_.background;
  cv::Mat image;
  soft_->finish(&image, shading);
  timings_.draw_ms = ms_since(start);

  start = Clock::now();
  const float radius = options_.outline_px * options_.height / 300.f;
  const cv::Rect box = screen_box(projection * mv, int(std::ceil(radius)) + 2);
  if (options_.outline && radius > 0 && box.area() > 0) {
    DepthEdgeParams params;
    params.near = near_;
    params.far = far_;
    params.threshold = 0.03f * head_height_;
    params.radius_px = radius;
    ink_depth_edges(image, soft_->depth(), box, params);
  }
  timings_.readback_ms = ms_since(start);
  return image;
}

cv::Mat RigRenderer::render(const Eigen::VectorXd& weights, const RenderPose& pose) {
  if (weights.size() != static_cast<Eigen::Index>(shapes_.size()))
    throw std::invalid_argument("rig '" + rig_name_ + "' has " + std::to_string(shapes_.size()) +
                                " expressions, got " + std::to_string(weights.size()) + " weights");
  if (!weights.allFinite()) throw std::invalid_argument("blendshape weights must be finite");
  if (!std::isfinite(pose.yaw) || !std::isfinite(pose.pitch) || !std::isfinite(pose.roll) ||
      !pose.translation.allFinite())
    throw std::invalid_argument("head pose must be finite");
  timings_ = {};
  if (soft_) {  // no GL at all per frame
    if (learn_pending_) learn_hidden_parts();
    return render_cpu(weights, pose);
  }
  context_.make_current();
  if (learn_pending_) learn_hidden_parts();

  auto start = Clock::now();
  if (dirty_ || last_weights_.size() != weights.size() || last_weights_ != weights) {
    blend(weights);
    glBindBuffer(GL_ARRAY_BUFFER, dynamic_vbo_);
    glBufferSubData(GL_ARRAY_BUFFER, 0, GLsizeiptr(vertex_data_.size() * sizeof(float)), vertex_data_.data());
    last_weights_ = weights;
    dirty_ = false;
    timings_.blend_ms = ms_since(start);
  }

  start = Clock::now();
  const Eigen::Matrix4f mv = model_view_matrix(pose), projection = projection_matrix();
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
  for_each_drawn_run(parts_to_draw(weights, pose), part_first_, [&](int first, int count) {
    glDrawElements(GL_TRIANGLES, 3 * count, GL_UNSIGNED_INT,
                   reinterpret_cast<void*>(3 * size_t(first) * sizeof(std::uint32_t)));
    timings_.triangles_drawn += count;
  });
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

cv::Mat RigRenderer::render(const Eigen::VectorXd& weights, const RenderPose& pose,
                            const RenderOverlay& overlay) {
  cv::Mat image = render(weights, pose);
  auto start = Clock::now();
  draw_camera_inset(image, overlay.camera, overlay.landmarks);
  draw_text_lines(image, overlay.text);
  timings_.overlay_ms = ms_since(start);
  return image;
}

}  // namespace toonface
