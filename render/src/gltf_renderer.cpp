// GltfRenderer: the scene flattened into one back-end mesh (a piece per primitive), posed per frame on
// the CPU (GltfPoser), framed once on the rest pose's head, drawn by either back end.
#include <render/gltf_renderer.h>
#include <render/overlay.h>

#include "frame_steps.h"
#include "render_back_end.h"

#include <avatar/gltf_images.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace toonface {

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// glTF's factors are linear; the back ends multiply them with sRGB texels (as three.js's output
// encoding gives for the factor alone).
float srgb(double linear) {
  const double c = std::clamp(linear, 0.0, 1.0);
  return float(c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055);
}

BackEndMaterial back_end_material(const GltfMaterial& m, const std::vector<int>& texture_of_image) {
  BackEndMaterial out;
  out.base_color = {srgb(m.base_color[0]), srgb(m.base_color[1]), srgb(m.base_color[2]),
                    float(std::clamp(m.base_color[3], 0.0, 1.0))};
  if (m.base_color_image >= 0) out.texture = texture_of_image[size_t(m.base_color_image)];
  out.alpha_mode = m.alpha_mode == GltfAlphaMode::mask    ? AlphaMode::mask
                   : m.alpha_mode == GltfAlphaMode::blend ? AlphaMode::blend
                                                          : AlphaMode::opaque;
  out.alpha_cutoff = float(m.alpha_cutoff);
  out.double_sided = m.double_sided;
  // MToon files carry KHR_materials_unlit as a fallback for viewers without MToon: MToon wins.
  out.unlit = m.unlit && !m.mtoon;
  out.mtoon = m.mtoon;
  if (m.mtoon) {
    const GltfMtoon& t = m.mtoon_shading;
    out.shade_color = {srgb(t.shade_color[0]), srgb(t.shade_color[1]), srgb(t.shade_color[2])};
    out.shade_lo = float(t.shade_lo);
    out.shade_hi = float(t.shade_hi);
  }
  out.emissive = {srgb(m.emissive[0]), srgb(m.emissive[1]), srgb(m.emissive[2])};
  return out;
}

}  // namespace

const char* to_string(Framing framing) {
  switch (framing) {
    case Framing::head:
      return "head";
    case Framing::bust:
      return "bust";
    case Framing::full:
      return "full";
  }
  return "?";
}

Framing parse_framing(const std::string& name) {
  for (Framing f : {Framing::head, Framing::bust, Framing::full})
    if (name == to_string(f)) return f;
  throw std::invalid_argument("unknown framing '" + name + "': use head, bust or full");
}

Eigen::Vector2d project_to_image(const GltfCamera& c, const Eigen::Vector3d& p) {
  const Eigen::Vector3d back = (c.eye - c.target).normalized(), right = c.up.cross(back).normalized();
  const Eigen::Vector3d up = back.cross(right), d = p - c.eye;
  const double depth = -d.dot(back);
  const double t = std::tan(c.fov_y_deg * M_PI / 360.0), aspect = double(c.width) / c.height;
  return {(d.dot(right) / depth / t / aspect + 1) * c.width / 2, (1 - d.dot(up) / depth / t) * c.height / 2};
}

