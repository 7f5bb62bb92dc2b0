#pragma once
// Private: RigRenderer's CPU back end (RenderBackend::cpu). It draws what the toon shader of
// toon_shaders.h draws, without GL: no driver vertex, setup and binning stages for many small triangles,
// and each visible pixel is shaded once whatever the overdraw. soft_rasterizer.cpp holds the vertex stage
// and the rasterization into depth and triangle IDs, soft_shading.cpp the shading pass (SSE2).
#include "render_back_end.h"

#include <avatar/rig.h>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <cstdint>
#include <utility>
#include <vector>

namespace toonface {

/// \brief A depth-buffered triangle rasterizer with a visibility buffer, then one shading pass over the
/// visible pixels (each pixel shaded once, whatever the overdraw), then the blended triangles.
///
/// Represents: the render target (depth, triangle per pixel) of one output size, and mip-mapped copies
/// of the mesh's textures. Follows GL's conventions as RigRenderer sets them: pixel centres at +0.5,
/// depth test LESS against a cleared 1.0, clockwise front faces (window coordinates) with back faces
/// culled unless the material is double-sided, near and far clipping, perspective-correct attributes,
/// LINEAR_MIPMAP_NEAREST sampling with REPEAT wrapping, fwidth as the forward differences to the next
/// pixel in x and y. Masked materials drop fragments below their cutoff before the depth write; blended
/// ones are drawn last, back to front (by triangle centre), over what is drawn, without depth writes.
/// Requires: as RenderBackEnd.
class SoftRasterizer final : public RenderBackEnd {
 public:
  /// \brief A target of width x height pixels for \p mesh, drawn in \p threads horizontal bands at once
  /// (the calling thread and threads - 1 workers per frame).
  /// \throw std::invalid_argument if a size is not positive or threads < 1.
  SoftRasterizer(const BackEndMesh& mesh, int width, int height, int threads = 1);

  void set_vertices(const PointsF& positions, const PointsF& normals) override;
  void set_uvs(const std::vector<float>& uvs) override;
  void draw(const Eigen::Matrix4f& model_view, const Eigen::Matrix4f& projection,
            const std::vector<TriangleRun>& runs, const ToonShading& shading) override;
  cv::Mat read_color() override;
  const cv::Mat& read_depth(const cv::Rect&) override { return depth_; }
  std::vector<int> count_piece_pixels(const Eigen::Matrix4f& model_view,
                                      const Eigen::Matrix4f& projection) override;

