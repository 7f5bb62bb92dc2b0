#pragma once
// The render side of `toonface replay` and `toonface live`: the avatar renderer on a GL context, the
// optional side-by-side layout and the mp4 recorder.
#include <avatar/rig.h>
#include <render/gl_context.h>
#include <render/recorder.h>
#include <render/rig_renderer.h>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace toonface::cli {

/// \brief Renders the avatar and records the frames.
///
/// Represents: one RigRenderer for \p avatar on a GL context (its own headless one, or a given one
/// such as the live window) and, with a record path, one Recorder at the source's fps.
/// Requires: used from one thread; a given context outlives this. Ensures: the recording is
/// finalized by close(), stop_recording() and the destructor (also during unwinding), so it stays
/// playable.
class ReplayOutput {
 public:
  /// \brief Renders on an own headless (EGL) context.
  /// \throw std::runtime_error if no headless GL context can be created, or "cannot record to ..." if
  /// \p record_path (when not empty) cannot be written; std::invalid_argument for a broken rig.
  ReplayOutput(const BlendshapeRig& avatar, const std::string& record_path, double fps, bool side_by_side,
               std::vector<std::string> text);
  /// \brief Renders on \p context (e.g. a GlWindow). \throw as above (no context creation).
  ReplayOutput(GlContext& context, const BlendshapeRig& avatar, const std::string& record_path, double fps,
               bool side_by_side, std::vector<std::string> text);
  ReplayOutput(const ReplayOutput&) = delete;
  ReplayOutput& operator=(const ReplayOutput&) = delete;

  /// \brief Renders the avatar for \p weights (one per avatar expression) at \p pose and, with
  /// side_by_side, composes it beside \p camera with \p landmarks (empty when the face is lost).
  /// \return the composed frame (valid until the next call).
  const cv::Mat& render(const Eigen::VectorXd& weights, const RenderPose& pose, const cv::Mat& camera,
                        const std::vector<cv::Point2f>& landmarks);
  /// \brief Appends the last rendered frame to the recording (nothing when not recording).
  /// \throw std::runtime_error when the recording stopped (disk full: the file is finalized).
  void encode();
  /// \brief Finalizes the recording. Idempotent, no throw.
  void close() noexcept;

  /// \brief Starts recording to \p path (finalizing any current recording first).
  /// \throw std::runtime_error "cannot record to ..." if \p path cannot be written.
  void start_recording(const std::string& path);
  bool recording() const { return recorder_ && recorder_->is_open(); }

  /// \brief The overlay's text lines (drawn at the top left of the avatar).
  std::vector<std::string>& text() { return overlay_.text; }
  /// \brief The avatar of the last render() (before the side-by-side composition).
  const cv::Mat& avatar_image() const { return avatar_; }
  const RigRenderer& renderer() const { return renderer_; }

  int frames_recorded() const { return recorder_ ? recorder_->frames() : 0; }
  std::string codec() const { return recorder_ ? recorder_->codec() : std::string(); }
  const std::string& gl_description() const { return context_.description(); }

 private:
  std::unique_ptr<HeadlessGlContext> own_context_;  // null when rendering on a given context
  GlContext& context_;
  RigRenderer renderer_;
  std::optional<Recorder> recorder_;
  double fps_;
  bool side_by_side_;
  RenderOverlay overlay_;
  cv::Mat avatar_, frame_;
};

}  // namespace toonface::cli
