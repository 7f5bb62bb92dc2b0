// `toonface eval-clone`: clones a jeeliz-style set's expressions onto another set's neutral and
// compares them with the target's own authored morphs, for each cloning method.
#include <avatar/clone.h>
#include <avatar/preview.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "commands.h"
#include "common.h"
#include "rig_loading.h"

namespace toonface::cli {

namespace {

struct EvalCloneArgs {
  std::string source, target, report, data, picture;
  std::vector<std::string> methods = {"grbf", "deformation_transfer", "naive"};
  bool no_optimize = false;
};

/// RMS over the vertices of (a - b), and of b.
double rms(const Points& p) {
  return p.rows() ? std::sqrt(p.squaredNorm() / static_cast<double>(p.rows())) : 0.0;
}

/// Stacks images of equal width top to bottom.
Image vstack(const std::vector<Image>& images, int gap = 4) {
  Image out;
  out.width = images.front().width;
  for (const Image& im : images) out.height += im.height;
  out.height += gap * static_cast<int>(images.size() - 1);
  out.rgba.assign(static_cast<size_t>(out.width) * out.height * 4, 255);
  int y0 = 0;
  for (const Image& im : images) {
    std::copy(im.rgba.begin(), im.rgba.end(), out.rgba.begin() + static_cast<long>(y0) * out.width * 4);
    y0 += im.height + gap;
  }
  return out;
}

/// One row of the picture: the target mesh with each displacement, framed on the face.
Image render_row(const Mesh& neutral, const Image& texture, const std::vector<Points>& deltas, int size) {
  BoundingBox face;
  Points lm(static_cast<Eigen::Index>(neutral.features.size()), 3);
  for (size_t k = 0; k < neutral.features.size(); ++k)
    lm.row(static_cast<Eigen::Index>(k)) = neutral.positions.row(neutral.features[k]);
  face = bounding_box(lm);
  const Eigen::Vector3d c = face.center();
  face.min = c + 1.35 * (face.min - c);
  face.max = c + 1.35 * (face.max - c);
  const PreviewView view = PreviewView::framing(face, size, size);
  std::vector<Image> tiles;
  for (const Points& d : deltas) {
    Mesh m = neutral;
    m.positions += d;
    tiles.push_back(render_preview(m, view, texture.empty() ? nullptr : &texture).image);
  }
  return hstack(tiles, 2);
}

void run_eval_clone(const EvalCloneArgs& args) {
  const auto start = std::chrono::steady_clock::now();
  const std::optional<std::string> data = find_data_dir(args.data);
  const BlendshapeRig source = load_rig_argument(args.source, data);
  const BlendshapeRig target = load_rig_argument(args.target, data);
  // Expressions both sets have, by name, in the source's order.
  std::vector<std::pair<int, int>> pairs;
  for (int i = 0; i < source.expressions.size(); ++i)
    if (int j = target.expressions.find(source.expressions.names[i]); j >= 0) pairs.push_back({i, j});
  if (pairs.empty())
    throw std::runtime_error("'" + args.source + "' and '" + args.target + "' share no expression names");
  std::vector<CloneMethod> methods;
  for (const std::string& m : args.methods) methods.push_back(parse_clone_method(m));

  std::printf("eval-clone: %s (%d vertices) -> %s (%d vertices), %zu shared expressions\n",
              source.name.c_str(), source.vertex_count(), target.name.c_str(), target.vertex_count(),
              pairs.size());
  const auto t_setup = std::chrono::steady_clock::now();
  CloneOptions options;
  options.remesh.optimize = !args.no_optimize;
  ExpressionCloner cloner(source.neutral, source.neutral.features, target.neutral, target.neutral.features,
                          options);
  const double seconds_setup = seconds_since(t_setup);

  nlohmann::json methods_json = nlohmann::json::object(), summary = nlohmann::json::object();
  std::vector<Points> picture_deltas;
  std::printf("%-18s", "expression");
  for (CloneMethod m : methods) std::printf(" %20s", to_string(m).c_str());
  std::printf("\n");
  std::vector<std::vector<double>> table(pairs.size());
  for (CloneMethod m : methods) {
    const auto t = std::chrono::steady_clock::now();
    nlohmann::json per = nlohmann::json::object();
    double sum = 0, sum_gain = 0;
    for (size_t k = 0; k < pairs.size(); ++k) {
      const auto [i, j] = pairs[k];
      const Points cloned = cloner.transfer(cloner.clone(source.expressions.deltas[i], m));
      const Points& authored = target.expressions.deltas[j];
      const double denom = rms(authored);
      const double err = denom > 0 ? rms(cloned - authored) / denom : rms(cloned);
      // The same with the cloned motion's amplitude fitted (least squares gain): how well the motion's
      // shape matches, apart from the artists' different strengths of one expression.
      const double cc = cloned.squaredNorm();
      const double gain = cc > 0 ? (cloned.array() * authored.array()).sum() / cc : 0.0;
      const double err_gain = denom > 0 ? rms(gain * cloned - authored) / denom : 0.0;
      per[target.expressions.names[j]] = {{"relative_error", err},
                                          {"relative_error_best_gain", err_gain},
                                          {"best_gain", gain},
                                          {"rms_authored", denom},
                                          {"rms_cloned", rms(cloned)}};
      sum_gain += err_gain;
      sum += err;
      table[k].push_back(err);
      if (m == CloneMethod::grbf) picture_deltas.push_back(cloned);
    }
    const double mean = sum / static_cast<double>(pairs.size());
    methods_json[to_string(m)] = {{"relative_error", mean},
                                  {"relative_error_best_gain", sum_gain / static_cast<double>(pairs.size())},
                                  {"expressions", per},
                                  {"seconds", seconds_since(t)}};
    summary[to_string(m)] = mean;
  }
  for (size_t k = 0; k < pairs.size(); ++k) {
    std::printf("%-18s", source.expressions.names[pairs[k].first].c_str());
    for (double e : table[k]) std::printf(" %20.3f", e);
    std::printf("\n");
  }
  std::printf("%-18s", "mean");
  for (CloneMethod m : methods) std::printf(" %20.3f", summary[to_string(m)].get<double>());
  std::printf("\n");

  if (!args.picture.empty()) {
    if (picture_deltas.empty()) throw std::runtime_error("--picture needs the grbf method");
    std::vector<Points> authored;
    for (const auto& [i, j] : pairs) authored.push_back(target.expressions.deltas[j]);
    write_png(vstack({render_row(target.neutral, target.texture, authored, 110),
                      render_row(target.neutral, target.texture, picture_deltas, 110)}),
              args.picture);
    std::printf("eval-clone: wrote %s (top: authored, bottom: cloned by grbf)\n", args.picture.c_str());
  }

  nlohmann::json report = {{"source", source.name},
                           {"target", target.name},
                           {"source_vertices", source.vertex_count()},
                           {"target_vertices", target.vertex_count()},
                           {"expressions", static_cast<int>(pairs.size())},
                           {"optimize", options.remesh.optimize},
                           {"relative_error", summary},
                           {"methods", methods_json},
                           {"seconds_remesh", cloner.remesh().seconds_total},
                           {"seconds_setup", seconds_setup},
                           {"seconds_command", seconds_since(start)}};
  if (!args.report.empty()) write_report(report, args.report);
}

}  // namespace

void add_eval_clone_command(CLI::App& app) {
  auto args = std::make_shared<EvalCloneArgs>();
  CLI::App* cmd = app.add_subcommand(
      "eval-clone",
      "Clone one set's expressions onto another's neutral and compare with its authored morphs");
  cmd->add_option("--source", args->source, "source set: a jeeliz name (faceCustom11_v0) or folder")
      ->required();
  cmd->add_option("--target", args->target, "target set with the same expressions (boy, lapin, ...)")
      ->required();
  cmd->add_option("--report", args->report, "JSON report to write");
  cmd->add_option("--methods", args->methods,
                  "methods to evaluate (default: grbf deformation_transfer naive)");
  cmd->add_option("--picture", args->picture, "PNG: authored (top) and grbf-cloned (bottom) expressions");
  cmd->add_flag("--no-optimize", args->no_optimize,
                "correspond through the G-RBF stage only (M0' without the mesh optimization)");
  cmd->add_option("--data", args->data, "data folder (default: $TOONFACE_DATA or ../shared/data)");
  cmd->callback([args] { run_eval_clone(*args); });
}

}  // namespace toonface::cli
