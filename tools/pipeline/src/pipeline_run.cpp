// A configured run of the pipeline (see pipeline_run.h).
#include "pipeline/pipeline_run.h"

#include <capture/v4l2_device.h>

#include <cstdio>
#include <stdexcept>

namespace toonface {

PipelineRun::PipelineRun(std::string label, const PipelineConfig& config, const Avatar& avatar,
                         const StreamInfo& stream, const std::optional<std::string>& data, GlContext* context)
    : label_(std::move(label)), config_(config), stream_(stream), avatar_(avatar) {
  // Outputs first: an unwritable path fails before the slow setup.
  auto recording = std::make_unique<RecordingSink>(config.outputs.record, stream.fps);
  std::unique_ptr<WeightsCsvSink> weights;
  if (!config.outputs.weights.empty())
    weights = std::make_unique<WeightsCsvSink>(config.outputs.weights, stream.fps);
  std::unique_ptr<RawVideoSink> raw;
  if (!config.outputs.raw_video.empty()) {
    RawVideoOptions o = config.outputs.raw_video_options;
    o.path = config.outputs.raw_video;
    o.fps = stream.fps;
    raw = std::make_unique<RawVideoSink>(o);
  }
  std::unique_ptr<VmcSink> vmc;
  if (config.outputs.vmc) vmc = std::make_unique<VmcSink>(*config.outputs.vmc, config.outputs.vmc_names);
  std::unique_ptr<VirtualCameraSink> camera;
  if (!config.outputs.virtual_camera.empty()) {
    VirtualCameraOptions o = config.outputs.virtual_camera_options;
    o.path = config.outputs.virtual_camera;
    o.fps = stream.fps;
    o.pacing = stream.live ? PacingMode::drop : PacingMode::block;  // a replay plays at the clip's rate
    camera = std::make_unique<VirtualCameraSink>(make_system_v4l2_device(), o,
                                                 config.outputs.virtual_camera_shown_frame);
  }

  ViewOptions view = config.view;
  if (view.text.empty()) view.text = {"avatar: " + avatar.rig.name};
  view_ = context ? std::make_unique<AvatarView>(*context, avatar_, view)
                  : std::make_unique<AvatarView>(avatar_, view);
  for (const std::string& w : view_->warnings())
    std::fprintf(stderr, "%s: warning: %s\n", label_.c_str(), w.c_str());
  if (avatar.gltf && avatar.gltf_map.mode == GltfDriveMode::pose && avatar.gltf_map.user_map.empty())
    std::fprintf(stderr,
                 "%s: warning: %s has no ARKit blendshapes and no VRM expressions: only its head will move "
                 "(`toonface clone --source-rig ict --target %s -o DIR` gives it expressions)\n",
                 label_.c_str(), avatar.name().c_str(), avatar.gltf->path.c_str());
  if (stream.camera) {
    const BlendshapeRig face_rig = load_face_rig(data);
    face_rig_name_ = face_rig.name;
    puppeteer_ = std::make_unique<Puppeteer>(face_rig, stream.size, config.puppeteer);
  }
  loop_ = std::make_unique<FrameLoop>(label_, puppeteer_.get(), avatar_, view_.get());
  loop_->set_render_always(config.render_always);
  recording_ = &loop_->add_sink(std::move(recording));
  if (weights) loop_->add_sink(std::move(weights));
  if (vmc) loop_->add_sink(std::move(vmc));
  if (raw) loop_->add_sink(std::move(raw));
  if (camera) loop_->add_sink(std::move(camera));
}

nlohmann::json face_report_json(const TrackerOptions& options, const TrackerStats& stats) {
  return {{"face_choice", face_choice_name(options.face_choice)},
          {"face_switches", stats.face_switches},
          {"face_center_x_mean", stats.center_x_mean()},
          {"faces",
           {{"detections", stats.detections},
            {"faces_seen", stats.faces_seen},
            {"max_faces", stats.max_faces},
            {"kept_face", stats.kept_face},
            {"picked_by_rule", stats.picked_by_rule},
            {"waited", stats.waited},
            {"center_x_min", stats.center_x_min},
            {"center_x_max", stats.center_x_max}}}};
}

std::string PipelineRun::description() const {
  std::string s;
  if (puppeteer_) s = "tracker " + config_.puppeteer.tracker + ", solver rig " + face_rig_name_ + ", ";
  return s + "avatar " + avatar_.rig.name;
}

nlohmann::json PipelineRun::report() const {
  nlohmann::json r = loop_->report();
  r["source"] = stream_.name;
  r["source_fps"] = stream_.fps;
  r["avatar"] = avatar_.rig.name;
  // What draws: "none (CPU back end)", or the GL driver and device (Mesa llvmpipe, or a real GPU).
  if (view_) r["renderer_gl"] = view_->gl_description();
  if (puppeteer_) {
    r["solver_rig"] = face_rig_name_;
    r["tracker"] = config_.puppeteer.tracker;
    r.update(face_report_json(config_.puppeteer.tracking, puppeteer_->tracker().stats()));
  }
  r["frames_recorded"] = recording_->frames_recorded();
  r["codec"] = recording_->codec();
  return r;
}

std::string PipelineRun::outputs_line() const {
  std::string s;
  for (const std::string* path : {&config_.outputs.record, &config_.outputs.weights,
                                  &config_.outputs.raw_video, &config_.outputs.virtual_camera})
    if (!path->empty()) s += (s.empty() ? " -> " : ", ") + *path;
  if (config_.outputs.vmc)
    s += (s.empty() ? " -> vmc " : ", vmc ") + config_.outputs.vmc->host + ":" +
         std::to_string(config_.outputs.vmc->port);
  return s;
}

void PipelineRun::throw_if_outputs_failed() const {
  const auto& failures = loop_->result().failures;
  if (failures.empty()) return;
  std::string msg;
  for (const SinkFailure& f : failures)
    msg += (msg.empty() ? "" : "; ") + std::string("output '") + f.key + "' stopped at frame " +
           std::to_string(f.frame) + ": " + f.message;
  throw std::runtime_error(msg);
}

}  // namespace toonface
