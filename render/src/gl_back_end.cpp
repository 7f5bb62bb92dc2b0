// The GL back end: static buffers (triangles, uvs), one dynamic buffer (positions block, then normals
// block) rewritten per blend, the toon program for frames and flat piece IDs for the probes, all drawn
// into an offscreen framebuffer and read back.
#include "gl_back_end.h"

#include "gl.h"
#include "toon_shaders.h"

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace toonface {

GlBackEnd::GlBackEnd(GlContext& context, const BackEndMesh& mesh, int width, int height)
    : context_(context), mesh_(mesh), width_(width), height_(height) {
  context_.make_current();
  try {
    toon_program_ = gl::make_program(glsl::kToonVertex, glsl::kToonFragment, "toon shader");
    id_program_ = gl::make_program(glsl::kToonVertex, glsl::kIdFragment, "piece ID shader");
    const size_t n = size_t(mesh.vertex_count);
    glGenVertexArrays(1, &vao_);
    glBindVertexArray(vao_);
    glGenBuffers(1, &vertex_vbo_);
    glBindBuffer(GL_ARRAY_BUFFER, vertex_vbo_);
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(6 * n * sizeof(float)), nullptr, GL_DYNAMIC_DRAW);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 3 * sizeof(float), nullptr);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 3 * sizeof(float),
                          reinterpret_cast<void*>(3 * n * sizeof(float)));
    glEnableVertexAttribArray(0);
    glEnableVertexAttribArray(1);
    if (!mesh.uvs.empty()) {
      glGenBuffers(1, &uv_vbo_);
      glBindBuffer(GL_ARRAY_BUFFER, uv_vbo_);
      glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(mesh.uvs.size() * sizeof(float)), mesh.uvs.data(),
                   GL_STATIC_DRAW);
      glVertexAttribPointer(2, 2, GL_FLOAT, GL_FALSE, 2 * sizeof(float), nullptr);
      glEnableVertexAttribArray(2);
    }
    // Triangles: non-negative ints, uploaded as GL_UNSIGNED_INT (the same 32 bits).
    glGenBuffers(1, &ebo_);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ebo_);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(mesh.triangles.size() * sizeof(std::uint32_t)),
                 mesh.triangles.data(), GL_STATIC_DRAW);
    glBindVertexArray(0);

    for (const Image& image : mesh.textures) {
      unsigned& texture = textures_.emplace_back(0);
      if (image.empty()) continue;
      glGenTextures(1, &texture);
      glBindTexture(GL_TEXTURE_2D, texture);
      glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
      glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, image.width, image.height, 0, GL_RGBA, GL_UNSIGNED_BYTE,
                   image.rgba.data());
      glGenerateMipmap(GL_TEXTURE_2D);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_NEAREST);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
    }
    create_framebuffer();
    gl::check_error("RigRenderer setup");
  } catch (...) {
    destroy();
    throw;
  }
}

GlBackEnd::~GlBackEnd() {
  try {
    context_.make_current();
    destroy();
  } catch (...) {
    // The context is gone: its objects went with it.
  }
}

void GlBackEnd::create_framebuffer() {
  glGenFramebuffers(1, &fbo_);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glGenRenderbuffers(1, &color_rb_);
  glBindRenderbuffer(GL_RENDERBUFFER, color_rb_);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width_, height_);
  glGenRenderbuffers(1, &depth_rb_);
  glBindRenderbuffer(GL_RENDERBUFFER, depth_rb_);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width_, height_);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color_rb_);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_rb_);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    throw std::runtime_error("RigRenderer: the offscreen framebuffer is incomplete (" +
                             std::to_string(width_) + "x" + std::to_string(height_) + ")");
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

void GlBackEnd::destroy() {
  glDeleteFramebuffers(1, &fbo_);
  glDeleteRenderbuffers(1, &color_rb_);
  glDeleteRenderbuffers(1, &depth_rb_);
  if (!textures_.empty()) glDeleteTextures(GLsizei(textures_.size()), textures_.data());
  textures_.clear();
  glDeleteBuffers(1, &ebo_);
  glDeleteBuffers(1, &uv_vbo_);
  glDeleteBuffers(1, &vertex_vbo_);
  glDeleteVertexArrays(1, &vao_);
  glDeleteProgram(toon_program_);
  glDeleteProgram(id_program_);
  fbo_ = color_rb_ = depth_rb_ = ebo_ = uv_vbo_ = vertex_vbo_ = vao_ = toon_program_ = 0;
  id_program_ = 0;
}

void GlBackEnd::set_vertices(const PointsF& positions, const PointsF& normals) {
  context_.make_current();
  positions_ = positions.data();
  const GLsizeiptr block = GLsizeiptr(3 * size_t(mesh_.vertex_count) * sizeof(float));
  glBindBuffer(GL_ARRAY_BUFFER, vertex_vbo_);
  glBufferSubData(GL_ARRAY_BUFFER, 0, block, positions.data());
  glBufferSubData(GL_ARRAY_BUFFER, block, block, normals.data());
}

