// `toonface replay VIDEO`: the pipeline on a recorded video, offline: decode -> track -> solve -> drive the
// avatar -> render -> the outputs (mp4, weights CSV, window), then the report.
#include "blink_flags.h"
#include "commands.h"
#include "common.h"
#include "pipeline_flags.h"
#include "sigint_guard.h"

#include <capture/recorded_source.h>
#include <pipeline/avatar_loading.h>
#include <pipeline/frame_loop.h>
#include <pipeline/window_sink.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>

namespace toonface::cli {

void add_replay_command(CLI::App& app) {
  struct Args {
    std::string video, data, report;
    bool headless = false;
    PipelineFlags flags;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("replay", "Drive the avatar from a recorded video (offline, headless)");
  cmd->add_option("video", args->video, "video file (or image folder / pattern)")->required();
  add_pipeline_flags(*cmd, args->flags, FlagSet::replay);
  cmd->add_flag(
      "--headless", args->headless,
      "no window: render offscreen (EGL); without it a window shows the frames when a display exists");
  cmd->add_option("--data", args->data, "data folder (default: $TOONFACE_DATA or ../shared/data)");
  cmd->add_option("--report", args->report, "JSON report to write");
  cmd->callback([args] {
    FILE* out = stdout_taken(args->flags) ? stderr : stdout;  // raw video may take stdout
    const auto start = std::chrono::steady_clock::now();
    if (!std::filesystem::exists(args->video))
      throw std::runtime_error("video '" + args->video + "' does not exist");
    std::unique_ptr<FrameSource> source =
        make_recorded_source(args->video, Pacing::as_fast_as_possible, 25.0, input_fit(args->flags));
    source->open();
    const SourceInfo info = source->info();
    const double fps = info.fps > 0 ? info.fps : 25.0;

    const std::optional<std::string> data = find_data_dir(args->data);
    PipelineConfig config = pipeline_config(args->flags);
    config.puppeteer.detector_upsample = detector_upsample_for(info.size, info.native_size);
    config.render_always = true;  // replay is a preview: its speed figure includes the render
    const Avatar avatar = load_flagged_avatar(args->flags, data);
    // A window when asked for (no --headless) and a display exists; else offscreen only.
    std::unique_ptr<GlWindow> window;
    if (!args->headless && std::getenv("DISPLAY")) {
      try {
        const cv::Size shown =
            config.view.side_by_side ? side_by_side_size(info.size, config.view.size) : config.view.size;
        window = std::make_unique<GlWindow>(
            WindowOptions{shown.width, shown.height, "toonface replay: " + avatar.rig.name});
        window->set_key_callback([w = window.get()](int key, int) {
          if (key == keys::escape || key == 'Q') w->close();
        });
      } catch (const std::runtime_error& e) {
        std::fprintf(stderr, "replay: warning: %s; rendering offscreen\n", e.what());
      }
    }
    PipelineRun run("replay", config, avatar, {info.name, info.size, fps}, data, window.get());
    if (window) run.loop().add_sink(std::make_unique<WindowSink>(*window));
    std::fprintf(out, "replay: %s (%s, %.2f fps), %s, %s\n", info.name.c_str(), describe_size(info).c_str(),
                 fps, run.description().c_str(), window ? "window" : "offscreen");

    SourceFeed feed(*source);
    ProgressBar progress("replay", info.frame_count.value_or(0));
    SigintGuard sigint;
    run.loop().hooks().keep_going = [&] { return !sigint.interrupted() && (!window || window->poll()); };
    run.loop().hooks().after_frame = [&](const PipelineFrame&) {
      progress.update(run.loop().result().frames);
    };
    const LoopResult& result = run.run(feed);
    progress.finish();
    source->close();
    if (result.frames == 0 && !sigint.interrupted())
      throw std::runtime_error("video '" + args->video + "' has no decodable frames");
    if (const std::string w = feed.end_warning(); !w.empty())
      std::fprintf(stderr, "replay: warning: %s\n", w.c_str());

    // The speed figure: decode + track + solve + render per frame, encoding and display excluded.
    double pipeline_ms = 0;
    for (const char* stage : {"decode", "track", "solve", "render"})
      pipeline_ms += result.stages.total(stage);
    nlohmann::json report = run.report();
    report["video"] = args->video;
    report["input_size"] = {info.size.width, info.size.height};
    const cv::Size native = info.native_size.area() > 0 ? info.native_size : info.size;
    report["native_size"] = {native.width, native.height};
    report["fps_without_encode"] = pipeline_ms > 0 ? 1000.0 * double(result.frames) / pipeline_ms : 0.0;
    report["interrupted"] = sigint.interrupted();
    report["seconds_total"] = seconds_since(start);
    if (!args->report.empty()) write_report(report, args->report);
    std::fprintf(out, "replay: %s%s (%.1f without encoding)%s\n", run.loop().summary().c_str(),
                 sigint.interrupted() ? " (interrupted)" : "", report["fps_without_encode"].get<double>(),
                 run.outputs_line().c_str());
    run.throw_if_outputs_failed();
  });
}

}  // namespace toonface::cli