 private:
  struct Level {
    int width = 0, height = 0;
    std::vector<std::uint8_t> rgba;
    float scale_x = 1, scale_y = 1;  // texels of this level per texel of level 0
  };
  struct Clip {           // a vertex after the vertex stage
    float x, y, z, w;     // clip space
    float sx, sy, sz;     // window space (valid when w > 0 and inside the near plane)
    float nx, ny, nz;     // view-space normal
    float vx, vy, vz;     // view-space position
    float ndl, ndh, ndv;  // the lighting terms at the vertex: their slopes stand in for fwidth's
  };
  // 1 (the barycentric sum), normal, to-eye vector, the vertex terms, uv (texels).
  static constexpr int kAttributes = 12;
  struct Planes {  // per triangle: sum_i c_i attr_i = k + a px + b py (NDC)
    float k[kAttributes], a[kAttributes], b[kAttributes];
  };
  struct Band {  // rows [y0, y1), drawn by one thread
    int y0 = 0, y1 = 0;
    int min_x = 0, min_y = 0, max_x = -1, max_y = -1;  // drawn pixels' bounds
    std::vector<Planes> planes;                        // per triangle, set up lazily when shading
    std::vector<int> plane_frame;                      // the frame planes[t] was set up in
  };
  // The material's flags the rasterizer looks at per triangle.
  struct TriangleFlags {
    bool blend = false, mask = false, double_sided = false;
  };
  // Starts a frame: clears what the last one drew, transforms and lights the vertices of the runs'
  // pieces, queues the runs' triangles for finish().
  void begin(const Eigen::Matrix4f& model_view, const Eigen::Matrix4f& projection,
             const Eigen::Vector3f& light, const std::vector<TriangleRun>& runs);
  // Queues triangles [first, first + count) for finish().
  void queue(int first, int count);
  // Rasterizes the queued triangles and, when bgr is given, shades what is visible into it.
  void finish(cv::Mat* bgr, const ToonShading& shading);
  void raster_band(Band& band);
  // Rasterizes one triangle (window coordinates), calling fragment(px, z, depth_row, ids_row, id, py) for
  // each covered pixel; fragment returns whether it drew.
  template <typename Fragment>
  void raster_triangle(const float* x, const float* y, const float* z, int id, bool cull_back, Band& band,
                       Fragment fragment);
  template <typename Fragment>
  void draw_clipped(const Clip* in, int id, bool cull_back, Band& band, Fragment fragment);
  template <typename Fragment>
  void draw_triangle(int t, bool cull_back, Band& band, Fragment fragment);
  void blend_band(cv::Mat& bgr, const ToonShading& shading, Band& band);
  // soft_shading.cpp:
  void set_textures(const std::vector<Image>& textures);
  void set_texel_uvs(const std::vector<float>& uvs);
  static int mip_level(const std::vector<Level>& levels, float rho);
  static void sample(const std::vector<Level>& levels, float u, float v, float lod_rho, float rgba[4]);
  // sample() at four pixels (those set in valid) of the mip level for rho: RGB, four of each, in rgb.
  static void sample4(const std::vector<Level>& levels, const float* u, const float* v, float rho, int valid,
                      float* rgb);
  void setup_planes(int triangle, Band& band) const;
  // The material's texel (RGBA, 1 without a texture) at a pixel of triangle (planes set up): false when
  // degenerate.
  bool surface_texel(int triangle, const Planes& p, float ndc_x, float ndc_y, float rgba[4]) const;
  // A pixel of triangle shaded from scratch (the scalar path, blended triangles): false when degenerate.
  bool shade_pixel(int triangle, const Planes& p, int x, int y, const ToonShading& shading,
                   float rgba[4]) const;
  // The lit colour of the texel (or the untextured colour) by the material and shading mode (ramp values
  // as toon_shaders.h).
  void light(const BackEndMaterial& m, const ToonShading& shading, const float* texel, float ndl, float lit,
             float high, float spec, float rim, float rgb[3]) const;
  void shade_band(cv::Mat& bgr, const ToonShading& shading, Band& band) const;
  void shade_rows_sse(cv::Mat& bgr, const ToonShading& shading, Band& band) const;
  // Pixels [x0, x1) of row y, all of triangle, into the BGR row out.
  void shade_run_sse(std::uint8_t* out, int y, int x0, int x1, int triangle, const ToonShading& shading,
                     Band& band) const;

  const BackEndMesh& mesh_;
  int width_, height_;
  cv::Mat depth_;  // CV_32F
  cv::Mat ids_;    // CV_32S
  cv::Mat image_;  // the last draw's, handed out by read_color()
  std::vector<Band> bands_;
  std::vector<std::pair<int, int>> ranges_;  // queued (first, count)
  std::vector<Clip> clip_;
  const float* positions_ = nullptr;  // 3 per vertex, from set_vertices()
  const float* normals_ = nullptr;
  const float* uvs_ = nullptr;  // texel_uvs_, or null without uvs
  const int* triangles_ = nullptr;
  std::vector<int> triangle_piece_;  // for the probes, and the vertices to transform
  std::vector<int> piece_vertices_;  // piece k's are [piece_vertex_first_[k], piece_vertex_first_[k + 1])
  std::vector<int> piece_vertex_first_;
  std::vector<int> triangle_material_;  // per triangle, index in mesh_.materials
  std::vector<TriangleFlags> material_flags_;
  bool any_flags_ = false;                      // some material masks, blends or is double-sided
  std::vector<std::vector<Level>> textures_;    // mip chains, per mesh texture
  std::vector<int> vertex_texture_;             // per vertex, its material's texture or -1
  std::vector<float> texel_uvs_;                // uvs in texels of vertex_texture_'s level 0
  std::vector<std::pair<float, int>> blended_;  // this frame's blended triangles (depth, id), far first
  int frame_ = 0;
};

}  // namespace toonface