void GlBackEnd::set_uvs(const std::vector<float>& uvs) {
  if (uvs.size() != 2 * size_t(mesh_.vertex_count) || uv_vbo_ == 0)
    throw std::invalid_argument("GlBackEnd: set_uvs needs 2 per vertex of a mesh with uvs");
  context_.make_current();
  glBindBuffer(GL_ARRAY_BUFFER, uv_vbo_);
  glBufferSubData(GL_ARRAY_BUFFER, 0, GLsizeiptr(uvs.size() * sizeof(float)), uvs.data());
}

void GlBackEnd::begin_pass(const cv::Vec4f& clear_rgba) const {
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glViewport(0, 0, width_, height_);
  glClearColor(clear_rgba[0], clear_rgba[1], clear_rgba[2], clear_rgba[3]);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glEnable(GL_CULL_FACE);  // back faces culled: half the triangles never rasterize
  glCullFace(GL_BACK);
  glFrontFace(GL_CW);  // counter-clockwise triangles appear clockwise after the y flip
  glBindVertexArray(vao_);
}

void GlBackEnd::end_pass() const {
  glBindVertexArray(0);
  glFrontFace(GL_CCW);
  glDisable(GL_CULL_FACE);
  glDisable(GL_DEPTH_TEST);
}

void GlBackEnd::use_material(int material, const ToonShading& shading) const {
  const BackEndMaterial& m = mesh_.materials[size_t(material)];
  const bool textured = m.texture >= 0 && size_t(m.texture) < textures_.size() &&
                        textures_[size_t(m.texture)] != 0 && uv_vbo_ != 0;
  glBindTexture(GL_TEXTURE_2D, textured ? textures_[size_t(m.texture)] : 0);
  glUniform1i(gl::uniform(toon_program_, "textured"), textured);
  glUniform4f(gl::uniform(toon_program_, "base_factor"), m.base_color[0], m.base_color[1], m.base_color[2],
              m.base_color[3]);
  glUniform3f(gl::uniform(toon_program_, "emissive"), m.emissive[0], m.emissive[1], m.emissive[2]);
  glUniform1i(gl::uniform(toon_program_, "unlit"), m.unlit);
  glUniform1i(gl::uniform(toon_program_, "masked"), m.alpha_mode == AlphaMode::mask && textured);
  glUniform1f(gl::uniform(toon_program_, "cutoff"), m.alpha_cutoff);
  glUniform1i(gl::uniform(toon_program_, "double_sided"), m.double_sided);
  glUniform1i(gl::uniform(toon_program_, "mtoon"), m.mtoon);
  glUniform3f(gl::uniform(toon_program_, "shade_color"), m.shade_color[0], m.shade_color[1],
              m.shade_color[2]);
  glUniform1f(gl::uniform(toon_program_, "shade_lo"), m.shade_lo);
  glUniform1f(gl::uniform(toon_program_, "shade_hi"), m.shade_hi);
  if (m.double_sided)
    glDisable(GL_CULL_FACE);
  else
    glEnable(GL_CULL_FACE);
}

void GlBackEnd::draw(const Eigen::Matrix4f& model_view, const Eigen::Matrix4f& projection,
                     const std::vector<TriangleRun>& runs, const ToonShading& shading) {
  context_.make_current();
  const cv::Vec3b& bg = shading.background;
  begin_pass({bg[2] / 255.f, bg[1] / 255.f, bg[0] / 255.f, 1.f});
  glActiveTexture(GL_TEXTURE0);
  glUseProgram(toon_program_);
  glUniformMatrix4fv(gl::uniform(toon_program_, "model_view"), 1, GL_FALSE, model_view.data());
  glUniformMatrix4fv(gl::uniform(toon_program_, "projection"), 1, GL_FALSE, projection.data());
  const float base_color[3] = {shading.base_color[0], shading.base_color[1], shading.base_color[2]};
  glUniform3fv(gl::uniform(toon_program_, "base_color"), 1, base_color);
  glUniform3f(gl::uniform(toon_program_, "light"), shading.light.x(), shading.light.y(), shading.light.z());
  glUniform1i(gl::uniform(toon_program_, "toon"), shading.toon);
  glUniform1f(gl::uniform(toon_program_, "ambient"), shading.ambient);
  auto draw_range = [](int first, int count) {
    glDrawElements(GL_TRIANGLES, 3 * count, GL_UNSIGNED_INT,
                   reinterpret_cast<void*>(3 * size_t(first) * sizeof(std::uint32_t)));
  };
  // Opaque and masked pieces in order, each run split where the material changes; blended ones after,
  // far pieces first (by their triangles' mean view depth), without depth writes.
  std::vector<std::pair<float, int>> blended;  // (view depth, piece)
  for (const TriangleRun& run : runs) {
    int k = int(std::upper_bound(mesh_.piece_first.begin(), mesh_.piece_first.end(), run.first) -
                mesh_.piece_first.begin()) -
            1;
    for (; k < mesh_.piece_count() && mesh_.piece_first[size_t(k)] < run.first + run.count; ++k) {
      const int first = std::max(run.first, mesh_.piece_first[size_t(k)]);
      const int last = std::min(run.first + run.count, mesh_.piece_first[size_t(k) + 1]);
      const int material = mesh_.material_of_piece(k);
      if (mesh_.materials[size_t(material)].alpha_mode == AlphaMode::blend) {
        blended.emplace_back(piece_depth(k, model_view), k);
        continue;
      }
      use_material(material, shading);
      draw_range(first, last - first);
    }
  }
  if (!blended.empty()) {
    std::sort(blended.begin(), blended.end());
    glEnable(GL_BLEND);
    glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    glDepthMask(GL_FALSE);
    for (const auto& [depth, k] : blended) {
      use_material(mesh_.material_of_piece(k), shading);
      draw_range(mesh_.piece_first[size_t(k)],
                 mesh_.piece_first[size_t(k) + 1] - mesh_.piece_first[size_t(k)]);
    }
    glDepthMask(GL_TRUE);
    glDisable(GL_BLEND);
  }
  end_pass();
}

