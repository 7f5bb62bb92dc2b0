// `toonface replay VIDEO`: the puppeteering pipeline on a recorded video, offline and headless:
// decode -> track 68 landmarks -> solve weights + head pose on the solver's face rig -> map the weights
// to the avatar's shapes -> render -> (side by side with the camera) -> mp4 + weights CSV + report.
#include "commands.h"
#include "common.h"
#include "replay_output.h"

#include <avatar/arkit.h>
#include <avatar/builtin.h>
#include <avatar/rig.h>
#include <capture/recorded_source.h>
#include <tracking/expression_tracker.h>
#include <tracking/landmark_tracker.h>
#include <tracking/weights_csv.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace toonface::cli {
namespace {

namespace fs = std::filesystem;

// Set by the SIGINT handler; the replay loop polls it. A signal handler can only reach a static.
std::atomic<bool> g_interrupted{false};

extern "C" void on_sigint(int) { g_interrupted.store(true); }

/// Installs on_sigint for SIGINT while alive, restores the previous handler after.
class SigintGuard {
 public:
  SigintGuard() {
    g_interrupted.store(false);
    previous_ = std::signal(SIGINT, on_sigint);
  }
  ~SigintGuard() { std::signal(SIGINT, previous_); }
  SigintGuard(const SigintGuard&) = delete;
  SigintGuard& operator=(const SigintGuard&) = delete;

 private:
  void (*previous_)(int) = SIG_DFL;
};

double percentile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const double pos = q * static_cast<double>(values.size() - 1);
  const auto lo = static_cast<size_t>(pos);
  const size_t hi = std::min(lo + 1, values.size() - 1);
  return values[lo] + (pos - static_cast<double>(lo)) * (values[hi] - values[lo]);
}

double ms_since(std::chrono::steady_clock::time_point start) { return 1000.0 * seconds_since(start); }

/// The avatar and how the solver's weights drive it.
struct Avatar {
  BlendshapeRig rig;
  /// For each avatar expression, the (ARKit index, gain) pairs that drive it.
  std::vector<std::vector<std::pair<int, double>>> drives;
};

/// Drives each avatar shape by its ARKit counterpart (ICT or ARKit names, gain 1).
void drive_by_name(Avatar& avatar) {
  avatar.drives.assign(avatar.rig.expressions.size(), {});
  for (int i = 0; i < avatar.rig.expressions.size(); ++i) {
    const int k = arkit_index(arkit_from_ict(avatar.rig.expressions.names[i]));
    if (k >= 0) avatar.drives[i].push_back({k, 1.0});
  }
}

/// Drives a jeeliz set through the fixed ARKit-to-jeeliz map.
void drive_jeeliz(Avatar& avatar) {
  avatar.drives.assign(avatar.rig.expressions.size(), {});
  for (const ArkitDrive& d : jeeliz_from_arkit()) {
    const int i = avatar.rig.expressions.find(jeeliz_names().at(d.jeeliz_index));
    const int k = arkit_index(d.arkit_name);
    if (i >= 0 && k >= 0) avatar.drives[i].push_back({k, d.gain});
  }
}

Avatar load_avatar(const std::string& which, const std::optional<std::string>& data) {
  Avatar avatar;
  auto jeeliz = [&](const std::string& folder) {
    avatar.rig = load_jeeliz_set(folder);
    drive_jeeliz(avatar);
  };
  auto data_folder = [&](const std::string& sub) -> std::optional<std::string> {
    if (data && fs::is_directory(*data + sub)) return *data + sub;
    return std::nullopt;
  };
  if (which.empty() || which == "default") {
    if (auto boy = data_folder("/meshes/jeeliz/boy")) {
      jeeliz(*boy);
    } else {
      avatar.rig = builtin_cartoon_rig();
      drive_by_name(avatar);
    }
  } else if (which == "cartoon" || which == "builtin-cartoon") {
    avatar.rig = builtin_cartoon_rig();
    drive_by_name(avatar);
  } else if (which == "human" || which == "builtin-human") {
    avatar.rig = builtin_human_rig(0);
    drive_by_name(avatar);
  } else if (which == "ict") {
    auto ict = data_folder("/meshes/ict-facekit");
    if (!ict)
      throw std::runtime_error("--avatar ict needs <data>/meshes/ict-facekit (--data or $TOONFACE_DATA)");
    avatar.rig = load_ict_pack(*ict);
    drive_by_name(avatar);
  } else if (fs::is_regular_file(fs::path(which) / "base.obj")) {
    jeeliz(which);
  } else if (fs::is_regular_file(fs::path(which) / "head_skin.obj")) {
    avatar.rig = load_ict_pack(which);
    drive_by_name(avatar);
  } else if (auto named = data_folder("/meshes/jeeliz/" + which)) {
    jeeliz(*named);
  } else {
    throw std::invalid_argument("unknown avatar '" + which +
                                "': use default, cartoon, human, ict, a jeeliz name (boy, lapin, ...) "
                                "or a folder with base.obj or head_skin.obj");
  }
  return avatar;
}

