#pragma once
// The render side of `toonface replay`: a headless GL context, the avatar renderer, the optional
// side-by-side layout and the mp4 recorder, behind a small interface. It lives in its own file because
// render/rig_renderer.h and tracking/head_pose.h both define toonface::HeadPose (different types), so
// no translation unit can include both.
#include <avatar/rig.h>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <memory>
#include <string>
#include <vector>

namespace toonface::cli {

/// \brief The avatar's head pose: radians, R = Ry(yaw) Rx(pitch) Rz(roll) about the rig axes (the
/// convention both the solver and the renderer use), translation in units of the head height.
struct AvatarPose {
  double yaw = 0, pitch = 0, roll = 0;
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
};

/// \brief Renders the avatar offscreen and records the frames.
///
/// Represents: one headless GL context, one RigRenderer for \p avatar and, with a record path, one
/// Recorder at the source's fps. Requires: used from one thread. Ensures: the recording is finalized
/// by close() and by the destructor (also during unwinding), so it stays playable.
class ReplayOutput {
 public:
  /// \throw std::runtime_error if no headless GL context can be created, or "cannot record to ..." if
  /// \p record_path (when not empty) cannot be written; std::invalid_argument for a broken rig.
  ReplayOutput(const BlendshapeRig& avatar, const std::string& record_path, double fps, bool side_by_side,
               std::vector<std::string> text);
  ~ReplayOutput();
  ReplayOutput(const ReplayOutput&) = delete;
  ReplayOutput& operator=(const ReplayOutput&) = delete;

  /// \brief Renders the avatar for \p weights (one per avatar expression) at \p pose and, with
  /// side_by_side, composes it beside \p camera with \p landmarks (empty when the face is lost).
  /// \return the composed frame.
  const cv::Mat& render(const Eigen::VectorXd& weights, const AvatarPose& pose, const cv::Mat& camera,
                        const std::vector<cv::Point2f>& landmarks);
  /// \brief Appends the last rendered frame to the recording (nothing without a record path).
  /// \throw std::runtime_error when the recording stopped (disk full: the file is finalized).
  void encode();
  /// \brief Finalizes the recording. Idempotent, no throw.
  void close() noexcept;

  int frames_recorded() const;
  std::string codec() const;
  const std::string& gl_description() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace toonface::cli
