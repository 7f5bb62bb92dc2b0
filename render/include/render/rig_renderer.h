#pragma once
/// \file rig_renderer.h
/// \brief Draws a blendshape rig as a cartoon: toon-ramp shading, an ink outline (screen-space depth edges),
/// its texture where it has one, posed by the solver's head pose, read back as a BGR image.

#include <avatar/rig.h>
#include <avatar/rig_blender.h>
#include <render/gl_context.h>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace toonface {

class HiddenParts;
class RenderBackEnd;
struct BackEndMesh;

/// \brief A rigid head pose, as the solver estimates it.
///
/// Rotations are right-handed about the rig's own axes (x to the character's left = the viewer's
/// right, y up, z out of the face towards the viewer), applied as R = Ry(yaw) * Rx(pitch) * Rz(roll)
/// about the head's centre: yaw > 0 turns the face to the viewer's right, pitch > 0 tilts it down,
/// roll > 0 tilts the top of the head to the viewer's left.
/// translation moves the head in camera space (x right, y up, z towards the viewer) in units of the
/// neutral head's height (bounding box), so the same pose suits every rig. Zero pose = framed, facing the
/// camera.
struct RenderPose {
  double yaw = 0;
  double pitch = 0;
  double roll = 0;
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
};

/// \brief R = Ry(yaw) * Rx(pitch) * Rz(roll) (see RenderPose).
Eigen::Matrix3d rotation_matrix(const RenderPose& pose);

/// \brief Which rasterizer draws the frames.
enum class RenderBackend {
  /// RigRenderer's own CPU rasterizer: the same picture as gl up to rasterization details (tested
  /// against it), each visible pixel shaded once (SSE2, four pixels at a time), no GL call at all.
  cpu,
  /// The GL context's driver (the toon shader in render/src/toon_shaders.h), read back with
  /// glReadPixels; the one that can use a real GPU.
  gl,
};

/// \brief The backend RenderOptions starts with: cpu, or what the environment variable
/// TOONFACE_RENDER_BACKEND says (cpu or gl; for A/B measurements of the commands).
/// \throw std::invalid_argument if TOONFACE_RENDER_BACKEND is set to something else.
RenderBackend default_render_backend();

/// \brief How RigRenderer draws.
struct RenderOptions {
  int width = 400;  ///< output image size in pixels
  int height = 300;
  cv::Vec3b background{238, 226, 214};  ///< BGR
  double field_of_view_deg = 25;        ///< vertical
  double margin = 1.08;                 ///< framing: the neutral head's box fills 1/margin of the view
  bool outline = true;
  /// Skip parts hidden inside the head (teeth, tongue, eye interiors) while no weight reveals them.
  /// Which parts each expression reveals is learnt at construction from ID renders (see
  /// RigRenderer); false draws every triangle (for comparisons).
  bool skip_hidden_parts = true;
  RenderBackend backend = default_render_backend();  ///< also draws the hidden-part probes
  /// cpu backend: threads drawing horizontal bands of the frame at once (the calling thread + workers
  /// started per frame, 1..64; the same pixels for any count). 1 (default): the calling thread only.
  int cpu_threads = 1;
  float outline_px = 2.0f;                      ///< ink line width at height 300 (scales with height)
  cv::Vec3f base_color{0.98f, 0.80f, 0.66f};    ///< RGB 0..1, for rigs without a texture
  Eigen::Vector3d light = {-0.45, 0.55, 0.70};  ///< direction towards the key light, camera space
};

/// \brief Extra things drawn over the avatar: a camera inset with the tracked landmarks, text lines.
struct RenderOverlay {
  cv::Mat camera;                      ///< BGR camera frame for the inset (bottom right); empty: none
  std::vector<cv::Point2f> landmarks;  ///< in camera-frame pixels (68 iBUG points are joined as contours)
  std::vector<std::string> text;       ///< lines at the top left, e.g. "fps 212  latency 4.1 ms"
};

/// \brief Milliseconds the last render() spent per step.
struct RenderTimings {
  double blend_ms = 0;      ///< CPU: blendshapes, normals, upload (0 when the weights did not change)
  double draw_ms = 0;       ///< gl: issuing the draws; cpu backend: rasterizing and shading
  double readback_ms = 0;   ///< gl: finishing the frame (a software GL draws here), copying it; + inking
  double overlay_ms = 0;    ///< CPU: inset and text
  int triangles_drawn = 0;  ///< triangles submitted (hidden parts skipped)
};

