// Speed of the per-frame weights/pose solve on the ICT-FaceKit rig (issue 4: <= 0.3 ms median on one
// core; run with `taskset -c 0 build/bin/bench_weights`; skips when ../shared/data is absent) and of the
// learned eye openness.
#include <avatar/rig.h>
#include <tracking/eye_openness_model.h>
#include <tracking/weights_solver.h>

#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

using namespace toonface;

namespace {

std::string ict_folder() {
  namespace fs = std::filesystem;
  if (const char* env = std::getenv("TOONFACE_DATA"); env && *env)
    return std::string(env) + "/meshes/ict-facekit";
  return (fs::path(TOONFACE_SOURCE_DIR) / ".." / "shared" / "data" / "meshes" / "ict-facekit").string();
}

const BlendshapeRig* ict_rig() {
  static const BlendshapeRig* rig = [] {
    const std::string folder = ict_folder();
    return std::filesystem::exists(folder + "/head_skin_shapes.bin")
               ? new BlendshapeRig(load_ict_pack(folder))
               : nullptr;
  }();
  return rig;
}

// Frames of a random sparse expression at random poses, 1 px noise, face about 200 px wide.
struct Frames {
  std::vector<PixelLandmarks> landmarks;
};

Frames make_frames(const WeightsSolver& solver, int count) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> unit(0, 1), sym(-1, 1);
  std::normal_distribution<double> noise(0, 1);
  Frames frames;
  const double deg = 3.14159265358979323846 / 180;
  for (int f = 0; f < count; ++f) {
    Eigen::VectorXd w = Eigen::VectorXd::Zero(solver.expression_count());
    for (int k = 0; k < 2; ++k) w[static_cast<int>(unit(rng) * w.size()) % w.size()] = unit(rng);
    HeadPose pose;
    pose.rotation = head_rotation(10 * sym(rng) * deg, 8 * sym(rng) * deg, 5 * sym(rng) * deg);
    pose.translation = {0, 0, 45};
    PixelLandmarks u = solver.project(pose, w);
    for (int j = 0; j < 68; ++j) u.row(j) += Eigen::RowVector2d(noise(rng), noise(rng));
    frames.landmarks.push_back(u);
  }
  return frames;
}

void BM_SolveWarm(benchmark::State& state) {
  if (!ict_rig()) {
    state.SkipWithError("needs ../shared/data/meshes/ict-facekit (set TOONFACE_DATA)");
    return;
  }
  const WeightsSolver solver(*ict_rig());
  const Frames frames = make_frames(solver, 64);
  WeightsSolution previous;
  std::size_t i = 0;
  for (auto _ : state) {
    previous =
        solver.solve(frames.landmarks[i++ % frames.landmarks.size()], previous.valid() ? &previous : nullptr);
    benchmark::DoNotOptimize(previous.weights.data());
  }
}
BENCHMARK(BM_SolveWarm)->Unit(benchmark::kMicrosecond);

void BM_SolveCold(benchmark::State& state) {
  if (!ict_rig()) {
    state.SkipWithError("needs ../shared/data/meshes/ict-facekit (set TOONFACE_DATA)");
    return;
  }
  const WeightsSolver solver(*ict_rig());
  const Frames frames = make_frames(solver, 64);
  std::size_t i = 0;
  for (auto _ : state) {
    WeightsSolution s = solver.solve(frames.landmarks[i++ % frames.landmarks.size()]);
    benchmark::DoNotOptimize(s.weights.data());
  }
}
BENCHMARK(BM_SolveCold)->Unit(benchmark::kMicrosecond);

// The learned eye openness of both eyes in one frame (what the pipeline adds to each tracked frame), with
// the patch placed both ways (the default) or at the tracker's corners only. Needs no data: the cost does
// not depend on the picture, so the eyes sit on a random image where the mean shape puts them.
void BM_EyeOpenness(benchmark::State& state) {
  const EyeOpennessModel model = EyeOpennessModel::load(default_eye_model_path());
  cv::Mat image(480, 640, CV_8U);
  cv::randu(image, 0, 255);
  std::ifstream in(std::string(TOONFACE_SOURCE_DIR) + "/avatar/annotations/anchors/template-ibug68.txt");
  Landmarks u = Landmarks::Zero();
  std::string line;
  for (int k = 0; k < kNumLandmarks && std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream values(line);
    float x = 0, y = 0;
    values >> x >> y;
    u.row(k++) << 320 + 600 * x, 240 + 600 * y;  // a face about 200 px wide
  }
  const auto placement = state.range(0) ? EyePlacement::both : EyePlacement::own;
  for (auto _ : state) benchmark::DoNotOptimize(model.measure(image, u, placement));
  state.SetLabel(state.range(0) ? "both placements" : "own corners");
}
BENCHMARK(BM_EyeOpenness)->Arg(1)->Arg(0)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
