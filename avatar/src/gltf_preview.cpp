#include <avatar/gltf_drive.h>
#include <avatar/gltf_images.h>
#include <avatar/gltf_pose.h>
#include <avatar/gltf_preview.h>

#include <Eigen/Geometry>

#include <limits>
#include <stdexcept>

namespace toonface {

Image preview_gltf(const GltfScene& scene, const std::vector<Points>& positions,
                   const std::vector<Image>& textures, const PreviewView& view,
                   const VrmExpressionEffect* expressions) {
  if (positions.size() != scene.primitives.size() || textures.size() != scene.images.size())
    throw std::invalid_argument(
        "preview_gltf: one position set per primitive and one texture per image needed");
  Image out;
  out.width = view.width, out.height = view.height;
  out.rgba.assign(std::size_t(view.width) * std::size_t(view.height) * 4, 255);
  std::vector<float> depth(std::size_t(view.width) * std::size_t(view.height),
                           -std::numeric_limits<float>::infinity());
  for (std::size_t k = 0; k < scene.primitives.size(); ++k) {
    const GltfPrimitive& p = scene.primitives[k];
    Mesh mesh;
    mesh.positions = positions[k];
    mesh.triangles = p.triangles;
    const GltfMaterial* m = p.material >= 0 ? &scene.materials[std::size_t(p.material)] : nullptr;
    const Image* texture = nullptr;
    if (m && m->base_color_image >= 0 && !textures[std::size_t(m->base_color_image)].empty() &&
        p.uvs.rows() > 0) {
      texture = &textures[std::size_t(m->base_color_image)];
      const std::size_t k_material = std::size_t(p.material);
      const Eigen::Vector2d offset = expressions ? expressions->uv_offset[k_material] : m->uv_offset;
      const Eigen::Vector2d scale = expressions ? expressions->uv_scale[k_material] : m->uv_scale;
      const Eigen::Rotation2Dd rotation(-m->uv_rotation);  // KHR_texture_transform rotates UVs clockwise
      mesh.uvs.resize(p.uvs.rows(), 2);
      for (Eigen::Index v = 0; v < p.uvs.rows(); ++v) {
        const Eigen::Vector2d uv = offset + rotation * scale.cwiseProduct(p.uvs.row(v).transpose());
        mesh.uvs.row(v) =
            Eigen::RowVector2d(uv.x(), 1.0 - uv.y());  // glTF's t runs down the image, preview's up
      }
    }
    const Eigen::Vector3d colour =
        m ? Eigen::Vector3d(255.0 * m->base_color.head<3>().cwiseMin(1.0).cwiseMax(0.0))
          : Eigen::Vector3d(200, 200, 205);
    const Preview shot = render_preview(mesh, view, texture, colour);
    for (std::size_t i = 0; i < depth.size(); ++i)
      if (shot.triangle[i] >= 0 && shot.depth[i] > depth[i]) {
        depth[i] = shot.depth[i];
        std::copy_n(&shot.image.rgba[4 * i], 4, &out.rgba[4 * i]);
      }
  }
  return out;
}

Image preview_gltf_faces(const GltfScene& scene, const std::vector<PreviewFace>& faces, int width, int height,
                         std::vector<std::string>* warnings) {
  return preview_gltf_faces(scene, map_tracker_outputs(scene), faces, width, height, warnings);
}

Image preview_gltf_faces(const GltfScene& scene, const GltfDriveMap& map,
                         const std::vector<PreviewFace>& faces, int width, int height,
                         std::vector<std::string>* warnings) {
  std::vector<Image> textures;
  for (const GltfImage& im : scene.images) {
    try {
      textures.push_back(decode_gltf_image(im));
    } catch (const std::runtime_error& e) {
      textures.emplace_back();
      if (warnings) warnings->push_back(std::string(e.what()) + ": drawn without it");
    }
  }
  // VRM 0.x avatars face -Z: seen from there (a half turn about Y), their pitch and roll mirrored.
  const bool turned = scene.vrm == "0.x";
  auto facing = [&](const Points& p) {
    Points q = p;
    if (turned) q.col(0) = -q.col(0), q.col(2) = -q.col(2);
    return q;
  };
  GltfPoser poser(scene);
  Eigen::AlignedBox3d box = poser.head_box();
  if (box.isEmpty())
    for (const Points& p : poser.positions())
      for (Eigen::Index v = 0; v < p.rows(); ++v) box.extend(p.row(v).transpose());
  BoundingBox framed;
  framed.min = box.min(), framed.max = box.max();
  if (turned) {
    framed.min.x() = -box.max().x(), framed.max.x() = -box.min().x();
    framed.min.z() = -box.max().z(), framed.max.z() = -box.min().z();
  }
  const PreviewView view = PreviewView::framing(framed, width, height);
  std::vector<Image> shots;
  for (const PreviewFace& f : faces) {
    const VrmExpressionEffect fx =
        evaluate_vrm_expressions(scene, vrm_expression_weights(scene, map, f.weights));
    const double sign = turned ? -1.0 : 1.0;
    poser.pose(morph_weights(scene, map, f.weights),
               gltf_head_rotation(f.yaw, sign * f.pitch, sign * f.roll));
    std::vector<Points> seen;
    for (const Points& p : poser.positions()) seen.push_back(facing(p));
    shots.push_back(preview_gltf(scene, seen, textures, view, &fx));
  }
  return hstack(shots);
}

}  // namespace toonface
