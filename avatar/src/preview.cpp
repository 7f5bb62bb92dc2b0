#include <avatar/preview.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb_image_write.h>

namespace toonface {

PreviewView PreviewView::framing(const BoundingBox& box, int width, int height, double yaw_deg,
                                 double margin) {
  PreviewView v;
  v.center = box.center();
  v.width = width;
  v.height = height;
  v.yaw_deg = yaw_deg;
  const Eigen::Vector3d size = box.max - box.min;
  const double yaw = yaw_deg * M_PI / 180.0;
  const double visible_width = std::abs(std::cos(yaw)) * size.x() + std::abs(std::sin(yaw)) * size.z();
  const double aspect = static_cast<double>(width) / height;
  v.half_height = 0.5 * margin * std::max(size.y(), visible_width / aspect);
  return v;
}

Eigen::Vector3d PreviewView::project(const Eigen::Vector3d& p) const {
  const double yaw = yaw_deg * M_PI / 180.0;
  const Eigen::Vector3d q = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()) * (p - center);
  const double scale = 0.5 * height / half_height;  // pixels per world unit
  return {0.5 * width + q.x() * scale, 0.5 * height - q.y() * scale, q.z()};
}

Preview render_preview(const Mesh& mesh, const PreviewView& view, const Image* texture, Eigen::Vector3d color,
                       Eigen::Vector3d background, const std::vector<char>& visible) {
  // Cast against the mesh in view space so rays are axis-aligned (-z).
  Points P(mesh.positions.rows(), 3);
  for (Eigen::Index v = 0; v < P.rows(); ++v) P.row(v) = view.project(mesh.positions.row(v)).transpose();
  Triangles T = mesh.triangles;
  std::vector<int> tri_ids;
  if (!visible.empty()) {
    std::vector<Eigen::RowVector3i> rows;
    for (Eigen::Index t = 0; t < T.rows(); ++t)
      if (visible[t]) {
        rows.push_back(T.row(t));
        tri_ids.push_back(static_cast<int>(t));
      }
    T.resize(static_cast<Eigen::Index>(rows.size()), 3);
    for (size_t i = 0; i < rows.size(); ++i) T.row(static_cast<Eigen::Index>(i)) = rows[i];
  }
  const AabbTree tree(P, T);
  const double far_z = P.rows() ? P.col(2).maxCoeff() + 1.0 : 1.0;
  Preview out;
  out.image.width = view.width;
  out.image.height = view.height;
  out.image.rgba.assign(static_cast<size_t>(view.width) * view.height * 4, 255);
  out.triangle.assign(static_cast<size_t>(view.width) * view.height, -1);
  out.barycentric.assign(out.triangle.size(), Eigen::Vector3f::Zero());
  out.depth.assign(out.triangle.size(), -std::numeric_limits<float>::infinity());
  const bool textured = texture && !texture->empty() && mesh.has_uvs();
  for (int y = 0; y < view.height; ++y)
    for (int x = 0; x < view.width; ++x) {
      const size_t i = static_cast<size_t>(y) * view.width + x;
      SurfacePoint hit = tree.intersect({x + 0.5, y + 0.5, far_z}, {0, 0, -1});
      Eigen::Vector3d rgb = background;
      if (hit.found()) {
        const int t = tri_ids.empty() ? hit.triangle : tri_ids[hit.triangle];
        out.triangle[i] = t;
        out.barycentric[i] = hit.barycentric.cast<float>();
        out.depth[i] = static_cast<float>(hit.point.z());
        const Eigen::Vector3d a = P.row(mesh.triangles(t, 0)), b = P.row(mesh.triangles(t, 1)),
                              c = P.row(mesh.triangles(t, 2));
        // Pixel y grows downwards, so the view-space normal's sign flips: take |n_z|, two-sided.
        const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
        const double shade = 0.25 + 0.75 * std::abs(n.z());
        Eigen::Vector3d base = color;
        if (textured) {
          Eigen::Vector2d uv = Eigen::Vector2d::Zero();
          for (int k = 0; k < 3; ++k)
            uv += hit.barycentric[k] * Eigen::Vector2d(mesh.uvs.row(mesh.triangles(t, k)));
          const int tx = std::clamp(static_cast<int>(uv.x() * texture->width), 0, texture->width - 1);
          const int ty =
              std::clamp(static_cast<int>((1.0 - uv.y()) * texture->height), 0, texture->height - 1);
          const std::uint8_t* px = &texture->rgba[(static_cast<size_t>(ty) * texture->width + tx) * 4];
          base = Eigen::Vector3d(px[0], px[1], px[2]);
        }
        rgb = (shade * base).cwiseMin(255.0);
      }
      for (int k = 0; k < 3; ++k) out.image.rgba[i * 4 + k] = static_cast<std::uint8_t>(rgb[k]);
    }
  return out;
}

Image hstack(const std::vector<Image>& images, int gap) {
  if (images.empty()) return {};
  Image out;
  out.height = images[0].height;
  for (const Image& im : images) {
    if (im.height != out.height) throw std::invalid_argument("hstack: images differ in height");
    out.width += im.width;
  }
  out.width += gap * static_cast<int>(images.size() - 1);
  out.rgba.assign(static_cast<size_t>(out.width) * out.height * 4, 255);
  int x0 = 0;
  for (const Image& im : images) {
    for (int y = 0; y < im.height; ++y)
      std::copy_n(&im.rgba[static_cast<size_t>(y) * im.width * 4], static_cast<size_t>(im.width) * 4,
                  &out.rgba[(static_cast<size_t>(y) * out.width + x0) * 4]);
    x0 += im.width + gap;
  }
  return out;
}

void draw_dot(Image& image, double x, double y, double radius, Eigen::Vector3d color) {
  for (int py = static_cast<int>(y - radius); py <= static_cast<int>(y + radius) + 1; ++py)
    for (int px = static_cast<int>(x - radius); px <= static_cast<int>(x + radius) + 1; ++px) {
      if (px < 0 || py < 0 || px >= image.width || py >= image.height) continue;
      if ((px + 0.5 - x) * (px + 0.5 - x) + (py + 0.5 - y) * (py + 0.5 - y) > radius * radius) continue;
      for (int k = 0; k < 3; ++k)
        image.rgba[(static_cast<size_t>(py) * image.width + px) * 4 + k] =
            static_cast<std::uint8_t>(color[k]);
    }
}

void write_png(const Image& image, const std::string& path) {
  if (image.empty()) throw std::runtime_error("cannot write '" + path + "': empty image");
  if (!stbi_write_png(path.c_str(), image.width, image.height, 4, image.rgba.data(), image.width * 4))
    throw std::runtime_error("cannot write '" + path + "'");
}

}  // namespace toonface