float GlBackEnd::piece_depth(int piece, const Eigen::Matrix4f& model_view) const {
  // View z of the piece's first vertex as a cheap proxy (pieces are small cards: hair, lashes).
  const int v = mesh_.triangles(mesh_.piece_first[size_t(piece)], 0);
  const Eigen::Vector4f p(positions_[3 * size_t(v)], positions_[3 * size_t(v) + 1],
                          positions_[3 * size_t(v) + 2], 1.f);
  return (model_view * p).z();
}

cv::Mat GlBackEnd::read_color() {
  // A software driver (llvmpipe) finishes drawing here.
  context_.make_current();
  cv::Mat image(height_, width_, CV_8UC3);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo_);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, width_, height_, GL_BGR, GL_UNSIGNED_BYTE, image.data);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  gl::check_error("RigRenderer::render");
  return image;
}

const cv::Mat& GlBackEnd::read_depth(const cv::Rect& box) {
  context_.make_current();
  depth_.create(height_, width_, CV_32F);
  cv::Mat roi = depth_(box);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo_);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glPixelStorei(GL_PACK_ROW_LENGTH, width_);
  glReadPixels(box.x, box.y, box.width, box.height, GL_DEPTH_COMPONENT, GL_FLOAT, roi.data);
  glPixelStorei(GL_PACK_ROW_LENGTH, 0);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  gl::check_error("RigRenderer::render (depth)");
  return depth_;
}

std::vector<int> GlBackEnd::count_piece_pixels(const Eigen::Matrix4f& model_view,
                                               const Eigen::Matrix4f& projection) {
  context_.make_current();
  begin_pass({0, 0, 0, 0});
  glUseProgram(id_program_);
  glUniformMatrix4fv(gl::uniform(id_program_, "model_view"), 1, GL_FALSE, model_view.data());
  glUniformMatrix4fv(gl::uniform(id_program_, "projection"), 1, GL_FALSE, projection.data());
  const GLint id_color = gl::uniform(id_program_, "id_color");
  const int pieces = mesh_.piece_count();
  for (int k = 0; k < pieces; ++k) {
    const int id = k + 1;  // 0 = background
    glUniform4f(id_color, float(id & 255) / 255.f, float((id >> 8) & 255) / 255.f, float(id >> 16) / 255.f,
                1.f);
    const int first = mesh_.piece_first[size_t(k)], count = mesh_.piece_first[size_t(k) + 1] - first;
    glDrawElements(GL_TRIANGLES, 3 * count, GL_UNSIGNED_INT,
                   reinterpret_cast<void*>(3 * size_t(first) * sizeof(std::uint32_t)));
  }
  end_pass();
  cv::Mat ids(height_, width_, CV_8UC4);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, width_, height_, GL_RGBA, GL_UNSIGNED_BYTE, ids.data);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  gl::check_error("RigRenderer hidden-piece probe");
  std::vector<int> counts(size_t(pieces), 0);
  for (const cv::Vec4b *p = ids.ptr<cv::Vec4b>(), *end = p + ids.total(); p != end; ++p) {
    const int id = (*p)[0] | ((*p)[1] << 8) | ((*p)[2] << 16);
    if (id > 0 && id <= pieces) ++counts[size_t(id - 1)];
  }
  return counts;
}

}  // namespace toonface
