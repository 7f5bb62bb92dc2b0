// toonface remesh: compatible remeshing CR(source, target) with a quality report.
#include <avatar/annotations.h>
#include <avatar/mesh_io.h>
#include <avatar/preview.h>
#include <avatar/remesh.h>

#include <cstdio>

#include "commands.h"
#include "common.h"
#include "mesh_loading.h"

namespace toonface::cli {

namespace {

struct RemeshArgs {
  std::string source, target, output, source_landmarks, target_landmarks, method = "grbf", report, write_grbf;
  std::string kernel = "inverse-multiquadric";
  std::string picture;
  bool no_untangle = false;
};

// Source, G-RBF, optimized and target shells side by side, front over side views (the paper's Figure 1),
// each framed on its own bounding box.
void write_remesh_picture(const Mesh& source, const Mesh& grbf, const Mesh& result, const Mesh& target,
                          const std::string& path) {
  std::vector<Image> rows;
  for (double yaw : {0.0, 70.0}) {
    std::vector<Image> row;
    for (const Mesh* m : {&source, &grbf, &result, &target}) {
      const PreviewView view = PreviewView::framing(bounding_box(m->positions), 220, 260, yaw);
      row.push_back(render_preview(*m, view).image);
    }
    rows.push_back(hstack(row));
  }
  Image out{rows[0].width, rows[0].height * 2, {}};
  out.rgba = rows[0].rgba;
  out.rgba.insert(out.rgba.end(), rows[1].rgba.begin(), rows[1].rgba.end());
  write_png(out, path);
}

std::vector<int> landmarks_for(const LoadedMesh& m, const std::string& flag, const std::string& which) {
  if (!flag.empty()) return read_landmarks(flag);
  if (!m.mesh.features.empty()) return m.mesh.features;  // a built-in head knows its landmarks
  if (auto known = known_landmarks(m.mesh, m.path, annotations_folder())) return *known;
  throw std::runtime_error("no landmarks for the " + which + " mesh '" + m.path +
                           "': the project has no annotation of it (position hash " +
                           position_hash(m.mesh.positions) + "); give --" + which +
                           "-landmarks FILE or make one with `toonface annotate`");
}

void run_remesh(const RemeshArgs& args) {
  const auto start = std::chrono::steady_clock::now();
  LoadedMesh source = load_mesh_argument(args.source);
  LoadedMesh target = load_mesh_argument(args.target);
  std::vector<int> ls = landmarks_for(source, args.source_landmarks, "source");
  std::vector<int> lt = landmarks_for(target, args.target_landmarks, "target");
  if (ls.size() != lt.size())
    throw std::runtime_error("landmark files differ in length: source " + std::to_string(ls.size()) +
                             ", target " + std::to_string(lt.size()));
  check_landmarks(ls, source.mesh.vertex_count(), "source landmarks");
  check_landmarks(lt, target.mesh.vertex_count(), "target landmarks");

  RemeshOptions options;
  if (args.method == "euclidean-rbf") options.rbf.distance = RbfDistance::euclidean;
  if (args.kernel == "multiquadric") options.rbf.kernel = RbfKernel::multiquadric;
  options.untangle.enabled = !args.no_untangle;
  RemeshResult r = compatible_remesh(source.mesh, ls, target.mesh, lt, options);
  write_mesh(r.result, args.output);
  if (!args.write_grbf.empty()) write_mesh(r.grbf, args.write_grbf);

  // Quality on the shell (the parts that are pulled onto the target).
  std::vector<int> shell = r.shell;
  Mesh result_shell = submesh(r.result, shell);
  Mesh grbf_shell = submesh(r.grbf, shell);
  const double diag = bounding_box(target.mesh.positions).diagonal();
  SurfaceDistance d = surface_distance(result_shell, r.target_shell);
  double feature_sq = 0;
  for (size_t k = 0; k < ls.size(); ++k)
    feature_sq += (r.result.positions.row(ls[k]) - target.mesh.positions.row(lt[k])).squaredNorm();
  nlohmann::json report = {
      {"source", source.path},
      {"target", target.path},
      {"method", args.method},
      {"kernel", args.kernel},
      {"vertices", r.result.vertex_count()},
      {"shell_vertices", static_cast<int>(shell.size())},
      {"rms_target_to_result", d.rms_b_to_a / diag},
      {"rms_result_to_target", d.rms_a_to_b / diag},
      {"hausdorff", d.hausdorff / diag},
      {"overhang_result", d.overhang_a},
      {"overhang_target", d.overhang_b},
      {"feature_rms", std::sqrt(feature_sq / static_cast<double>(ls.size())) / diag},
      {"flipped_triangles",
       flipped_triangles(grbf_shell.positions, result_shell.positions, result_shell.triangles)},
      {"flipped_before_untangle", r.untangle.flipped_before},
      {"flipped_vs_source", flipped_triangles(submesh(source.mesh, shell).positions, result_shell.positions,
                                              result_shell.triangles)},
      {"untangle_rounds", r.untangle.rounds},
      {"untangle_moved_vertices", r.untangle.moved_vertices},
      {"untangle_sheets_left", r.untangle.sheets_left},
      {"min_triangle_quality", triangle_quality(result_shell.positions, result_shell.triangles).minCoeff()},
      {"iterations", static_cast<int>(r.steps.size())},
      {"seconds_geodesic", r.seconds_geodesic},
      {"seconds_grbf", r.seconds_grbf},
      {"seconds_optimize", r.seconds_optimize},
      {"seconds_untangle", r.seconds_untangle},
      {"seconds_total", r.seconds_total},
      {"seconds_command", seconds_since(start)}};
  if (!args.report.empty()) write_report(report, args.report);
  if (!args.picture.empty())
    write_remesh_picture(submesh(source.mesh, shell), grbf_shell, result_shell, r.target_shell, args.picture);
  std::printf("remesh: %s -> %s: rms %.4f%% / %.4f%% of the diagonal, hausdorff %.3f%%, %.2f s\n",
              source.path.c_str(), args.output.c_str(), 100 * d.rms_a_to_b / diag, 100 * d.rms_b_to_a / diag,
              100 * d.hausdorff / diag, r.seconds_total);
}

}  // namespace

void add_remesh_command(CLI::App& app) {
  auto args = std::make_shared<RemeshArgs>();
  CLI::App* cmd =
      app.add_subcommand("remesh", "Compatible remeshing: the source's connectivity, the target's shape");
  cmd->add_option("source", args->source,
                  "source mesh (OBJ/PLY, a jeeliz/ICT folder, builtin-cartoon or builtin-human)")
      ->required();
  cmd->add_option("target", args->target, "target mesh")->required();
  cmd->add_option("-o,--output", args->output, "result mesh (.obj or .ply)")->required();
  cmd->add_option("--source-landmarks", args->source_landmarks,
                  "source landmark file (vertex index per line)");
  cmd->add_option("--target-landmarks", args->target_landmarks, "target landmark file");
  cmd->add_option("--method", args->method, "grbf (geodesic RBF, the paper) or euclidean-rbf")
      ->check(CLI::IsMember({"grbf", "euclidean-rbf"}));
  cmd->add_option("--kernel", args->kernel,
                  "inverse-multiquadric (default) or multiquadric (Hardy, the paper)")
      ->check(CLI::IsMember({"inverse-multiquadric", "multiquadric"}));
  cmd->add_option("--report", args->report, "write a JSON quality report");
  cmd->add_option("--write-grbf", args->write_grbf, "also write the G-RBF-only result");
  cmd->add_option("--picture", args->picture,
                  "write source / G-RBF / optimized / target (front, side) as PNG");
  cmd->add_flag("--no-untangle", args->no_untangle,
                "skip the local untangling of triangles the optimization turned over (for comparison)");
  cmd->callback([args] { run_remesh(*args); });
}

}  // namespace toonface::cli