GltfRenderer::GltfRenderer(GlContext& context, const GltfScene& scene, const GltfRenderOptions& options)
    : scene_(scene),
      options_(options),
      poser_(scene, options.neck_share, options.arms_down_deg),
      facing_(scene.vrm == "0.x" ? Eigen::Matrix3d(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()))
                                 : Eigen::Matrix3d::Identity()) {
  check_render_options(options.render);
  mesh_ = std::make_unique<BackEndMesh>();
  BackEndMesh& mesh = *mesh_;

  // Textures: one per image that decodes; the others are drawn without.
  std::vector<int> texture_of_image(scene.images.size(), -1);
  for (size_t i = 0; i < scene.images.size(); ++i) {
    try {
      mesh.textures.push_back(decode_gltf_image(scene.images[i]));
      texture_of_image[i] = int(mesh.textures.size()) - 1;
    } catch (const std::runtime_error& e) {
      warnings_.push_back(std::string(e.what()) + ": drawn without it");
    }
  }
  for (const GltfMaterial& m : scene.materials)
    mesh.materials.push_back(back_end_material(m, texture_of_image));
  const int default_material = int(mesh.materials.size());
  mesh.materials.push_back(back_end_material(GltfMaterial{}, texture_of_image));  // glTF's default
  if (options.unlit)
    for (BackEndMaterial& m : mesh.materials) m.unlit = true;

  // One piece per primitive, vertices and triangles concatenated.
  int vertices = 0, triangles = 0;
  for (const GltfPrimitive& p : scene.primitives) {
    first_vertex_.push_back(vertices);
    vertices += int(p.positions.rows());
    triangles += int(p.triangles.rows());
  }
  mesh.vertex_count = vertices;
  mesh.triangles.resize(triangles, 3);
  mesh.uvs.assign(2 * size_t(vertices), 0.f);
  int t = 0;
  for (size_t k = 0; k < scene.primitives.size(); ++k) {
    const GltfPrimitive& p = scene.primitives[k];
    mesh.piece_first.push_back(t);
    mesh.piece_material.push_back(p.material >= 0 ? p.material : default_material);
    mesh.triangles.middleRows(t, p.triangles.rows()) = p.triangles.array() + first_vertex_[k];
    t += int(p.triangles.rows());
    if (p.material >= 0 && scene.materials[size_t(p.material)].base_color_uv_set != 0)
      warnings_.push_back("material '" + scene.materials[size_t(p.material)].name + "' samples TEXCOORD_" +
                          std::to_string(scene.materials[size_t(p.material)].base_color_uv_set) +
                          ": drawn with TEXCOORD_0");
  }
  mesh.piece_first.push_back(t);
  positions_.resize(vertices, 3);
  normals_.resize(vertices, 3);
  uv_offset_.resize(scene.materials.size());
  uv_scale_.resize(scene.materials.size());
  update_uvs(nullptr, true);
  frame_camera();
  // MToon outlines: world widths in pixels at the head's distance, screen widths of the image's height.
  const double focal_px = 0.5 * camera_.height / std::tan(camera_.fov_y_deg * M_PI / 360.0);
  const double distance = (camera_.eye - camera_.target).norm();
  for (const GltfMaterial& m : scene.materials) {
    const GltfMtoon& mt = m.mtoon_shading;
    if (!m.mtoon || !(mt.outline_width > 0)) continue;
    const double px =
        mt.outline_screen ? mt.outline_width * camera_.height : mt.outline_width * focal_px / distance;
    if (float(px) <= mtoon_ink_px_) continue;
    mtoon_ink_px_ = float(std::clamp(px, 0.5, 6.0));
    for (int k = 0; k < 3; ++k)
      mtoon_ink_bgr_[2 - k] = std::uint8_t(255.f * srgb(mt.outline_color[k]) + 0.5f);
  }
  backend_ = make_back_end(context, mesh, options.render);
  backend_->set_uvs(mesh.uvs);
}

GltfRenderer::~GltfRenderer() = default;

int GltfRenderer::vertex_count() const { return mesh_->vertex_count; }
int GltfRenderer::triangle_count() const { return int(mesh_->triangles.rows()); }

void GltfRenderer::update_uvs(const VrmExpressionEffect* expressions, bool all) {
  // glTF's uv origin is the image's top-left, as the back ends expect. After the first call only the
  // primitives whose material's transform changed (or is animated) are rewritten.
  bool changed = false;
  for (size_t k = 0; k < scene_.primitives.size(); ++k) {
    const GltfPrimitive& p = scene_.primitives[k];
    if (p.uvs.rows() == 0) continue;
    Eigen::Vector2d offset(0, 0), scale(1, 1), scroll(0, 0);
    double rotation = 0, turn = 0;
    if (p.material >= 0) {
      const GltfMaterial& m = scene_.materials[size_t(p.material)];
      const bool bound = expressions && size_t(p.material) < expressions->uv_offset.size();
      offset = bound ? expressions->uv_offset[size_t(p.material)] : m.uv_offset;
      scale = bound ? expressions->uv_scale[size_t(p.material)] : m.uv_scale;
      rotation = m.uv_rotation;
      if (m.mtoon) {
        scroll = time_s_ * m.mtoon_shading.uv_scroll;
        turn =
            2 * M_PI * (time_s_ * m.mtoon_shading.uv_turns - std::floor(time_s_ * m.mtoon_shading.uv_turns));
      }
      const bool animated =
          m.mtoon && (m.mtoon_shading.uv_scroll != Eigen::Vector2d::Zero() || m.mtoon_shading.uv_turns != 0);
      if (!all && !animated && offset == uv_offset_[size_t(p.material)] &&
          scale == uv_scale_[size_t(p.material)])
        continue;
    } else if (!all) {
      continue;
    }
    const Eigen::Rotation2Dd r(-rotation);  // KHR_texture_transform rotates UVs clockwise
    // MToon: uv + scroll, turned about the centre (UniVRM's turn, mirrored into glTF's v-down frame).
    const Eigen::Rotation2Dd spin(-turn);
    const Eigen::Vector2d centre(0.5, 0.5);
    for (Eigen::Index v = 0; v < p.uvs.rows(); ++v) {
      const Eigen::Vector2d uv = offset + r * scale.cwiseProduct(p.uvs.row(v).transpose());
      const Eigen::Vector2d animated = spin * (uv + scroll - centre) + centre;
      mesh_->uvs[2 * size_t(first_vertex_[k] + v)] = float(animated.x());
      mesh_->uvs[2 * size_t(first_vertex_[k] + v) + 1] = float(animated.y());
    }
    changed = true;
  }
  for (size_t m = 0; m < scene_.materials.size(); ++m) {
    const bool bound = expressions && m < expressions->uv_offset.size();
    uv_offset_[m] = bound ? expressions->uv_offset[m] : scene_.materials[m].uv_offset;
    uv_scale_[m] = bound ? expressions->uv_scale[m] : scene_.materials[m].uv_scale;
  }
  if (changed && backend_) backend_->set_uvs(mesh_->uvs);
}

