// Issue 2: heat-method geodesics from the 68 landmarks of the jeeliz boy, and the whole compatible
// remeshing boy -> ICT head skin (bar: <= 2 s on one core). Needs ../shared (or TOONFACE_DATA).
#include <avatar/annotations.h>
#include <avatar/geodesic_heat.h>
#include <avatar/mesh_io.h>
#include <avatar/remesh.h>

#include <benchmark/benchmark.h>

#include <data_paths.h>

#include <optional>

namespace {

using namespace toonface;

struct Case {
  Mesh mesh;
  std::vector<int> landmarks;
};

std::optional<Case> load_case(const std::string& relative) {
  const std::string path = test::data_file(relative);
  if (path.empty()) return std::nullopt;
  Case c{read_mesh(path), {}};
  auto known = known_landmarks(c.mesh, path, std::string(TOONFACE_SOURCE_DIR) + "/avatar/annotations");
  if (!known) return std::nullopt;
  c.landmarks = *known;
  return c;
}

// The boy's skin shell (welded, the component holding landmark 0), as compatible_remesh uses it.
struct Shell {
  Mesh mesh;
  std::vector<int> landmarks;
};

std::optional<Shell> boy_shell() {
  auto boy = load_case("meshes/jeeliz/boy/base.obj");
  if (!boy) return std::nullopt;
  std::vector<int> to_welded;
  Mesh welded = weld(boy->mesh, RemeshOptions{}.weld_tolerance, &to_welded);
  const std::vector<int> comp = connected_components(welded);
  const int shell_id = comp[to_welded[boy->landmarks[0]]];
  std::vector<int> keep, index(welded.vertex_count(), -1);
  for (int v = 0; v < welded.vertex_count(); ++v)
    if (comp[v] == shell_id) {
      index[v] = static_cast<int>(keep.size());
      keep.push_back(v);
    }
  Shell s{submesh(welded, keep), {}};
  for (int l : boy->landmarks) s.landmarks.push_back(index[to_welded[l]]);
  return s;
}

void BM_HeatGeodesicSetup(benchmark::State& state) {
  auto shell = boy_shell();
  if (!shell) return state.SkipWithError("needs ../shared/data/meshes/jeeliz/boy");
  for (auto _ : state)
    benchmark::DoNotOptimize(HeatGeodesicSolver(shell->mesh.positions, shell->mesh.triangles));
  state.counters["vertices"] = shell->mesh.vertex_count();
}
BENCHMARK(BM_HeatGeodesicSetup)->Unit(benchmark::kMillisecond);

void BM_HeatGeodesic68Sources(benchmark::State& state) {
  auto shell = boy_shell();
  if (!shell) return state.SkipWithError("needs ../shared/data/meshes/jeeliz/boy");
  const HeatGeodesicSolver solver(shell->mesh.positions, shell->mesh.triangles);
  for (auto _ : state) benchmark::DoNotOptimize(solver.compute_distances(shell->landmarks));
  state.counters["sources"] = static_cast<double>(shell->landmarks.size());
}
BENCHMARK(BM_HeatGeodesic68Sources)->Unit(benchmark::kMillisecond);

void BM_RemeshBoyToIct(benchmark::State& state) {
  auto boy = load_case("meshes/jeeliz/boy/base.obj");
  auto ict = load_case("meshes/ict-facekit/head_skin.obj");
  if (!boy || !ict) return state.SkipWithError("needs ../shared/data/meshes (jeeliz boy, ICT head skin)");
  for (auto _ : state)
    benchmark::DoNotOptimize(compatible_remesh(boy->mesh, boy->landmarks, ict->mesh, ict->landmarks));
}
BENCHMARK(BM_RemeshBoyToIct)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
