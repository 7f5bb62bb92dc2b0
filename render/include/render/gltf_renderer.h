#pragma once
/// \file gltf_renderer.h
/// \brief Draws a user's glTF / VRM avatar (skinned, several meshes and materials) frame after frame:
/// posed on the CPU by GltfPoser, framed on its head, textured plainly or with the toon look.

#include <avatar/gltf_pose.h>
#include <avatar/gltf_scene.h>
#include <avatar/vrm_expressions.h>
#include <render/gl_context.h>
#include <render/rig_renderer.h>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

namespace toonface {

class RenderBackEnd;
struct BackEndMesh;

/// \brief How much of the avatar the view shows: the head (a face cam), head and shoulders (a VTuber
/// view), or the whole avatar.
enum class Framing { head, bust, full };

/// \brief "head", "bust" or "full".
const char* to_string(Framing framing);
/// \brief The framing named \p name. \throw std::invalid_argument naming the accepted ones.
Framing parse_framing(const std::string& name);

/// \brief How GltfRenderer draws.
struct GltfRenderOptions {
  /// Size, background, field of view, back end, threads, light; outline and outline_px with toon only;
  /// margin frames the whole avatar (full); skip_hidden_parts and base_color are not used.
  RenderOptions render;
  Framing framing = Framing::bust;
  /// The toon ramp and ink outline of our own avatars; false: plain diffuse lighting of the textures.
  bool toon = false;
  /// Every material drawn unlit (its texture times its factor, no light): for comparing colours with
  /// another renderer's unlit view.
  bool unlit = false;
  double neck_share = 0.5;  ///< of the head rotation turned on the neck bone (GltfPoser), 0..1
  /// A T-pose's arms lowered this far below horizontal (GltfPoser); 0 keeps the file's pose.
  double arms_down_deg = 70;
};

/// \brief A pinhole camera in the avatar's world (glTF: metres, +Y up), as three.js's VIEW.json says.
struct GltfCamera {
  int width = 0, height = 0;
  double fov_y_deg = 25;
  Eigen::Vector3d eye = Eigen::Vector3d::Zero(), target = -Eigen::Vector3d::UnitZ(),
                  up = Eigen::Vector3d::UnitY();
  double near = 0.01, far = 100;
};

/// \brief Where the world point \p p lands in \p camera's image, in pixels (column, row; pixel (i, j)
/// covers [i, i+1) x [j, j+1)), as threejs-check.md's VIEW.json says. \pre p is in front of the camera.
Eigen::Vector2d project_to_image(const GltfCamera& camera, const Eigen::Vector3d& p);

/// \brief Draws one GltfScene for per-mesh morph weights and a head pose.
///
/// Represents: the scene's primitives as one back-end mesh (a piece per primitive, a material per glTF
/// material, the decoded textures), a GltfPoser and a fixed camera framed on the rest pose: in front of
/// the avatar (glTF avatars face +Z, VRM 0.x ones -Z), on its head bone's box (head: the head; bust: head and
/// shoulders) or on the whole avatar (full, and any framing of an avatar without a head bone). The head pose
/// turns the neck and head bones (GltfPoser); without a head bone it turns the whole avatar about the head's
/// centre. Its translation moves the avatar in head heights, as RenderPose says. Requires: \p scene and \p
/// context outlive the renderer; one thread. Ensures: render() returns a new CV_8UC3 image of the options'
/// size; same input, same pixels.
class GltfRenderer {
 public:
  /// \brief Decodes the textures (one that does not decode is drawn without, with a line in warnings())
  /// and uploads the mesh.
  /// \throw std::invalid_argument for options out of range; std::runtime_error if the GL driver fails.
  GltfRenderer(GlContext& context, const GltfScene& scene, const GltfRenderOptions& options = {});
  ~GltfRenderer();
  GltfRenderer(const GltfRenderer&) = delete;
  GltfRenderer& operator=(const GltfRenderer&) = delete;

  /// \brief Draws the avatar with \p mesh_weights (per mesh, per morph target; shorter vectors mean
  /// zeros) at \p pose, with the material UV transforms of \p expressions (VRM texture transform binds)
  /// or, without, the materials' own, and MToon's UV animation at the time set_time() gave.
  /// \throw std::invalid_argument for weights or a pose that are not finite.
  cv::Mat render(const std::vector<Eigen::VectorXd>& mesh_weights, const RenderPose& pose = {},
                 const VrmExpressionEffect* expressions = nullptr);
  /// \brief As render(), then draws \p overlay over it.
  cv::Mat render(const std::vector<Eigen::VectorXd>& mesh_weights, const RenderPose& pose,
                 const VrmExpressionEffect* expressions, const RenderOverlay& overlay);

  /// \brief The time of the next frames, in seconds (MToon UV animation). Starts at 0.
  void set_time(double seconds) { time_s_ = std::isfinite(seconds) ? seconds : 0.0; }

  /// \brief The camera of every frame (for drawing the same view elsewhere, e.g. three.js).
  const GltfCamera& camera() const { return camera_; }
  const GltfRenderOptions& options() const { return options_; }
  /// \brief What was drawn without (textures that did not decode), one line each.
  const std::vector<std::string>& warnings() const { return warnings_; }
  const RenderTimings& last_timings() const { return timings_; }
  int vertex_count() const;
  int triangle_count() const;

 private:
  void frame_camera();
  void update_uvs(const VrmExpressionEffect* expressions, bool all);
  Eigen::Matrix4f model_view_matrix(const RenderPose& pose) const;
  Eigen::Matrix3d world_rotation(const RenderPose& pose) const;

  const GltfScene& scene_;
  GltfRenderOptions options_;
  GltfPoser poser_;
  Eigen::Matrix3d facing_;  // world to the frame where the avatar faces +Z (VRM 0.x: a half turn)
  std::unique_ptr<BackEndMesh> mesh_;
  std::unique_ptr<RenderBackEnd> backend_;
  std::vector<int> first_vertex_;                      // per primitive, its first vertex in mesh_
  PointsF positions_, normals_;                        // this frame's, all primitives
  std::vector<float> uvs_;                             // the uvs last given to the back end
  std::vector<Eigen::Vector2d> uv_offset_, uv_scale_;  // per material, of uvs_
  GltfCamera camera_;
  Eigen::Matrix4f view_ = Eigen::Matrix4f::Identity(), projection_ = Eigen::Matrix4f::Identity();
  Eigen::Vector3f pivot_ = Eigen::Vector3f::Zero();  // the head's centre
  float head_height_ = 1;
  double time_s_ = 0;
  bool has_head_bone_ = false;
  float mtoon_ink_px_ = 0;  // the widest MToon outline (0: none) and its colour (BGR)
  cv::Vec3b mtoon_ink_bgr_{0, 0, 0};
  std::vector<std::string> warnings_;
  RenderTimings timings_;
};

}  // namespace toonface