/// The rig the solver fits: ICT-FaceKit if present, else the built-in human head.
BlendshapeRig load_face_rig(const std::optional<std::string>& data) {
  if (data && fs::is_directory(*data + "/meshes/ict-facekit"))
    return load_ict_pack(*data + "/meshes/ict-facekit");
  return builtin_human_rig(0);
}

nlohmann::json stage_json(const std::vector<double>& ms) {
  return {{"ms_median", percentile(ms, 0.5)}, {"ms_p95", percentile(ms, 0.95)}};
}

}  // namespace

void add_replay_command(CLI::App& app) {
  struct Args {
    std::string video, avatar, record, weights, tracker = "asm", data, report;
    bool side_by_side = false, headless = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("replay", "Drive the avatar from a recorded video (offline, headless)");
  cmd->add_option("video", args->video, "video file (or image folder / pattern)")->required();
  cmd->add_option(
      "--avatar", args->avatar,
      "default (jeeliz boy, else built-in cartoon), cartoon, human, ict, a jeeliz name or a folder");
  cmd->add_option("--record", args->record, "mp4 to write (rendered frames at the source's fps)");
  cmd->add_option("--weights", args->weights, "weights CSV to write (Live Link Face layout)");
  cmd->add_flag("--side-by-side", args->side_by_side,
                "record the camera frame (with landmarks) left of the avatar");
  cmd->add_flag("--headless", args->headless, "render offscreen (EGL); replay always does, no window yet");
  cmd->add_option("--tracker", args->tracker, "landmark tracker: asm or dlib")
      ->check(CLI::IsMember({"asm", "dlib"}));
  cmd->add_option("--data", args->data, "data folder (default: $TOONFACE_DATA or ../shared/data)");
  cmd->add_option("--report", args->report, "JSON report to write");
  cmd->callback([args] {
    const auto start = std::chrono::steady_clock::now();
    if (!fs::exists(args->video)) throw std::runtime_error("video '" + args->video + "' does not exist");
    std::unique_ptr<FrameSource> source = make_recorded_source(args->video);
    source->open();
    const SourceInfo info = source->info();
    const double fps = info.fps > 0 ? info.fps : 25.0;

    const std::optional<std::string> data = find_data_dir(args->data);
    Avatar avatar = load_avatar(args->avatar, data);
    // Outputs first: an unwritable path fails before the slow setup.
    std::optional<LiveLinkCsvWriter> csv;
    if (!args->weights.empty()) csv.emplace(args->weights, fps);
    ReplayOutput output(avatar.rig, args->record, fps, args->side_by_side, {"avatar: " + avatar.rig.name});
    const BlendshapeRig face_rig = load_face_rig(data);
    std::printf("replay: %s (%dx%d, %.2f fps), tracker %s, solver rig %s, avatar %s\n", info.name.c_str(),
                info.size.width, info.size.height, fps, args->tracker.c_str(), face_rig.name.c_str(),
                avatar.rig.name.c_str());

    LandmarkTracker tracker(make_landmark_fitter(args->tracker), make_face_detector("dlib"));
    ExpressionTrackerOptions options;
    options.solver.camera = Camera::webcam(info.size.width, info.size.height);
    options.ear_blink = true;  // the eye aspect ratio is the robust blink on real trackers (notes-weights.md)
    ExpressionTracker expressions(face_rig, options);
    const int n_solved = static_cast<int>(expressions.expression_names().size());

    if (!args->record.empty()) std::printf("replay: recording %s\n", args->record.c_str());

    std::vector<double> ms_decode, ms_track, ms_solve, ms_render, ms_encode;
    long frames = 0, tracked = 0;
    ProgressBar progress("replay", info.frame_count.value_or(0));
    SigintGuard sigint;
    const auto loop_start = std::chrono::steady_clock::now();
    double pitch_offset = 0.0;
    int pitch_samples = 0;
    Eigen::VectorXd avatar_weights(avatar.rig.expressions.size());
    while (!g_interrupted.load()) {
      auto t = std::chrono::steady_clock::now();
      std::optional<Frame> frame = source->next();
      if (!frame) break;
      ms_decode.push_back(ms_since(t));

      t = std::chrono::steady_clock::now();
      const TrackedFrame tf = tracker.track(frame->image);
      ms_track.push_back(ms_since(t));

      t = std::chrono::steady_clock::now();
      ExpressionFrame ef = tf.tracked ? expressions.update(tf.landmarks.cast<double>(), frame->timestamp_s)
                                      : expressions.update_lost(frame->timestamp_s);
      if (ef.weights.size() != n_solved) ef.weights = Eigen::VectorXd::Zero(n_solved);  // lost from the start
      const ArkitWeights arkit = expressions.arkit(ef);
      for (int i = 0; i < avatar_weights.size(); ++i) {
        double w = 0;
        for (const auto& [k, gain] : avatar.drives[i]) w += gain * arkit[k];
        avatar_weights[i] = std::clamp(w, 0.0, 1.0);
      }
      Eigen::Vector3d ypr = yaw_pitch_roll(ef.pose.rotation);
      // The solved pitch of a frontal face is biased (about -28 degrees on cap13 with ICT: the rig's
      // landmark vertices and the trackers' points differ in height): take the first tracked frames'
      // pitch as level, as the expression tracker takes them as the neutral expression.
      if (tf.tracked && pitch_samples < options.calibration_frames) {
        pitch_offset = (pitch_offset * pitch_samples + ypr.y()) / (pitch_samples + 1);
        ++pitch_samples;
      }
      ypr.y() -= pitch_offset;
      ms_solve.push_back(ms_since(t));
      tracked += tf.tracked;

      t = std::chrono::steady_clock::now();
      std::vector<cv::Point2f> points;
      if (tf.tracked)
        for (int k = 0; k < kNumLandmarks; ++k) points.emplace_back(tf.landmarks(k, 0), tf.landmarks(k, 1));
      output.render(avatar_weights, AvatarPose{ypr.x(), ypr.y(), ypr.z()}, frame->image, points);
      ms_render.push_back(ms_since(t));

      t = std::chrono::steady_clock::now();
      output.encode();
      if (csv) csv->write(frames, arkit, ypr.x(), ypr.y(), ypr.z());
      ms_encode.push_back(ms_since(t));

      ++frames;
      progress.update(frames);
    }
    const double loop_s = seconds_since(loop_start);
    progress.finish();
    output.close();
    const EndOfStream end = source->end();
    source->close();
    const bool interrupted = g_interrupted.load();
    if (frames == 0 && !interrupted)
      throw std::runtime_error("video '" + args->video + "' has no decodable frames");
    if (end.reason == StreamEnd::truncated)
      std::fprintf(stderr, "replay: warning: %s\n", end.message.c_str());

    const double pipeline_fps = loop_s > 0 ? frames / loop_s : 0.0;
    if (!args->report.empty()) {
      nlohmann::json report = {{"video", args->video},
                               {"frames", frames},
                               {"frames_tracked", tracked},
                               {"fps", pipeline_fps},
                               {"source_fps", fps},
                               {"interrupted", interrupted},
                               {"avatar", avatar.rig.name},
                               {"solver_rig", face_rig.name},
                               {"tracker", args->tracker},
                               {"frames_recorded", output.frames_recorded()},
                               {"codec", output.codec()},
                               {"stages",
                                {{"decode", stage_json(ms_decode)},
                                 {"track", stage_json(ms_track)},
                                 {"solve", stage_json(ms_solve)},
                                 {"render", stage_json(ms_render)},
                                 {"encode", stage_json(ms_encode)}}},
                               {"seconds_total", seconds_since(start)}};
      write_report(report, args->report);
    }
    std::printf(
        "replay: %ld frames%s, %ld tracked (%.1f%%), %.1f fps; ms median decode %.2f track %.2f solve %.2f "
        "render %.2f encode %.2f%s%s\n",
        frames, interrupted ? " (interrupted)" : "", tracked, frames ? 100.0 * tracked / frames : 0.0,
        pipeline_fps, percentile(ms_decode, 0.5), percentile(ms_track, 0.5), percentile(ms_solve, 0.5),
        percentile(ms_render, 0.5), percentile(ms_encode, 0.5), args->record.empty() ? "" : " -> ",
        args->record.c_str());
  });
}

}  // namespace toonface::cli
