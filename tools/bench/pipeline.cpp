// The pipeline per frame on a real clip, as `toonface replay` runs it (the same FrameLoop): decode
// (VideoFileSource, frames fit inside 640x480 as replay's default --input-size) + track (asm, dlib HOG
// detector) + solve (ICT-FaceKit) + render (jeeliz boy or the Ready Player Me glTF avatar, 400x300, text
// overlay; optionally side by side with the camera). Encoding is excluded. Inputs: the 400x300 VP8 clips,
// and cap12 scaled to 640x480 and 1280x720 as MJPEG (what webcams send), made once with ffmpeg
// (`-vf scale=W:H -c:v mjpeg -q:v 4`) into $TMPDIR/toonface-bench. Skips when ../shared/data is absent.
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
#include <cstdlib>
#include <ctime>
#include <filesystem>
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

// cap12 scaled to width x height as MJPEG (made once; empty if ffmpeg fails).
std::string mjpeg_clip(const std::string& source, int width, int height) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "toonface-bench";
  const fs::path out = dir / ("cap12_edit_" + std::to_string(width) + "x" + std::to_string(height) + ".avi");
  if (fs::exists(out)) return out.string();
  fs::create_directories(dir);
  const fs::path part = out.string() + ".part.avi";
  const std::string command = "ffmpeg -loglevel error -y -i '" + source +
                              "' -vf scale=" + std::to_string(width) + ":" + std::to_string(height) +
                              " -c:v mjpeg -q:v 4 '" + part.string() + "'";
  if (std::system(command.c_str()) != 0) return "";
  fs::rename(part, out);
  return out.string();
}

// Args: clip (0 cap12_edit, 1 cap13_edit2, 2 cap12 640x480 MJPEG, 3 cap12 1280x720 MJPEG), side by side,
// avatar (0 jeeliz boy, 1 Ready Player Me glb).
void BM_Pipeline(benchmark::State& state) {
  const char* clips[] = {"video/cap12_edit.webm", "video/cap13_edit2.webm", "video/cap12_edit.webm",
                         "video/cap12_edit.webm"};
  const char* avatars[] = {"meshes/jeeliz/boy", "avatars/rpm-brunette-t.glb"};
  std::string clip = test::data_file(clips[state.range(0)]);
  const std::string avatar_path = test::data_file(avatars[state.range(2)]);
  if (clip.empty() || avatar_path.empty()) {
    state.SkipWithError("needs ../shared/data (video clips, the avatar); set TOONFACE_DATA");
    return;
  }
  if (state.range(0) >= 2) {
    clip = state.range(0) == 2 ? mjpeg_clip(clip, 640, 480) : mjpeg_clip(clip, 1280, 720);
    if (clip.empty()) {
      state.SkipWithError("cannot make the MJPEG clip with ffmpeg");
      return;
    }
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
    source = std::make_unique<VideoFileSource>(clip, VideoFileOptions{.fit = {640, 480}});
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
  const cv::Size native = source->info().native_size;
  state.SetLabel(std::filesystem::path(clip).filename().string() + " " + std::to_string(native.width) + "x" +
                 std::to_string(native.height) + (config.view.side_by_side ? " side-by-side" : "") + " " +
                 avatar.name());
}
BENCHMARK(BM_Pipeline)
    ->ArgNames({"clip", "side", "avatar"})
    ->Args({0, 0, 0})
    ->Args({0, 1, 0})
    ->Args({1, 0, 0})
    ->Args({2, 0, 0})
    ->Args({3, 0, 0})
    ->Args({3, 1, 0})
    ->Args({0, 0, 1})
    ->Args({1, 0, 1})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(10)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
