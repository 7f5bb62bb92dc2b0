// `toonface play TAKE.csv`: plays a recorded weights take (Live Link Face CSV, as `toonface replay
// --weights` or the Live Link Face app writes it) onto an avatar and records it: re-target a
// performance to another avatar without tracking it again.
#include "commands.h"
#include "common.h"
#include "pipeline.h"
#include "replay_output.h"
#include "sigint_guard.h"

#include <tracking/weights_csv.h>

#include <opencv2/core.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace toonface::cli {

void add_play_command(CLI::App& app) {
  struct Args {
    std::string take, avatar, record, data, report;
    double fps = 0;
    bool no_head = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "play", "Play a recorded weights take (Live Link Face CSV) onto an avatar, offscreen, into an mp4");
  cmd->add_option("take", args->take, "weights CSV (from `toonface replay --weights` or Live Link Face)")
      ->required();
  cmd->add_option("--avatar", args->avatar,
                  "as for replay: default, cartoon, human, ict, a jeeliz name or a folder");
  cmd->add_option("--record", args->record, "mp4 to write");
  cmd->add_option("--fps", args->fps, "frame rate (default: from the take's timecodes, else 30)")
      ->check(CLI::Range(1.0, 1000.0));
  cmd->add_flag("--no-head", args->no_head, "keep the head still (ignore HeadYaw/HeadPitch/HeadRoll)");
  cmd->add_option("--data", args->data, "data folder (default: $TOONFACE_DATA or ../shared/data)");
  cmd->add_option("--report", args->report, "JSON report to write");
  cmd->callback([args] {
    const auto start = std::chrono::steady_clock::now();
    const LiveLinkTake take = read_live_link_csv(args->take);
    const double fps = args->fps > 0 ? args->fps : (take.fps > 0 ? take.fps : 30.0);
    const Avatar avatar = load_avatar(args->avatar, find_data_dir(args->data));
    ReplayOutput output(avatar.rig, args->record, fps, /*side_by_side=*/false,
                        {"avatar: " + avatar.rig.name});
    std::printf("play: %s (%zu frames, %d ARKit columns%s, %.2f fps), avatar %s\n", args->take.c_str(),
                take.weights.size(), take.arkit_columns, take.has_head ? ", head" : "", fps,
                avatar.rig.name.c_str());
    if (!args->record.empty()) std::printf("play: recording %s\n", args->record.c_str());

    const cv::Mat no_camera;
    long frames = 0;
    ProgressBar progress("play", static_cast<long>(take.weights.size()));
    SigintGuard sigint;
    for (size_t f = 0; f < take.weights.size() && !sigint.interrupted(); ++f) {
      RenderPose pose;
      if (!args->no_head) {
        pose.yaw = take.head[f].x();
        pose.pitch = take.head[f].y();
        pose.roll = take.head[f].z();
      }
      output.render(drive_weights(avatar, take.weights[f]), pose, no_camera, {});
      output.encode();
      progress.update(++frames);
    }
    progress.finish();
    output.close();
    const bool interrupted = sigint.interrupted();
    if (!args->report.empty())
      write_report({{"take", args->take},
                    {"frames", frames},
                    {"frames_in_take", take.weights.size()},
                    {"arkit_columns", take.arkit_columns},
                    {"head", take.has_head && !args->no_head},
                    {"fps", fps},
                    {"avatar", avatar.rig.name},
                    {"frames_recorded", output.frames_recorded()},
                    {"codec", output.codec()},
                    {"interrupted", interrupted},
                    {"seconds_total", seconds_since(start)}},
                   args->report);
    std::printf("play: %ld frames%s%s%s\n", frames, interrupted ? " (interrupted)" : "",
                args->record.empty() ? "" : " -> ", args->record.c_str());
  });
}

}  // namespace toonface::cli