void GltfRenderer::frame_camera() {
  // The rest pose's box, and the head's (the head bone and what hangs below it), in the facing frame
  // (the avatar looking down +Z; VRM 0.x avatars look down -Z).
  Eigen::AlignedBox3d world_all;
  for (const Points& p : poser_.positions())
    for (Eigen::Index v = 0; v < p.rows(); ++v) world_all.extend(p.row(v).transpose());
  const Eigen::AlignedBox3d world_head = poser_.head_box();
  has_head_bone_ = !world_head.isEmpty();
  pivot_ = (has_head_bone_ ? world_head : world_all).center().cast<float>();
  auto facing_box = [&](const Eigen::AlignedBox3d& b) {
    Eigen::AlignedBox3d out;
    if (b.isEmpty()) return out;
    for (int c = 0; c < 8; ++c) out.extend(facing_ * b.corner(Eigen::AlignedBox3d::CornerType(c)));
    return out;
  };
  const Eigen::AlignedBox3d all = facing_box(world_all), head = facing_box(world_head);
  const Eigen::AlignedBox3d& pivot_box = has_head_bone_ ? head : all;
  head_height_ = float(std::max(pivot_box.sizes().y(), 1e-6));

  // The part to show: [bottom, top] in y, half its width, centred on the head in x and z.
  double top = all.max().y(), bottom = all.min().y(), half_w = 0.5 * all.sizes().x();
  Eigen::Vector3d center = all.center();
  if (has_head_bone_ && options_.framing != Framing::full) {
    // From the head bone's origin (the top of the neck) to the top of the head box: the skull, which
    // long hair does not lengthen as it does the box.
    const double neck_top = scene_.nodes[size_t(scene_.bones.head)].world(1, 3);
    const double skull = std::max(head.max().y() - neck_top, 0.25 * head.sizes().y());
    top = head.max().y() + 0.25 * skull;
    bottom = neck_top - (options_.framing == Framing::head ? 0.35 : 1.6) * skull;
    bottom = std::max(bottom, all.min().y());
    half_w = (options_.framing == Framing::head ? 0.55 : 1.1) * head.sizes().x();
    center = head.center();
  }
  const RenderOptions& r = options_.render;
  const double aspect = double(r.width) / r.height;
  const double tan_half = std::tan(r.field_of_view_deg * M_PI / 360.0);
  // The whole avatar gets RenderOptions' margin; head and bust have theirs above.
  const bool whole = !(has_head_bone_ && options_.framing != Framing::full);
  const double half_h = 0.5 * (top - bottom) * (whole ? r.margin : 1.0);
  half_w *= whole ? r.margin : 1.0;
  const double front = all.max().z();
  const Eigen::Vector3d target(center.x(), 0.5 * (top + bottom), center.z());
  const double distance = std::max(half_h / tan_half, half_w / (tan_half * aspect)) + (front - center.z());
  camera_.width = r.width;
  camera_.height = r.height;
  camera_.fov_y_deg = r.field_of_view_deg;
  camera_.target = facing_.transpose() * target;
  camera_.eye = facing_.transpose() * (target + Eigen::Vector3d(0, 0, distance));
  camera_.up = Eigen::Vector3d::UnitY();
  // The avatar's front is distance - (front - centre) away: a quarter of that leaves room for a turned head.
  camera_.near = std::max(0.25 * (distance - (front - center.z())), 1e-4);
  camera_.far = distance + 1.5 * all.sizes().norm();
  // Looking from eye at target (three.js's lookAt, as VIEW.json says).
  const Eigen::Vector3d back = (camera_.eye - camera_.target).normalized();
  const Eigen::Vector3d right = camera_.up.cross(back).normalized(), up = back.cross(right);
  Eigen::Matrix3d rotation;
  rotation << right.transpose(), up.transpose(), back.transpose();
  view_ = Eigen::Matrix4f::Identity();
  view_.topLeftCorner<3, 3>() = rotation.cast<float>();
  view_.topRightCorner<3, 1>() = -(rotation * camera_.eye).cast<float>();
  projection_ = flipped_perspective(r.field_of_view_deg, aspect, camera_.near, camera_.far);
}

