#pragma once
/// \file avatar_view.h
/// \brief The render stage: the avatar drawn for a frame's weights and pose, with text over it and,
/// optionally, beside the camera frame with its landmarks.
#include "pipeline/avatar_loading.h"

#include <render/gl_context.h>
#include <render/gltf_renderer.h>
#include <render/overlay.h>
#include <render/rig_renderer.h>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace toonface {

/// \brief How the avatar is shown.
struct ViewOptions {
  cv::Size size{400, 300};              ///< the avatar's image size
  bool side_by_side = false;            ///< the camera frame (with landmarks) left of the avatar
  std::vector<std::string> text;        ///< lines drawn at the top left of the avatar
  std::optional<cv::Vec3b> background;  ///< BGR; unset: the renderer's own
  Framing framing = Framing::bust;      ///< glTF / VRM avatars: how much of them is shown
  bool toon = false;                    ///< glTF / VRM avatars: the toon ramp and ink outline
};

/// \brief Renders one avatar, frame after frame.
///
/// Represents: a renderer for the avatar (RigRenderer for our rigs, GltfRenderer for a user's glTF / VRM
/// avatar) on a GL context (its own headless one, or a given one such as a window's) and the composition
/// of the shown frame. Requires: one thread; a given context and the avatar outlive it. Ensures: render()
/// returns a CV_8UC3 image of size() (the side-by-side size with a camera frame).
class AvatarView {
 public:
  /// \brief On an own context: none for the CPU back end (the default, default_render_backend()), else a
  /// headless EGL one. \throw std::runtime_error if that cannot be created; std::invalid_argument for a
  /// broken rig.
  AvatarView(const Avatar& avatar, const ViewOptions& options);
  /// \brief On \p context (e.g. a GlWindow). \throw std::invalid_argument for a broken rig.
  AvatarView(GlContext& context, const Avatar& avatar, const ViewOptions& options);
  ~AvatarView();

  /// \brief The avatar for \p weights (drive_weights() of \p arkit) at \p pose, beside \p camera (when side
  /// by side and not empty) with \p landmarks. \return the frame, valid until the next call.
  const cv::Mat& render(const Eigen::VectorXd& weights, const ArkitWeights& arkit, const RenderPose& pose,
                        const cv::Mat& camera, const std::vector<cv::Point2f>& landmarks);

  /// \brief The avatar alone, of the last render() (valid until the next call).
  const cv::Mat& avatar_image() const { return avatar_; }
  /// \brief The stream time of the next frames, in seconds (animated materials, e.g. MToon's UV scroll).
  void set_time(double seconds) {
    if (gltf_) gltf_->set_time(seconds);
  }
  /// \brief Whether the landmarks are drawn on the camera frame beside the avatar (default true).
  void set_landmarks_shown(bool shown) { landmarks_shown_ = shown; }
  /// \brief The text lines drawn over the avatar (change them between frames).
  std::vector<std::string>& text() { return overlay_.text; }
  /// \brief The shown frame's size for a camera of \p camera size.
  cv::Size frame_size(cv::Size camera) const;
  const RenderTimings& last_timings() const;
  const std::string& gl_description() const { return context_.description(); }
  /// \brief What the renderer drew without (a glTF avatar's textures that did not decode).
  std::vector<std::string> warnings() const;

 private:
  void make_renderer();

  std::unique_ptr<GlContext> own_context_;  // null on a given context
  GlContext& context_;
  ViewOptions options_;
  const Avatar& model_;
  std::unique_ptr<RigRenderer> rig_;  // one of the two
  std::unique_ptr<GltfRenderer> gltf_;
  bool uv_binds_ = false;  // some VRM expression moves a material's uvs
  RenderOverlay overlay_;
  cv::Mat avatar_, frame_;
  bool landmarks_shown_ = true;
};

}  // namespace toonface
