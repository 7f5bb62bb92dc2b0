// The render side of `toonface replay` (see replay_output.h).
#include "replay_output.h"

#include <render/gl_context.h>
#include <render/overlay.h>
#include <render/recorder.h>
#include <render/rig_renderer.h>

#include <optional>

namespace toonface::cli {

struct ReplayOutput::Impl {
  HeadlessGlContext gl;
  RigRenderer renderer;
  std::optional<Recorder> recorder;
  bool side_by_side;
  RenderOverlay overlay;
  cv::Mat frame;

  Impl(const BlendshapeRig& avatar, const std::string& record_path, double fps, bool side,
       std::vector<std::string> text)
      : renderer(gl, avatar), side_by_side(side) {
    overlay.text = std::move(text);
    if (!record_path.empty()) recorder.emplace(record_path, fps);
  }
};

ReplayOutput::ReplayOutput(const BlendshapeRig& avatar, const std::string& record_path, double fps,
                           bool side_by_side, std::vector<std::string> text)
    : impl_(std::make_unique<Impl>(avatar, record_path, fps, side_by_side, std::move(text))) {}

ReplayOutput::~ReplayOutput() = default;

const cv::Mat& ReplayOutput::render(const Eigen::VectorXd& weights, const AvatarPose& pose,
                                    const cv::Mat& camera, const std::vector<cv::Point2f>& landmarks) {
  HeadPose p;
  p.yaw = pose.yaw;
  p.pitch = pose.pitch;
  p.roll = pose.roll;
  p.translation = pose.translation;
  cv::Mat avatar = impl_->renderer.render(weights, p, impl_->overlay);
  impl_->frame = impl_->side_by_side ? side_by_side(camera, landmarks, avatar) : avatar;
  return impl_->frame;
}

void ReplayOutput::encode() {
  if (impl_->recorder) impl_->recorder->write(impl_->frame);
}

void ReplayOutput::close() noexcept {
  if (impl_->recorder) impl_->recorder->close();
}

int ReplayOutput::frames_recorded() const { return impl_->recorder ? impl_->recorder->frames() : 0; }

std::string ReplayOutput::codec() const { return impl_->recorder ? impl_->recorder->codec() : std::string(); }

const std::string& ReplayOutput::gl_description() const { return impl_->gl.description(); }

}  // namespace toonface::cli
