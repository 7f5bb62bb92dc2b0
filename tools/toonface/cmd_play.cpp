// `toonface play TAKE.csv`: plays a recorded weights take (Live Link Face CSV, as `toonface replay
// --weights` or the Live Link Face app writes it) onto an avatar and records it: re-target a performance
// to another avatar without tracking it again. `toonface play --vmc-listen PORT`: the avatar driven by
// another tracker's VMC stream (blend values by name, the head bone) into the same outputs.
#include "commands.h"
#include "common.h"
#include "pipeline_flags.h"
#include "sigint_guard.h"

#include <pipeline/feeds.h>
#include <pipeline/vmc_io.h>
#include <tracking/weights_csv.h>

#include <cstdio>
#include <memory>
#include <string>

namespace toonface::cli {

void add_play_command(CLI::App& app) {
  struct Args {
    std::string take, data, report, vmc_listen_host = "127.0.0.1";
    double fps = 0;
    bool no_head = false;
    int vmc_listen = -1;
    long max_frames = 0;
    PipelineFlags flags;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "play", "Play a recorded weights take (Live Link Face CSV) onto an avatar, offscreen, into an mp4");
  cmd->add_option("take", args->take, "weights CSV (from `toonface replay --weights` or Live Link Face)");
  cmd->add_option("--vmc-listen", args->vmc_listen,
                  "instead of a take: play the VMC stream received on this UDP port")
      ->check(CLI::Range(0, 65535));
  cmd->add_option(
      "--vmc-listen-host", args->vmc_listen_host,
      "the address to listen on (default 127.0.0.1; 0.0.0.0: every interface, e.g. a phone on the LAN)");
  cmd->add_option("--max-frames", args->max_frames,
                  "stop after this many frames (0: no limit; Ctrl-C stops)");
  add_pipeline_flags(*cmd, args->flags, FlagSet::play);
  cmd->add_option("--fps", args->fps, "frame rate (default: from the take's timecodes, else 30)")
      ->check(CLI::Range(1.0, 1000.0));
  cmd->add_flag("--no-head", args->no_head, "keep the head still (ignore HeadYaw/HeadPitch/HeadRoll)");
  cmd->add_option("--data", args->data, "data folder (default: $TOONFACE_DATA or ../shared/data)");
  cmd->add_option("--report", args->report, "JSON report to write");
  cmd->callback([args] {
    const auto start = std::chrono::steady_clock::now();
    const bool vmc = args->vmc_listen >= 0;
    if (vmc == !args->take.empty())
      throw std::invalid_argument("play needs a weights take (TAKE.csv) or --vmc-listen PORT, not both");
    const LiveLinkTake take = vmc ? LiveLinkTake{} : read_live_link_csv(args->take);
    const double fps = args->fps > 0 ? args->fps : (take.fps > 0 ? take.fps : 30.0);
    const Avatar avatar = load_flagged_avatar(args->flags, find_data_dir(args->data));
    PipelineConfig config = pipeline_config(args->flags);
    config.render_always = true;
    std::unique_ptr<FrameFeed> feed;
    if (vmc) {
      auto listen =
          std::make_unique<VmcFeed>(args->vmc_listen, args->vmc_listen_host, std::chrono::milliseconds(100));
      std::fprintf(stderr, "play: listening for VMC on %s:%d\n", args->vmc_listen_host.c_str(),
                   listen->port());
      feed = std::move(listen);
    } else {
      feed = std::make_unique<TakeFeed>(take, fps, !args->no_head);
    }
    const std::string name = vmc ? "vmc:" + std::to_string(args->vmc_listen) : args->take;
    PipelineRun run("play", config, avatar, {name, {}, fps, /*camera=*/false, /*live=*/vmc}, std::nullopt);
    FILE* out = stdout_taken(args->flags) ? stderr : stdout;
    std::fprintf(out, "play: %s (%zu frames, %d ARKit columns%s, %.2f fps), %s\n", name.c_str(),
                 take.weights.size(), take.arkit_columns, take.has_head ? ", head" : "", fps,
                 run.description().c_str());

    ProgressBar progress("play", static_cast<long>(take.weights.size()));
    SigintGuard sigint;
    run.loop().hooks().keep_going = [&] {
      return !sigint.interrupted() &&
             (args->max_frames <= 0 || run.loop().result().frames < args->max_frames);
    };
    run.loop().hooks().after_frame = [&](const PipelineFrame&) {
      progress.update(run.loop().result().frames);
    };
    const LoopResult& result = run.run(*feed);
    progress.finish();

    nlohmann::json report = run.report();
    report["take"] = name;
    report["frames_in_take"] = take.weights.size();
    report["arkit_columns"] = take.arkit_columns;
    report["head"] = take.has_head && !args->no_head;
    report["fps"] = fps;
    report["interrupted"] = sigint.interrupted();
    report["seconds_total"] = seconds_since(start);
    if (!args->report.empty()) write_report(report, args->report);
    std::fprintf(out, "play: %ld frames%s%s\n", result.frames, sigint.interrupted() ? " (interrupted)" : "",
                 run.outputs_line().c_str());
    run.throw_if_outputs_failed();
  });
}

}  // namespace toonface::cli