/// \brief Draws one BlendshapeRig, frame after frame, for weight vectors and head poses.
///
/// Represents: a RigBlender of the rig (sparse deltas, normals across UV seams) and one back end that
/// draws it (options.backend: the GL driver's buffers, texture, shaders and offscreen framebuffer, or
/// the CPU rasterizer, which makes no GL call at all), plus the rig's hidden pieces.
/// Hidden parts: the rig's connected pieces (welded across seams) that no neutral view shows (the boy's
/// teeth, gums, tongue) are drawn only when the weights may reveal them. At
/// construction ID renders of single expressions (weights 1/8 .. 1, five head poses) learn, per hidden
/// piece, each revealing expression's largest weight that still hides it (t); a piece is drawn when
/// sum(w / t) over its revealers reaches 0.7 (any w > 0 when t = 0), for weights outside [0, 1],
/// poses beyond the probed ones (|yaw| > 0.7, |pitch| > 0.5 rad), and always for pieces no probe ever
/// showed as long as another hidden piece is drawn.
/// Requires: \p context outlives the renderer; every call comes from the thread that uses the context.
/// Ensures: render() is deterministic (same input, same pixels) and returns a new CV_8UC3 image of
/// options.width x options.height; with all weights 0 it draws the rig's neutral.
class RigRenderer {
 public:
  /// \brief Uploads \p rig (it may be destroyed afterwards).
  /// \throw std::invalid_argument if the rig breaks its invariants (empty, delta counts, ...) or the
  /// options are out of range; std::runtime_error if the GL driver fails (message names the step).
  RigRenderer(GlContext& context, const BlendshapeRig& rig, const RenderOptions& options = {});
  ~RigRenderer();
  RigRenderer(const RigRenderer&) = delete;
  RigRenderer& operator=(const RigRenderer&) = delete;

  /// \brief Draws the rig for \p weights (one per rig expression, any real value) at \p pose.
  /// \throw std::invalid_argument if weights.size() != the rig's expression count or a weight is not finite.
  cv::Mat render(const Eigen::VectorXd& weights, const RenderPose& pose = {});
  /// \brief As render(weights, pose), then draws \p overlay over it.
  cv::Mat render(const Eigen::VectorXd& weights, const RenderPose& pose, const RenderOverlay& overlay);

  /// \brief Sets identity coefficients for rigs with identity modes (a morphable model such as ICT).
  /// \throw std::invalid_argument if more coefficients than the rig has modes, or not finite.
  void set_identity(const Eigen::VectorXd& identity);

  const RenderOptions& options() const { return options_; }
  const std::string& rig_name() const { return rig_name_; }
  int expression_count() const { return blender_.expression_count(); }
  /// \brief Connected pieces hidden at rest (drawn only when revealed), and all pieces.
  int hidden_part_count() const;
  int part_count() const;
  bool textured() const;
  RenderBackend backend() const { return options_.backend; }
  const RenderTimings& last_timings() const { return timings_; }

 private:
  void blend(const Eigen::VectorXd& weights);
  std::vector<int> probe(const Eigen::VectorXd& weights, const RenderPose& pose);
  void learn_hidden_parts();
  Eigen::Matrix4f model_view_matrix(const RenderPose& pose) const;
  Eigen::Matrix4f projection_matrix() const;

  RenderOptions options_;
  std::string rig_name_;
  RigBlender blender_;
  std::unique_ptr<BackEndMesh> mesh_;       // what the back end draws (triangles sorted by piece)
  std::unique_ptr<HiddenParts> hidden_;     // pieces drawn only when revealed
  std::unique_ptr<RenderBackEnd> backend_;  // gl or cpu
  Eigen::VectorXd last_weights_;
  bool learn_pending_ = true;
  bool dirty_ = true;                  // the back end's vertices are not last_weights_'s
  Eigen::Vector3f center_;             // the head's centre (neutral box), the rotation pivot
  Eigen::Vector3f box_min_, box_max_;  // box of the current positions (bounds the ink pass)
  float head_height_ = 1;
  float camera_distance_ = 1, near_ = 0.1f, far_ = 10;
  RenderTimings timings_;
};

}  // namespace toonface
