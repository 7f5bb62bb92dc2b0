// Speed of one PCA face fit (paper Eq. 10; issue 7: <= 20 ms) from 68 landmarks with 1 px noise at a
// 200 px face: the ICT-FaceKit model (exact identity space, 100 modes) when ../shared/data has it, and
// the built-in human family always. Also the G-RBF alignment that follows it (built-in head).
// Run: `taskset -c 0 build/bin/bench_reconstruct`.
#include <avatar/builtin.h>
#include <avatar/pca_model.h>
#include <avatar/rig.h>
#include <tracking/pca_fit.h>

#include <benchmark/benchmark.h>

#include "data_paths.h"

#include <filesystem>
#include <memory>
#include <random>

using namespace toonface;

namespace {

PcaModel model_of(const BlendshapeRig& rig) {
  PcaModel model = pca_from_identity_space(rig.neutral.positions, rig.identities.deltas);
  model.triangles = rig.neutral.triangles;
  model.landmarks = rig.neutral.features;
  return model;
}

const PcaModel* ict_model() {
  static const std::unique_ptr<PcaModel> model = []() -> std::unique_ptr<PcaModel> {
    const std::string folder = test::data_file("meshes/ict-facekit/head_skin_shapes.bin");
    if (folder.empty()) return nullptr;
    return std::make_unique<PcaModel>(
        model_of(load_ict_pack(std::filesystem::path(folder).parent_path().string())));
  }();
  return model.get();
}

const PcaModel& builtin_model() {
  static const PcaModel model = model_of(builtin_human_rig());
  return model;
}

std::vector<PixelLandmarks> observations(const PcaModel& model, const Camera& camera, int count) {
  std::mt19937 rng(3);
  std::normal_distribution<double> normal(0, 1);
  std::uniform_real_distribution<double> sym(-1, 1);
  std::vector<PixelLandmarks> out;
  for (int i = 0; i < count; ++i) {
    Eigen::VectorXd a(model.mode_count());
    for (int k = 0; k < a.size(); ++k) a[k] = normal(rng) * std::sqrt(model.variances[k]);
    const Points head = reconstruct(model, a);
    HeadPose pose;
    pose.rotation = head_rotation(0.44 * sym(rng), 0.17 * sym(rng), 0.09 * sym(rng));
    const double width = (head.row(model.landmarks[16]) - head.row(model.landmarks[0])).norm();
    pose.translation = {0, 0, camera.focal * width / 200.0};
    PixelLandmarks u;
    for (int j = 0; j < 68; ++j)
      u.row(j) = project(camera, pose, head.row(model.landmarks[j]).transpose()).transpose() +
                 Eigen::RowVector2d(normal(rng), normal(rng));
    out.push_back(u);
  }
  return out;
}

void fit_benchmark(benchmark::State& state, const PcaModel* model) {
  if (!model) {
    state.SkipWithError("needs ../shared/data/meshes/ict-facekit (set TOONFACE_DATA)");
    return;
  }
  PcaFitOptions options;
  options.camera = Camera::webcam(640, 480);
  const PcaFitter fitter(*model, options);
  const std::vector<PixelLandmarks> frames = observations(*model, options.camera, 16);
  size_t i = 0;
  for (auto _ : state) {
    PcaFit fit = fitter.fit(frames[i++ % frames.size()]);
    benchmark::DoNotOptimize(fit.coefficients.data());
  }
}

void BM_FitIct(benchmark::State& state) { fit_benchmark(state, ict_model()); }
void BM_FitBuiltin(benchmark::State& state) { fit_benchmark(state, &builtin_model()); }

void BM_AlignBuiltinGrbf(benchmark::State& state) {
  const PcaModel& model = builtin_model();
  PcaFitOptions options;
  options.camera = Camera::webcam(640, 480);
  const PcaFitter fitter(model, options);
  const PixelLandmarks u = observations(model, options.camera, 1)[0];
  const PcaFit fit = fitter.fit(u);
  for (auto _ : state) {
    Mesh head = aligned_head(model, fitter, fit, u);
    benchmark::DoNotOptimize(head.positions.data());
  }
}

}  // namespace

BENCHMARK(BM_FitIct)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FitBuiltin)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_AlignBuiltinGrbf)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_MAIN();
