#pragma once
// Private: RigRenderer's CPU rasterizer (see soft_rasterizer.cpp). It draws what the toon shader of
// rig_renderer.cpp draws, without GL: on this machine's llvmpipe most of a frame went into the GL
// driver's generic vertex, setup and binning stages for 12k small triangles.
#include <avatar/rig.h>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <cstdint>
#include <utility>
#include <vector>

namespace toonface {

/// \brief The toon shader's inputs (the uniforms of rig_renderer.cpp's fragment shader).
struct SoftShading {
  Eigen::Vector3f light{0, 0, 1};  ///< unit, view space
  cv::Vec3f base_color{1, 1, 1};   ///< RGB 0..1, when there is no texture
  cv::Vec3b background{0, 0, 0};   ///< BGR
};

/// \brief A depth-buffered triangle rasterizer with a visibility buffer, then one toon-shading pass
/// over the visible pixels (each pixel shaded once, whatever the overdraw).
///
/// Represents: the render target (depth, triangle per pixel) of one output size, and a mip-mapped copy
/// of the rig's texture. Follows GL's conventions as RigRenderer sets them: pixel centres at +0.5,
/// depth test LESS against a cleared 1.0, clockwise front faces (window coordinates) with back faces
/// culled, near and far clipping, perspective-correct attributes, LINEAR_MIPMAP_NEAREST sampling with
/// REPEAT wrapping, fwidth as the forward differences to the next pixel in x and y.
/// Requires: the arrays given to begin() stay alive and unchanged until finish() returns.
class SoftRasterizer {
 public:
  /// \brief A target of width x height pixels, drawn in \p threads horizontal bands at once (the
  /// calling thread and threads - 1 workers per frame).
  /// \throw std::invalid_argument if a size is not positive or threads < 1.
  SoftRasterizer(int width, int height, int threads = 1);

  /// \brief Uses \p texture (RGBA, row 0 at t = 0) with a box-filtered mip chain; empty: none.
  void set_texture(const Image& texture);
  bool textured() const { return !levels_.empty(); }

  /// \brief Starts a frame: clears depth and the visibility buffer and transforms the vertices.
  /// \p vertices: 6 floats per vertex (model position, model normal); \p uvs: 2 per vertex or null;
  /// \p triangles: 3 vertex indices each. \p model_view must be a rigid motion (normals use its rotation).
  void begin(const float* vertices, const float* uvs, int vertex_count, const std::uint32_t* triangles,
             const Eigen::Matrix4f& model_view, const Eigen::Matrix4f& projection);
  /// \brief Queues triangles [first, first + count) for finish().
  void draw(int first, int count);
  /// \brief Rasterizes the queued triangles into the depth and visibility buffers and, when \p bgr is
  /// given, writes the shaded image (BGR, CV_8UC3, width x height) of what is visible.
  void finish(cv::Mat* bgr, const SoftShading& shading = {});

  /// \brief Window depth per pixel (0..1, 1 = nothing drawn), CV_32F, rows top-down like the image.
  const cv::Mat& depth() const { return depth_; }
  /// \brief Visible triangle per pixel: its index in the triangle array + 1, 0 = background (CV_32S).
  const cv::Mat& ids() const { return ids_; }

 private:
  struct Level {
    int width = 0, height = 0;
    std::vector<std::uint8_t> rgba;
  };
  struct Clip {        // a vertex after the vertex stage
    float x, y, z, w;  // clip space
    float sx, sy, sz;  // window space (valid when w > 0 and inside the near plane)
    float nx, ny, nz;  // view-space normal
    float vx, vy, vz;  // view-space position
  };
  static constexpr int kAttributes = 9;  // 1 (the barycentric sum), normal, to-eye vector, uv
  struct Planes {                        // per triangle: sum_i c_i attr_i = k + a px + b py (NDC)
    float k[kAttributes], a[kAttributes], b[kAttributes];
  };
  struct Band {  // rows [y0, y1), drawn by one thread
    int y0 = 0, y1 = 0;
    int min_x = 0, min_y = 0, max_x = -1, max_y = -1;  // drawn pixels' bounds
    std::vector<Planes> planes;                        // per triangle, set up lazily when shading
    std::vector<int> plane_frame;                      // the frame planes[t] was set up in
    std::vector<float> batch;                          // one row's visible pixels, structure of arrays
    std::vector<int> xs;
  };
  void raster_band(Band& band);
  void raster_triangle(const float* x, const float* y, const float* z, int id, Band& band);
  void draw_clipped(const Clip* in, int id, Band& band);
  void sample(float u, float v, float lod_rho, float rgb[3]) const;
  void setup_planes(int triangle, Band& band) const;
  void shade_band(cv::Mat& bgr, const SoftShading& shading, Band& band) const;
  template <typename Combine>
  void shade_rows_sse(cv::Mat& bgr, const SoftShading& shading, const Combine& combine, Band& band) const;

  int width_, height_;
  cv::Mat depth_;  // CV_32F
  cv::Mat ids_;    // CV_32S
  std::vector<Band> bands_;
  std::vector<std::pair<int, int>> ranges_;  // queued (first, count)
  std::vector<Clip> clip_;
  const float* uvs_ = nullptr;
  const std::uint32_t* triangles_ = nullptr;
  std::vector<Level> levels_;
  int frame_ = 0;
};

}  // namespace toonface
