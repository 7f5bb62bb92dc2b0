// `toonface live`: the pipeline on a camera, live. A capture thread keeps the newest camera frame in a
// one-frame slot; the frame loop tracks, solves, renders the avatar beside the camera into a window (or
// headless), records when asked, and measures the latency from a frame's arrival to its rendered avatar.
//
// Keys: q / Esc quit, space pause, c recalibrate the neutral face, r start / stop recording, o overlay
// on / off, p / Tab the settings panel (Dear ImGui: weights filter, gain, the weights as bars).
#include "commands.h"
#include "common.h"
#include "pipeline_flags.h"
#include "sigint_guard.h"

#include <capture/capture_thread.h>
#include <pipeline/live_source.h>
#include <pipeline/live_weights.h>
#include <pipeline/window_sink.h>
#include <render/debug_panel.h>

#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>

namespace toonface::cli {

namespace fs = std::filesystem;

void add_live_command(CLI::App& app) {
  struct Args {
    std::string device, video, data, report, screenshot, camera_size = "640x480";
    bool headless = false, panel = false, every_frame = false;
    float gain = 1.0f;
    long max_frames = 0;
    PipelineFlags flags;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("live", "Drive the avatar from the camera, live (window or headless)");
  cmd->add_option("--device,--camera", args->device, "camera device, e.g. /dev/video0 (default: the first)");
  cmd->add_option("--camera-size", args->camera_size,
                  "the capture size asked of the camera, WIDTHxHEIGHT (default 640x480; the driver picks the "
                  "nearest it offers)");
  cmd->add_option("--video", args->video,
                  "play a video file at its own rate as if it were the camera (tests, latency measurements)");
  add_pipeline_flags(*cmd, args->flags, FlagSet::live);
  cmd->add_flag("--headless", args->headless, "no window: render offscreen (EGL) until Ctrl-C");
  cmd->add_option("--max-frames", args->max_frames, "stop after this many frames (0: no limit)");
  cmd->add_flag(
      "--every-frame", args->every_frame,
      "process every camera frame, late or not (default: the newest, older ones dropped and counted)");
  cmd->add_option("--data", args->data, "data folder (default: $TOONFACE_DATA or ../shared/data)");
  cmd->add_option("--report", args->report, "JSON report to write (fps, latency, CPU, stages)");
  cmd->add_flag("--panel", args->panel, "show the settings panel from the start (p / Tab toggles it)");
  cmd->add_option("--gain", args->gain, "global expression gain (the panel's slider)")
      ->check(CLI::Range(double(panel_limits::gain_lo), double(panel_limits::gain_hi)));
  cmd->add_option("--screenshot", args->screenshot, "PNG of the window (frame and panel) at the end")
      ->check([](const std::string& p) {
        return fs::path(p).extension() == ".png" ? std::string() : "the screenshot must be a .png";
      });
  cmd->callback([args] {
    FILE* out = stdout_taken(args->flags) ? stderr : stdout;  // raw video may take stdout
    if (!args->screenshot.empty() && args->headless)
      throw std::runtime_error("--screenshot needs the window (drop --headless)");
    std::string source_name;
    const auto [camera_w, camera_h] = parse_size(args->camera_size, 7680, 4320, "--camera-size");
    const std::unique_ptr<FrameSource> source = open_live_source(
        args->video, args->device, source_name, {{camera_w, camera_h}, input_fit(args->flags)});
    if (!args->headless && !std::getenv("DISPLAY"))
      throw std::runtime_error(
          "cannot open a window: no display (DISPLAY is not set); use --headless, or run under xvfb-run");
    const SourceInfo info = source->info();
    const double fps = info.fps > 0 ? info.fps : 30.0;
    CaptureThread capture(*source, args->every_frame ? SlotPolicy::every_frame : SlotPolicy::latest);

    const std::optional<std::string> data = find_data_dir(args->data);
    PipelineConfig config = pipeline_config(args->flags);
    config.puppeteer.detector_upsample = detector_upsample_for(info.size, info.native_size);
    config.render_always = true;  // the latency is measured to the rendered avatar
    const Avatar avatar = load_flagged_avatar(args->flags, data);
    std::unique_ptr<GlWindow> window;
    if (!args->headless) {
      const cv::Size composed = side_by_side_size(info.size, config.view.size);
      window = std::make_unique<GlWindow>(WindowOptions{composed.width * 3 / 2, composed.height * 3 / 2,
                                                        "toonface live: " + avatar.rig.name});
    }
    std::unique_ptr<DebugPanel> panel;
    if (window) {
      panel = std::make_unique<DebugPanel>(*window);
      panel->set_visible(args->panel);
    }
    PipelineRun run("live", config, avatar, {source_name, info.size, fps}, data, window.get());
    PanelSettings settings;
    settings.gain = args->gain;
    const std::vector<std::string> panel_names(arkit_names().begin(), arkit_names().end());
    std::vector<float> panel_values(panel_names.size(), 0.0f);
    std::vector<std::string> panel_status;
    WindowSink* shown = nullptr;
    if (window)
      shown = &run.loop().add_sink(std::make_unique<WindowSink>(
          *window, [&] { panel->draw(settings, panel_names, panel_values, panel_status); }));
    std::fprintf(out, "live: %s (%s, %.2f fps), %s, %s\n", source_name.c_str(), describe_size(info).c_str(),
                 fps, run.description().c_str(), window ? "window" : "headless");
    std::fflush(out);
    // Warm up: a GL driver compiles its shader variants on the first draws.
    for (int i = 0; i < 3; ++i)
      run.view().render(Eigen::VectorXd::Zero(avatar.expression_count()), ArkitWeights{}, RenderPose{},
                        cv::Mat(info.size, CV_8UC3, cv::Scalar::all(0)), {});

    bool quit = false, paused = false;
    const std::string record_base = args->flags.record.empty() ? "toonface-live.mp4" : args->flags.record;
    int take = args->flags.record.empty() ? 0 : 1;
    if (window)
      window->set_key_callback([&](int key, int) {
        if (key == keys::escape || key == 'Q') quit = true;
        if (key == keys::space) paused = !paused;
        if (key == 'C') {
          run.puppeteer()->recalibrate();
          std::fprintf(out, "live: recalibrating: keep a relaxed face for a moment\n");
        }
        if (key == 'R') {
          RecordingSink& rec = run.recording();
          if (rec.recording()) {
            rec.stop();
            std::fprintf(out, "live: recording stopped (%d frames)\n", rec.frames_recorded());
          } else {
            rec.start(take_path(record_base, ++take));
            std::fprintf(out, "live: recording %s\n", take_path(record_base, take).c_str());
          }
        }
        if (key == 'O') settings.overlay = !settings.overlay;
        if (key == 'P' || key == keys::tab) panel->toggle();
      });

    LiveWeights live_weights;
    SigintGuard sigint;
    FpsCounter fps_counter;
    LoopHooks& hooks = run.loop().hooks();
    hooks.keep_going = [&] {
      return !quit && !sigint.interrupted() &&
             (args->max_frames <= 0 || run.loop().result().frames < args->max_frames) &&
             (!window || window->poll());
    };
    hooks.idle = [&] {
      if (shown) shown->repaint();  // keep the window responsive between frames
    };
    hooks.skip = [&](const FeedFrame&) { return paused; };  // frames keep arriving: resuming shows the newest
    // The panel's filter and gain, on the ARKit weights before the avatar's drive table.
    hooks.adjust = [&](FaceFrame& face, double time_s) {
      face.arkit = live_weights.apply(face.arkit, time_s, settings);
      for (size_t k = 0; k < panel_values.size(); ++k) panel_values[k] = static_cast<float>(face.arkit[k]);
      run.view().set_landmarks_shown(settings.overlay);
    };
    hooks.after_frame = [&](const PipelineFrame& frame) {
      const auto& latency = run.loop().result().latency_ms;
      char line[96];
      std::snprintf(line, sizeof line, "fps %.1f  latency %.1f ms%s", fps_counter.tick(),
                    latency.empty() ? 0.0 : latency.back(), run.recording().recording() ? "  REC" : "");
      const std::string avatar_line = "avatar: " + avatar.rig.name;
      panel_status = {avatar_line, line, frame.face.tracked ? "face tracked" : "face lost"};
      run.view().text() =
          settings.overlay ? std::vector<std::string>{avatar_line, line} : std::vector<std::string>{};
    };
    CaptureFeed feed(capture, std::chrono::milliseconds(window ? 15 : 100));
    capture.start();  // after the setup: the first frames are not dropped while models load
    run.run(feed);
    if (!args->screenshot.empty()) {
      if (!shown || shown->shown().empty())
        throw std::runtime_error("no frame was shown: no screenshot written");
      shown->draw();
      shown->draw();  // ImGui lays a new window out over two frames
      const cv::Mat screen = window->read_back_buffer();
      window->swap_buffers();
      if (!cv::imwrite(args->screenshot, screen))
        throw std::runtime_error("cannot write the screenshot '" + args->screenshot + "'");
      std::fprintf(out, "live: screenshot %s (%dx%d)\n", args->screenshot.c_str(), screen.cols, screen.rows);
    }
    capture.stop();
    if (const std::string w = feed.end_warning(); !w.empty())
      std::fprintf(stderr, "live: warning: %s\n", w.c_str());

    nlohmann::json report = run.report();
    report["interrupted"] = sigint.interrupted();
    report["window"] = window != nullptr;
    report["panel"] = panel && panel->visible();
    if (!args->report.empty()) write_report(report, args->report);
    std::fprintf(out,
                 "live: %s; %ld dropped; latency (arrival -> rendered) median %.2f ms, p95 %.2f ms; CPU per "
                 "frame median %.2f ms, mean %.2f ms%s\n",
                 run.loop().summary().c_str(), report.value("frames_dropped", 0L),
                 report.value("latency_ms_median", 0.0), report.value("latency_ms_p95", 0.0),
                 report.value("cpu_ms_median", 0.0), report["cpu_ms_per_frame"].get<double>(),
                 run.outputs_line().c_str());
    run.throw_if_outputs_failed();
  });
}

}  // namespace toonface::cli
