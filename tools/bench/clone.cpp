// Expression cloning (issue 6): the 53 ICT-FaceKit expressions cloned onto the jeeliz boy, the whole
// of clone_rig (remeshing, Jacobians, correspondence, 53 clones and transfers); bar <= 3 s.
#include <avatar/annotations.h>
#include <avatar/arkit.h>
#include <avatar/clone.h>

#include <benchmark/benchmark.h>

#include "data_paths.h"

namespace {

using namespace toonface;

void BM_CloneIctOntoBoy(benchmark::State& state) {
  const std::string ict = test::data_file("meshes/ict-facekit");
  const std::string boy_dir = test::data_file("meshes/jeeliz/boy");
  if (ict.empty() || boy_dir.empty()) {
    state.SkipWithError("needs ../shared/data/meshes/{ict-facekit,jeeliz/boy} (set TOONFACE_DATA)");
    return;
  }
  BlendshapeRig source = load_ict_pack(ict);
  source.identities = {};
  ShapeSet arkit;  // the 53 shapes with an ARKit counterpart, as `toonface clone` keeps them
  for (int i = 0; i < source.expressions.size(); ++i)
    if (!arkit_from_ict(source.expressions.names[i]).empty()) {
      arkit.names.push_back(source.expressions.names[i]);
      arkit.deltas.push_back(source.expressions.deltas[i]);
    }
  source.expressions = arkit;
  BlendshapeRig boy = load_jeeliz_set(boy_dir);
  auto lm = known_landmarks(boy.neutral, boy_dir + "/base.obj",
                            std::string(TOONFACE_SOURCE_DIR) + "/avatar/annotations");
  if (!lm) {
    state.SkipWithError("no landmark annotation of the boy");
    return;
  }
  boy.neutral.features = *lm;
  CloneOptions options;
  options.method = static_cast<CloneMethod>(state.range(0));
  double remesh = 0, clone = 0;
  for (auto _ : state) {
    ClonedRig c = clone_rig(source, boy.neutral, boy.texture, options);
    remesh = c.seconds_remesh;
    clone = c.seconds_clone;
    benchmark::DoNotOptimize(c.on_target.expressions.deltas.back().data());
  }
  state.counters["expressions"] = source.expressions.size();
  state.counters["remesh_s"] = remesh;
  state.counters["clone_s"] = clone;
  state.SetLabel(to_string(options.method));
}
BENCHMARK(BM_CloneIctOntoBoy)
    ->Arg(static_cast<int>(CloneMethod::grbf))
    ->Arg(static_cast<int>(CloneMethod::deformation_transfer))
    ->Arg(static_cast<int>(CloneMethod::naive))
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2);

}  // namespace

BENCHMARK_MAIN();
