#pragma once
/// \file preview.h
/// \brief A small ray-cast renderer for pictures of meshes (README figures, landmark annotation):
/// no GL needed, deterministic, with a per-pixel triangle buffer for picking.

#include <avatar/aabb_tree.h>
#include <avatar/mesh.h>
#include <avatar/rig.h>

#include <vector>

namespace toonface {

/// \brief An orthographic view: looking along -z (at the face, which looks along +z) after turning the
/// mesh by yaw about the y axis, centred on \p center, \p half_height world units from centre to top.
struct PreviewView {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double half_height = 1.0;
  double yaw_deg = 0.0;
  int width = 320;
  int height = 320;
  /// Fits the view to a bounding box (with a margin) keeping the image size.
  static PreviewView framing(const BoundingBox& box, int width, int height, double yaw_deg = 0.0,
                             double margin = 1.08);
  /// World position -> pixel (x right, y down); z is the depth towards the viewer.
  Eigen::Vector3d project(const Eigen::Vector3d& p) const;
};

/// \brief The rendered picture and, per pixel, the triangle seen there (-1 for background).
struct Preview {
  Image image;
  std::vector<int> triangle;
  std::vector<Eigen::Vector3f> barycentric;
  std::vector<float> depth;  ///< view-space z of the hit (larger = nearer), -inf for background
};

/// \brief Renders \p mesh with headlight Lambert shading, textured by \p texture where the mesh has UVs
/// (else \p color, RGB 0-255), on a \p background colour. Only triangles listed in \p visible (if
/// non-empty) can be hit, so annotation can ignore separate parts like the eyes.
Preview render_preview(const Mesh& mesh, const PreviewView& view, const Image* texture = nullptr,
                       Eigen::Vector3d color = {200, 200, 205}, Eigen::Vector3d background = {255, 255, 255},
                       const std::vector<char>& visible = {});

/// \brief Places images side by side (same height required), a few pixels apart.
Image hstack(const std::vector<Image>& images, int gap = 4);

/// \brief Draws a filled dot (for landmarks) into an image.
void draw_dot(Image& image, double x, double y, double radius, Eigen::Vector3d color);

/// \brief Writes a PNG. \throw std::runtime_error if it cannot be written.
void write_png(const Image& image, const std::string& path);

}  // namespace toonface
