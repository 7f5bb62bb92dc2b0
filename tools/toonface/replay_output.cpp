// The render side of `toonface replay` and `toonface live` (see replay_output.h).
#include "replay_output.h"

#include <render/overlay.h>

namespace toonface::cli {

ReplayOutput::ReplayOutput(const BlendshapeRig& avatar, const std::string& record_path, double fps,
                           bool side_by_side, std::vector<std::string> text)
    : own_context_(std::make_unique<HeadlessGlContext>()),
      context_(*own_context_),
      renderer_(context_, avatar),
      fps_(fps),
      side_by_side_(side_by_side) {
  overlay_.text = std::move(text);
  if (!record_path.empty()) recorder_.emplace(record_path, fps);
}

ReplayOutput::ReplayOutput(GlContext& context, const BlendshapeRig& avatar, const std::string& record_path,
                           double fps, bool side_by_side, std::vector<std::string> text)
    : context_(context), renderer_(context_, avatar), fps_(fps), side_by_side_(side_by_side) {
  overlay_.text = std::move(text);
  if (!record_path.empty()) recorder_.emplace(record_path, fps);
}

const cv::Mat& ReplayOutput::render(const Eigen::VectorXd& weights, const RenderPose& pose,
                                    const cv::Mat& camera, const std::vector<cv::Point2f>& landmarks) {
  avatar_ = renderer_.render(weights, pose, overlay_);
  frame_ = side_by_side_ ? side_by_side(camera, landmarks, avatar_) : avatar_;
  return frame_;
}

void ReplayOutput::encode() {
  if (recording()) recorder_->write(frame_);
}

void ReplayOutput::close() noexcept {
  if (recorder_) recorder_->close();
}

void ReplayOutput::start_recording(const std::string& path) {
  close();
  recorder_.reset();
  recorder_.emplace(path, fps_);
}

}  // namespace toonface::cli
