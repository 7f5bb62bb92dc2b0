#pragma once
// Private: what RigRenderer asks of a rasterizer. Two implementations: GlBackEnd (gl_back_end.h, the GL
// driver) and SoftRasterizer (soft_rasterizer.h, on the CPU); RigRenderer owns one and does the rest
// (blending, framing, hidden pieces, ink, overlay) the same way for both.
#include <avatar/mesh.h>
#include <avatar/rig.h>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <vector>

namespace toonface {

/// \brief How a material's alpha is used (glTF's alphaMode).
enum class AlphaMode { opaque, mask, blend };

/// \brief How one group of triangles is coloured: albedo = base_color * its texture (or, without one,
/// ToonShading::base_color), lit by the shading mode unless unlit, plus emissive.
struct BackEndMaterial {
  cv::Vec4f base_color{1, 1, 1, 1};  ///< RGBA 0..1, in the texture's (sRGB) space
  int texture = -1;                  ///< index in BackEndMesh::textures, or -1
  AlphaMode alpha_mode = AlphaMode::opaque;
  float alpha_cutoff = 0.5f;  ///< mask: fragments with alpha below it are not drawn
  bool double_sided = false;  ///< back faces drawn too, with the normal flipped
  bool unlit = false;         ///< albedo as it is (KHR_materials_unlit)
  cv::Vec3f emissive{0, 0, 0};
  /// MToon (unless the shading is toon): mix(shade_color * texel, albedo, linearstep(shade_lo, shade_hi,
  /// n.l)).
  bool mtoon = false;
  cv::Vec3f shade_color{0, 0, 0};  ///< sRGB
  float shade_lo = -0.1f, shade_hi = 0.1f;
};

/// \brief The mesh as a back end draws it, fixed for the back end's life.
struct BackEndMesh {
  int vertex_count = 0;
  Triangles triangles;                     ///< counter-clockwise from outside, sorted by piece
  std::vector<int> piece_first;            ///< piece k is triangles [piece_first[k], piece_first[k + 1])
  std::vector<float> uvs;                  ///< 2 per vertex with t flipped (image rows top-down), or empty
  std::vector<Image> textures;             ///< RGBA; used only with uvs
  std::vector<BackEndMaterial> materials;  ///< at least one
  std::vector<int> piece_material;         ///< per piece, index in materials (empty: all material 0)
  int piece_count() const { return piece_first.empty() ? 0 : static_cast<int>(piece_first.size()) - 1; }
  int material_of_piece(int piece) const {
    return piece_material.empty() ? 0 : piece_material[size_t(piece)];
  }
  bool textured() const {
    if (uvs.empty()) return false;
    for (const BackEndMaterial& m : materials)
      if (m.texture >= 0 && m.texture < int(textures.size()) && !textures[size_t(m.texture)].empty())
        return true;
    return false;
  }
};

/// \brief Consecutive triangles drawn together: [first, first + count).
struct TriangleRun {
  int first = 0;
  int count = 0;
};

/// \brief The toon shader's inputs besides the geometry (the fragment shader's uniforms).
struct ToonShading {
  Eigen::Vector3f light{0, 0, 1};  ///< towards the key light, unit, view space
  cv::Vec3f base_color{1, 1, 1};   ///< RGB 0..1, when there is no texture
  cv::Vec3b background{0, 0, 0};   ///< BGR
  /// true: the toon ramp; false: plain diffuse, albedo * (ambient + (1 - ambient) * max(n.l, 0)).
  bool toon = true;
  float ambient = 0.55f;
};

/// \brief A rasterizer of one BackEndMesh into an offscreen target of one size.
///
/// Both implementations follow the same conventions (RigRenderer's projection flips y so rows come out
/// top-down): depth test LESS against a cleared 1.0, clockwise front faces in window coordinates with
/// back faces culled, perspective-correct attributes, the toon ramp of toon_shaders.h.
/// Requires: the mesh given at construction and the vertex arrays given to set_vertices() stay alive and
/// unchanged while they are in use (until the next set_vertices()); every call from one thread.
class RenderBackEnd {
 public:
  virtual ~RenderBackEnd() = default;

  /// \brief Takes the blended vertices for the next draws: model positions and unit normals, one row
  /// per mesh vertex.
  virtual void set_vertices(const PointsF& positions, const PointsF& normals) = 0;
  /// \brief Replaces the mesh's uvs (same layout) for the next draws, e.g. for animated UV transforms.
  virtual void set_uvs(const std::vector<float>& uvs) = 0;

  /// \brief Draws \p runs of the mesh's triangles, toon-shaded, over the background.
  /// \p model_view must be a rigid motion (normals use its rotation).
  virtual void draw(const Eigen::Matrix4f& model_view, const Eigen::Matrix4f& projection,
                    const std::vector<TriangleRun>& runs, const ToonShading& shading) = 0;
  /// \brief The last draw() as a new BGR image (CV_8UC3, width x height).
  virtual cv::Mat read_color() = 0;
  /// \brief The last draw()'s window depth (CV_32F, width x height, 0..1 with 1 = nothing drawn, rows
  /// as the image's), valid at least inside \p box.
  virtual const cv::Mat& read_depth(const cv::Rect& box) = 0;

  /// \brief Pixels of each piece in an unshaded draw of every triangle (the hidden-piece probes).
  virtual std::vector<int> count_piece_pixels(const Eigen::Matrix4f& model_view,
                                              const Eigen::Matrix4f& projection) = 0;
};

}  // namespace toonface
