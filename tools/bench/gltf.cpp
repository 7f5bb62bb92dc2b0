// Users' avatars on the CPU: loading a glTF / VRM file, posing one frame of it (morph targets through
// the drive map, head and neck bones, skinning) and drawing it (GltfRenderer, CPU back end, 400x300 bust),
// on Ready Player Me's avatar. Skips without ../shared/data.
//   bench_gltf [--benchmark_filter=Pose]
#include "test_data.h"

#include <avatar/gltf_drive.h>
#include <avatar/gltf_pose.h>
#include <avatar/gltf_scene.h>
#include <render/gl_context.h>
#include <render/gltf_renderer.h>

#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

using namespace toonface;

namespace {

const char* kRpm = "avatars/rpm-brunette-t.glb";

void BM_GltfLoad(benchmark::State& state) {
  const std::string path = test::data_file(kRpm);
  if (path.empty()) return state.SkipWithError("needs ../shared/data/avatars/rpm-brunette-t.glb");
  for (auto _ : state) benchmark::DoNotOptimize(load_gltf_scene(path).primitives.size());
}
BENCHMARK(BM_GltfLoad)->Unit(benchmark::kMillisecond);

// Tracker-like weights: a few shapes active.
std::vector<ArkitWeights> tracker_frames() {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<ArkitWeights> frames(64);
  for (ArkitWeights& w : frames)
    for (const char* name :
         {"jawOpen", "eyeBlinkLeft", "eyeBlinkRight", "mouthSmileLeft", "mouthSmileRight", "browInnerUp"})
      w[std::size_t(arkit_index(name))] = u(rng);
  return frames;
}

// One frame posed: tracker-like weights and a moving head.
void BM_GltfPose(benchmark::State& state) {
  const std::string path = test::data_file(kRpm);
  if (path.empty()) return state.SkipWithError("needs ../shared/data/avatars/rpm-brunette-t.glb");
  const GltfScene scene = load_gltf_scene(path);
  const GltfDriveMap map = map_tracker_outputs(scene);
  GltfPoser poser(scene);
  const std::vector<ArkitWeights> frames = tracker_frames();
  std::size_t k = 0;
  long vertices = 0;
  for (const GltfPrimitive& p : scene.primitives) vertices += p.positions.rows();
  for (auto _ : state) {
    const double t = 0.1 * double(k);
    poser.pose(morph_weights(scene, map, frames[k++ % frames.size()]),
               gltf_head_rotation(0.3 * std::sin(t), 0.1 * std::cos(t), 0.05));
    benchmark::DoNotOptimize(poser.positions().data());
  }
  state.counters["vertices"] = double(vertices);
}
BENCHMARK(BM_GltfPose)->Unit(benchmark::kMillisecond);

// One frame posed and drawn (CPU back end, one thread), as the pipeline's render stage without overlay.
void BM_GltfRender(benchmark::State& state) {
  const std::string path = test::data_file(kRpm);
  if (path.empty()) return state.SkipWithError("needs ../shared/data/avatars/rpm-brunette-t.glb");
  const GltfScene scene = load_gltf_scene(path);
  const GltfDriveMap map = map_tracker_outputs(scene);
  NoGlContext context;
  GltfRenderOptions options;
  options.render.backend = RenderBackend::cpu;
  GltfRenderer renderer(context, scene, options);
  const std::vector<ArkitWeights> frames = tracker_frames();
  std::size_t k = 0;
  double blend = 0, draw = 0;
  for (auto _ : state) {
    const double t = 0.1 * double(k);
    RenderPose pose;
    pose.yaw = 0.3 * std::sin(t), pose.pitch = 0.1 * std::cos(t), pose.roll = 0.05;
    benchmark::DoNotOptimize(
        renderer.render(morph_weights(scene, map, frames[k++ % frames.size()]), pose).data);
    blend += renderer.last_timings().blend_ms, draw += renderer.last_timings().draw_ms;
  }
  state.counters["pose_ms"] = blend / double(std::max<std::size_t>(k, 1));
  state.counters["draw_ms"] = draw / double(std::max<std::size_t>(k, 1));
}
BENCHMARK(BM_GltfRender)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
