// The pipeline per frame on a real 400x300 clip, as `toonface replay` runs it (the same FrameLoop):
// decode (VideoFileSource) + track (asm, dlib HOG detector) + solve (ICT-FaceKit) + render (jeeliz boy or
// the Ready Player Me glTF avatar, 400x300, text overlay; optionally side by side with the camera).
// Encoding is excluded. Skips when ../shared/data is absent.
//
//   bench_pipeline [--benchmark_min_time=20]
//
// Counters: fps (wall, whole pipeline), per-stage ms per frame (mean), cpu_ms (process CPU per frame:
// llvmpipe draws on its own threads); load_ms (reading the avatar) and view_ms (its renderer's set-up:
// textures decoded, mesh uploaded), once.
#include "data_paths.h"

#include <capture/video_file_source.h>
#include <pipeline/avatar_loading.h>
#include <pipeline/pipeline_run.h>

#include <benchmark/benchmark.h>

#include <chrono>
#include <ctime>
#include <memory>
#include <string>

using namespace toonface;

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

double process_cpu_ms() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

// Args: clip (0 cap12_edit, 1 cap13_edit2), side by side, avatar (0 jeeliz boy, 1 Ready Player Me glb).
void BM_Pipeline(benchmark::State& state) {
  const char* clips[] = {"video/cap12_edit.webm", "video/cap13_edit2.webm"};
  const char* avatars[] = {"meshes/jeeliz/boy", "avatars/rpm-brunette-t.glb"};
  const std::string clip = test::data_file(clips[state.range(0)]);
  const std::string avatar_path = test::data_file(avatars[state.range(2)]);
  if (clip.empty() || avatar_path.empty()) {
    state.SkipWithError("needs ../shared/data (video clips, the avatar); set TOONFACE_DATA");
    return;
  }
  auto t_load = Clock::now();
  const Avatar avatar = load_named_avatar(state.range(2) == 0 ? "boy" : avatar_path, test::data_dir());
  state.counters["load_ms"] = ms_since(t_load);
  {
    ViewOptions options;
    HeadlessGlContext context;
    t_load = Clock::now();
    AvatarView view(context, avatar, options);
    state.counters["view_ms"] = ms_since(t_load);
  }
  PipelineConfig config;
  config.view.side_by_side = state.range(1) != 0;
  config.render_always = true;  // as replay: decode + track + solve + render, no outputs

  std::unique_ptr<VideoFileSource> source;
  std::unique_ptr<SourceFeed> feed;
  std::unique_ptr<PipelineRun> run;
  auto restart = [&] {  // a fresh stream: tracker state and calibration start over, as in a replay
    source = std::make_unique<VideoFileSource>(clip);
    source->open();
    feed = std::make_unique<SourceFeed>(*source);
    run = std::make_unique<PipelineRun>("bench", config, avatar, StreamInfo{clip, source->info().size, 25.0},
                                        test::data_dir());
  };
  restart();
  double decode = 0, track = 0, solve = 0, render = 0, cpu = 0, wall = 0;
  long frames = 0, tracked = 0;
  for (auto _ : state) {
    double cpu0 = process_cpu_ms();
    auto t0 = Clock::now();
    if (!run->loop().step(*feed)) {
      state.PauseTiming();
      const LoopResult& r = run->loop().result();
      decode += r.stages.total("decode"), track += r.stages.total("track"), solve += r.stages.total("solve");
      render += r.stages.total("render"), tracked += r.tracked;
      wall += ms_since(t0);  // the set-up of the next stream is not a frame's cost
      cpu += process_cpu_ms() - cpu0;
      restart();
      state.ResumeTiming();
      cpu0 = process_cpu_ms(), t0 = Clock::now();
      run->loop().step(*feed);
    }
    wall += ms_since(t0);
    cpu += process_cpu_ms() - cpu0;
    ++frames;
  }
  const LoopResult& r = run->loop().result();
  decode += r.stages.total("decode"), track += r.stages.total("track"), solve += r.stages.total("solve");
  render += r.stages.total("render"), tracked += r.tracked;
  const double n = double(std::max(frames, 1L));
  state.counters["fps"] = 1000.0 * n / std::max(wall, 1e-9);
  state.counters["decode_ms"] = decode / n;
  state.counters["track_ms"] = track / n;
  state.counters["solve_ms"] = solve / n;
  state.counters["render_ms"] = render / n;
  state.counters["cpu_ms"] = cpu / n;
  state.counters["tracked"] = double(tracked) / n;
  state.SetLabel(std::string(clips[state.range(0)]) + (config.view.side_by_side ? " side-by-side" : "") +
                 " " + avatar.name());
}
BENCHMARK(BM_Pipeline)
    ->ArgNames({"clip", "side", "avatar"})
    ->Args({0, 0, 0})
    ->Args({0, 1, 0})
    ->Args({1, 0, 0})
    ->Args({0, 0, 1})
    ->Args({1, 0, 1})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(10)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