Eigen::Matrix3d GltfRenderer::world_rotation(const RenderPose& pose) const {
  // The pose is the avatar's own (yaw to the viewer's right, ...): in the world of a VRM 0.x avatar,
  // which faces -Z, pitch and roll turn the other way.
  return facing_.transpose() * gltf_head_rotation(pose.yaw, pose.pitch, pose.roll) * facing_;
}

Eigen::Matrix4f GltfRenderer::model_view_matrix(const RenderPose& pose) const {
  // The pose's translation moves the avatar in camera space, in head heights; without a head bone the
  // whole avatar turns about the head's centre.
  Eigen::Affine3f m(view_);
  m.pretranslate((pose.translation * head_height_).cast<float>());
  if (!has_head_bone_) {
    m.translate(pivot_);
    m.rotate(world_rotation(pose).cast<float>());
    m.translate(-pivot_);
  }
  return m.matrix();
}

cv::Mat GltfRenderer::render(const std::vector<Eigen::VectorXd>& mesh_weights, const RenderPose& pose,
                             const VrmExpressionEffect* expressions) {
  for (const Eigen::VectorXd& w : mesh_weights)
    if (!w.allFinite()) throw std::invalid_argument("morph weights must be finite");
  if (!std::isfinite(pose.yaw) || !std::isfinite(pose.pitch) || !std::isfinite(pose.roll) ||
      !pose.translation.allFinite())
    throw std::invalid_argument("head pose must be finite");
  timings_ = {};
  auto start = Clock::now();
  const Eigen::Matrix3d head = has_head_bone_ ? world_rotation(pose) : Eigen::Matrix3d::Identity();
  poser_.pose(mesh_weights, head);
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(INFINITY), hi = Eigen::Vector3f::Constant(-INFINITY);
  for (size_t k = 0; k < scene_.primitives.size(); ++k) {
    const Points& p = poser_.positions()[k];
    const Points& n = poser_.normals()[k];
    const int first = first_vertex_[k];
    for (Eigen::Index v = 0; v < p.rows(); ++v) {
      const Eigen::Vector3f x = p.row(v).transpose().cast<float>();
      positions_.row(first + v) = x.transpose();
      normals_.row(first + v) = n.row(v).cast<float>();
      lo = lo.cwiseMin(x), hi = hi.cwiseMax(x);
    }
  }
  backend_->set_vertices(positions_, normals_);
  update_uvs(expressions, false);
  timings_.blend_ms = ms_since(start);

  start = Clock::now();
  const Eigen::Matrix4f mv = model_view_matrix(pose);
  ToonShading shading;
  shading.light = options_.render.light.normalized().cast<float>();
  shading.base_color = {1, 1, 1};
  shading.background = options_.render.background;
  shading.toon = options_.toon;
  backend_->draw(mv, projection_, {{0, triangle_count()}}, shading);
  timings_.triangles_drawn = triangle_count();
  timings_.draw_ms = ms_since(start);

  start = Clock::now();
  cv::Mat image = backend_->read_color();
  // Our ink with --toon; else the widest MToon outline, approximated by the same depth-edge ink.
  InkStyle ink = default_ink(options_.render);
  if (!options_.toon) ink.radius_px = mtoon_ink_px_, ink.bgr = mtoon_ink_bgr_;
  if (ink.radius_px > 0 && options_.render.outline)
    ink_outline(image, *backend_, ink, projection_ * mv, lo, hi, float(camera_.near), float(camera_.far),
                0.03f * head_height_);
  timings_.readback_ms = ms_since(start);
  return image;
}

cv::Mat GltfRenderer::render(const std::vector<Eigen::VectorXd>& mesh_weights, const RenderPose& pose,
                             const VrmExpressionEffect* expressions, const RenderOverlay& overlay) {
  cv::Mat image = render(mesh_weights, pose, expressions);
  timings_.overlay_ms = draw_overlay(image, overlay);
  return image;
}

}  // namespace toonface
