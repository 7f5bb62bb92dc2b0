// toonface build-pca: a PCA head model (paper Eq. 9) from OBJ/PLY heads of one topology, or from
// heads sampled in a rig's identity space (ICT-FaceKit, or the built-in human family).
#include "commands.h"
#include "common.h"
#include "head_models.h"

#include <avatar/builtin.h>
#include <avatar/mesh_io.h>
#include <avatar/pca_model.h>
#include <avatar/rig.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

namespace toonface::cli {
namespace {

struct BuildPcaOptions {
  std::vector<std::string> heads;
  std::string output, from_rig, data, report, landmarks;
  double variance = 0.98;
  int n = 500, max_modes = 0;
  bool direct = false;
  std::uint64_t seed = 1;
};

/// The build-pca report: \p model as saved, \p full with every mode (for the cumulative variance).
nlohmann::json pca_report(size_t heads, const std::string& source, const PcaModel& model,
                          const PcaModel& full, int modes_for_95, double seconds) {
  std::vector<double> cumulative;
  for (int k = 1; k <= full.mode_count(); ++k) cumulative.push_back(full.kept_fraction(k));
  return {{"heads", heads},
          {"source", source},
          {"vertices", model.vertex_count()},
          {"modes", model.mode_count()},
          {"kept_variance", model.kept_fraction(model.mode_count())},
          {"modes_for_95", modes_for_95},
          {"cumulative_variance", cumulative},
          {"seconds", seconds}};
}

void run_build_pca(const BuildPcaOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  if (o.heads.empty() == o.from_rig.empty())
    throw std::invalid_argument("give either head files or --from-rig ict|builtin (not both)");
  std::vector<Points> heads;
  Triangles triangles;
  std::vector<int> landmarks;
  std::string source;
  if (!o.from_rig.empty()) {
    if (o.n < 2) throw std::invalid_argument("--n must be at least 2, got " + std::to_string(o.n));
    BlendshapeRig rig = identity_rig(o.from_rig, o.data);
    if (o.direct) {
      // The rig's identity space itself (no sampling): its exact covariance.
      PcaModel full = direct_head_model(rig, 1.0);
      PcaModel model = direct_head_model(rig, o.variance);
      if (o.max_modes > 0 && model.mode_count() > o.max_modes) {
        model.modes = model.modes.leftCols(o.max_modes).eval();
        model.variances = model.variances.head(o.max_modes).eval();
      }
      save_pca(model, o.output);
      int for95 = 0;
      while (for95 < full.mode_count() && full.kept_fraction(for95) < 0.95 * (1.0 - 1e-12)) ++for95;
      std::printf(
          "%s: exact model of the %s identity space (%d modes), %d vertices, %d modes keep %.2f%% of "
          "the variance (95%% needs %d); %.1f s\n",
          o.output.c_str(), rig.name.c_str(), rig.identities.size(), model.vertex_count(), model.mode_count(),
          100.0 * model.kept_fraction(model.mode_count()), for95, seconds_since(start));
      if (!o.report.empty())
        write_report(
            pca_report(0, rig.name + " identity space (exact)", model, full, for95, seconds_since(start)),
            o.report);
      return;
    }
    heads = sample_heads(rig, o.n, o.seed, "sampling heads");
    triangles = rig.neutral.triangles;
    landmarks = rig.neutral.features;
    source = rig.name + " identity space, " + std::to_string(rig.identities.size()) + " modes";
  } else {
    ProgressBar bar("reading heads", static_cast<long>(o.heads.size()));
    for (size_t i = 0; i < o.heads.size(); ++i) {
      Mesh mesh = read_mesh(o.heads[i]);
      if (!heads.empty() && mesh.vertex_count() != heads[0].rows())
        throw std::runtime_error("'" + o.heads[i] + "' has " + std::to_string(mesh.vertex_count()) +
                                 " vertices, '" + o.heads[0] + "' has " + std::to_string(heads[0].rows()) +
                                 ": build-pca needs heads of one topology");
      if (heads.empty()) triangles = mesh.triangles;
      heads.push_back(mesh.positions);
      bar.update(static_cast<long>(i + 1));
    }
    bar.finish();
    if (!o.landmarks.empty()) {
      landmarks = read_landmarks(o.landmarks);
      check_landmarks(landmarks, static_cast<int>(heads[0].rows()), o.landmarks);
    }
    source = std::to_string(o.heads.size()) + " head files";
  }
  // One decomposition: the full spectrum (for the report), then keep what --variance asks.
  const PcaModel full = build_pca(heads, 1.0, 0);
  auto modes_for = [&](double fraction) {
    int k = 0;
    while (k < full.mode_count() && full.kept_fraction(k) < fraction * (1.0 - 1e-12)) ++k;
    return k;
  };
  int keep = modes_for(o.variance);
  if (o.max_modes > 0) keep = std::min(keep, o.max_modes);
  const int for95 = modes_for(0.95);
  PcaModel model = full;
  model.modes = full.modes.leftCols(keep);
  model.variances = full.variances.head(keep);
  model.triangles = triangles;
  model.landmarks = landmarks;
  save_pca(model, o.output);
  const double seconds = seconds_since(start);
  std::printf(
      "%s: %zu heads (%s), %d vertices, %d modes keep %.2f%% of the variance (95%% needs %d); %.1f s\n",
      o.output.c_str(), heads.size(), source.c_str(), model.vertex_count(), model.mode_count(),
      100.0 * model.kept_fraction(model.mode_count()), for95, seconds);
  if (!o.report.empty())
    write_report(pca_report(heads.size(), source, model, full, for95, seconds), o.report);
}

}  // namespace

void add_build_pca_command(CLI::App& app) {
  auto o = std::make_shared<BuildPcaOptions>();
  auto* cmd =
      app.add_subcommand("build-pca", "Build a PCA head model from heads of one topology (paper Eq. 9)");
  cmd->add_option("heads", o->heads, "Head meshes (OBJ/PLY), all with the same vertices");
  cmd->add_option("-o,--output", o->output, "Model file to write")->required();
  cmd->add_option("--variance", o->variance, "Fraction of the variance to keep (default 0.98)")
      ->check(CLI::Range(1e-6, 1.0));
  cmd->add_option("--max-modes", o->max_modes, "Keep at most this many modes (0 = no limit)");
  cmd->add_option("--from-rig", o->from_rig, "Sample heads from a rig's identity space: ict or builtin");
  cmd->add_option("--n", o->n, "With --from-rig: how many heads (default 500)");
  cmd->add_flag("--direct", o->direct,
                "With --from-rig: the exact model of the rig's identity space instead of sampling --n heads");
  cmd->add_option("--seed", o->seed, "With --from-rig: first random seed (default 1)");
  cmd->add_option("--landmarks", o->landmarks, "With head files: landmark vertex file stored in the model");
  cmd->add_option("--data", o->data, "Data folder (default: $TOONFACE_DATA, then ../shared/data)");
  cmd->add_option("--report", o->report, "Write a JSON report");
  cmd->callback([o] { run_build_pca(*o); });
}

}  // namespace toonface::cli
