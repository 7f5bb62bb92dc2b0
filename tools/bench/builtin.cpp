// Generation time of the built-in assets (issue 8: each under a second) and of a PCA build.
#include <avatar/builtin.h>
#include <avatar/pca_model.h>

#include <benchmark/benchmark.h>

namespace {

void BM_BuiltinHumanRig(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(toonface::builtin_human_rig());
}
BENCHMARK(BM_BuiltinHumanRig)->Unit(benchmark::kMillisecond);

void BM_BuiltinCartoonRig(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(toonface::builtin_cartoon_rig());
}
BENCHMARK(BM_BuiltinCartoonRig)->Unit(benchmark::kMillisecond);

void BM_BuildPcaBuiltin(benchmark::State& state) {
  const toonface::BlendshapeRig rig = toonface::builtin_human_rig();
  std::vector<toonface::Points> heads;
  for (int i = 0; i < state.range(0); ++i)
    heads.push_back(rig.evaluate(toonface::builtin_identity_coefficients(1 + i, rig.identities.size()),
                                 Eigen::VectorXd::Zero(rig.expressions.size())));
  for (auto _ : state) benchmark::DoNotOptimize(toonface::build_pca(heads, 0.98));
}
BENCHMARK(BM_BuildPcaBuiltin)->Arg(100)->Arg(500)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
