#pragma once
// Private: RigRenderer's GL back end (RenderBackend::gl): the mesh in GL buffers, the toon and piece-ID
// programs of toon_shaders.h, an offscreen framebuffer read back with glReadPixels.
#include <render/gl_context.h>

#include "render_back_end.h"

#include <vector>

namespace toonface {

/// \brief RenderBackEnd on the GL driver of \p context.
///
/// Represents: the GL objects of one mesh and one output size (buffers, texture, programs, offscreen
/// colour and depth), owned until destruction. Each call makes \p context current first.
/// Requires: \p context and \p mesh outlive the back end.
class GlBackEnd final : public RenderBackEnd {
 public:
  /// \throw std::runtime_error if the driver fails (the message names the step).
  GlBackEnd(GlContext& context, const BackEndMesh& mesh, int width, int height);
  ~GlBackEnd() override;
  GlBackEnd(const GlBackEnd&) = delete;
  GlBackEnd& operator=(const GlBackEnd&) = delete;

  void set_vertices(const PointsF& positions, const PointsF& normals) override;
  void set_uvs(const std::vector<float>& uvs) override;
  void draw(const Eigen::Matrix4f& model_view, const Eigen::Matrix4f& projection,
            const std::vector<TriangleRun>& runs, const ToonShading& shading) override;
  cv::Mat read_color() override;
  const cv::Mat& read_depth(const cv::Rect& box) override;
  std::vector<int> count_piece_pixels(const Eigen::Matrix4f& model_view,
                                      const Eigen::Matrix4f& projection) override;

 private:
  void create_framebuffer();
  void destroy();
  void begin_pass(const cv::Vec4f& clear_rgba) const;
  void end_pass() const;
  void use_material(int material, const ToonShading& shading) const;
  float piece_depth(int piece, const Eigen::Matrix4f& model_view) const;

  GlContext& context_;
  const BackEndMesh& mesh_;
  int width_, height_;
  unsigned vao_ = 0, vertex_vbo_ = 0, uv_vbo_ = 0, ebo_ = 0;
  std::vector<unsigned> textures_;  // per mesh texture (0 for an empty one)
  unsigned toon_program_ = 0, id_program_ = 0;
  unsigned fbo_ = 0, color_rb_ = 0, depth_rb_ = 0;
  cv::Mat depth_;                     // read back inside the box asked for
  const float* positions_ = nullptr;  // the last set_vertices() (for sorting blended pieces)
};

}  // namespace toonface
