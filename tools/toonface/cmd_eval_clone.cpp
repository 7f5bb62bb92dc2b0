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
  std::string source, target, report, data, picture, motion_picture, correspondence_picture;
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

/// The view of a mesh framed on its landmarks.
PreviewView face_view(const Mesh& neutral, int size) {
  BoundingBox face;
  Points lm(static_cast<Eigen::Index>(neutral.features.size()), 3);
  for (size_t k = 0; k < neutral.features.size(); ++k)
    lm.row(static_cast<Eigen::Index>(k)) = neutral.positions.row(neutral.features[k]);
  face = bounding_box(lm);
  const Eigen::Vector3d c = face.center();
  face.min = c + 1.35 * (face.min - c);
  face.max = c + 1.35 * (face.max - c);
  return PreviewView::framing(face, size, size);
}

/// The mesh shaded with one RGB colour (0-255) per vertex, interpolated over the triangles.
Image render_colored(const Mesh& mesh, const PreviewView& view, const Points& colors) {
  Preview p = render_preview(mesh, view);
  for (size_t i = 0; i < p.triangle.size(); ++i) {
    const int t = p.triangle[i];
    if (t < 0) continue;
    Eigen::RowVector3d c = Eigen::RowVector3d::Zero();
    for (int k = 0; k < 3; ++k) c += p.barycentric[i][k] * colors.row(mesh.triangles(t, k));
    std::uint8_t* px = &p.image.rgba[i * 4];
    const double shade = 0.45 + 0.55 * px[0] / 255.0;  // the renderer's grey shading
    for (int k = 0; k < 3; ++k) px[k] = static_cast<std::uint8_t>(std::clamp(c[k] * shade, 0.0, 255.0));
  }
  return p.image;
}

/// Grey with red where the displacement is large (|d| / \p top, clamped to 1).
Points heat_colors(const Points& delta, double top) {
  Points c(delta.rows(), 3);
  for (Eigen::Index v = 0; v < delta.rows(); ++v) {
    const double a = top > 0 ? std::min(1.0, delta.row(v).norm() / top) : 0.0;
    c.row(v) << 215 + 40 * a, 215 * (1 - a), 215 * (1 - a);
  }
  return c;
}

/// Colours of the face's regions, by the nearest landmark group within a radius (relative to the face's
/// size): brows, nose, eyes, outer and inner lips, jaw line; grey elsewhere.
Points region_colors(const Mesh& mesh) {
  struct Group {
    int first, last;
    double radius;
    Eigen::RowVector3d color;
  };
  const Group groups[] = {{17, 21, 0.10, {255, 200, 0}}, {22, 26, 0.10, {255, 120, 0}},
                          {27, 35, 0.08, {0, 200, 0}},   {36, 41, 0.08, {0, 120, 255}},
                          {42, 47, 0.08, {160, 0, 255}}, {48, 59, 0.06, {255, 0, 0}},
                          {60, 67, 0.04, {255, 0, 200}}, {0, 16, 0.08, {0, 220, 220}}};
  Points marks(static_cast<Eigen::Index>(mesh.features.size()), 3);
  for (size_t k = 0; k < mesh.features.size(); ++k)
    marks.row(static_cast<Eigen::Index>(k)) = mesh.positions.row(mesh.features[k]);
  const Eigen::RowVector3d centre = marks.colwise().mean();
  const double size = std::sqrt((marks.rowwise() - centre).rowwise().squaredNorm().mean());
  Points c(mesh.vertex_count(), 3);
  for (int v = 0; v < mesh.vertex_count(); ++v) {
    c.row(v) << 235, 235, 235;
    double best = 1;
    for (const Group& g : groups)
      for (int k = g.first; k <= g.last && k < marks.rows(); ++k) {
        const double d = (mesh.positions.row(v) - marks.row(k)).norm() / (g.radius * size);
        if (d < best) best = d, c.row(v) = g.color;
      }
  }
  return c;
}

/// The landmarks as small black dots.
void draw_landmarks(Image& image, const Mesh& mesh, const PreviewView& view) {
  for (int f : mesh.features) {
    const Eigen::Vector3d q = view.project(mesh.positions.row(f).transpose());
    draw_dot(image, q.x(), q.y(), 1.5, {0, 0, 0});
  }
}

/// One row of the picture: the target mesh with each displacement, framed on the face.
Image render_row(const Mesh& neutral, const Image& texture, const std::vector<Points>& deltas, int size) {
  const PreviewView view = face_view(neutral, size);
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
  std::vector<std::vector<double>> table(pairs.size()), cosines(pairs.size());
  for (CloneMethod m : methods) {
    const auto t = std::chrono::steady_clock::now();
    nlohmann::json per = nlohmann::json::object();
    double sum = 0, sum_gain = 0, sum_cosine = 0;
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
      // The angle between the two motions over all vertices, blind to their amplitudes.
      const double norms = std::sqrt(cc) * authored.norm();
      const double cosine = norms > 0 ? (cloned.array() * authored.array()).sum() / norms : 0.0;
      per[target.expressions.names[j]] = {{"relative_error", err}, {"relative_error_best_gain", err_gain},
                                          {"cosine", cosine},      {"best_gain", gain},
                                          {"rms_authored", denom}, {"rms_cloned", rms(cloned)}};
      sum_gain += err_gain;
      sum_cosine += cosine;
      sum += err;
      table[k].push_back(err);
      cosines[k].push_back(cosine);
      if (m == CloneMethod::grbf) picture_deltas.push_back(cloned);
    }
    const double mean = sum / static_cast<double>(pairs.size());
    methods_json[to_string(m)] = {{"relative_error", mean},
                                  {"relative_error_best_gain", sum_gain / static_cast<double>(pairs.size())},
                                  {"cosine", sum_cosine / static_cast<double>(pairs.size())},
                                  {"expressions", per},
                                  {"seconds", seconds_since(t)}};
    summary[to_string(m)] = mean;
  }
  for (size_t k = 0; k < pairs.size(); ++k) {
    std::printf("%-18s", source.expressions.names[pairs[k].first].c_str());
    for (double e : table[k]) std::printf(" %20.3f", e);
    std::printf("   cosine");
    for (double c : cosines[k]) std::printf(" %+.3f", c);
    std::printf("\n");
  }
  std::printf("%-18s", "mean");
  for (CloneMethod m : methods) std::printf(" %20.3f", summary[to_string(m)].get<double>());
  std::printf("\n");

  if (!args.picture.empty()) {
    if (picture_deltas.empty()) throw std::runtime_error("--picture needs the grbf method");
    std::vector<Points> own, authored;
    for (const auto& [i, j] : pairs) {
      own.push_back(source.expressions.deltas[i]);
      authored.push_back(target.expressions.deltas[j]);
    }
    write_png(vstack({render_row(source.neutral, source.texture, own, 110),
                      render_row(target.neutral, target.texture, authored, 110),
                      render_row(target.neutral, target.texture, picture_deltas, 110)}),
              args.picture);
    std::printf(
        "eval-clone: wrote %s (top: the source's own, middle: the target's authored, bottom: cloned "
        "by grbf)\n",
        args.picture.c_str());
  }

  if (!args.motion_picture.empty()) {
    if (picture_deltas.empty()) throw std::runtime_error("--motion-picture needs the grbf method");
    const PreviewView sv = face_view(source.neutral, 110), tv = face_view(target.neutral, 110);
    std::vector<Image> own, authored, cloned;
    for (size_t k = 0; k < pairs.size(); ++k) {
      const Points& s = source.expressions.deltas[pairs[k].first];
      const Points& a = target.expressions.deltas[pairs[k].second];
      // Authored and cloned on one scale, so that their strengths compare.
      const double top =
          std::max(a.rowwise().norm().maxCoeff(), picture_deltas[k].rowwise().norm().maxCoeff());
      own.push_back(render_colored(source.neutral, sv, heat_colors(s, s.rowwise().norm().maxCoeff())));
      authored.push_back(render_colored(target.neutral, tv, heat_colors(a, top)));
      cloned.push_back(render_colored(target.neutral, tv, heat_colors(picture_deltas[k], top)));
    }
    write_png(vstack({hstack(own, 2), hstack(authored, 2), hstack(cloned, 2)}), args.motion_picture);
    std::printf(
        "eval-clone: wrote %s (|displacement|: the source's own, the target's authored, cloned by "
        "grbf)\n",
        args.motion_picture.c_str());
  }
  if (!args.correspondence_picture.empty()) {
    // The source's face regions, on M0' and carried to the target's own vertices by transfer() (the
    // correspondence every method uses); black dots: each mesh's own landmarks.
    const Points colors = region_colors(source.neutral);
    const PreviewView sv = face_view(source.neutral, 300), tv = face_view(target.neutral, 300);
    Image on_source = render_colored(source.neutral, sv, colors);
    draw_landmarks(on_source, source.neutral, sv);
    Image on_remeshed = render_colored(cloner.remesh().result, tv, colors);
    Image on_target = render_colored(target.neutral, tv, cloner.transfer(colors));
    draw_landmarks(on_target, target.neutral, tv);
    write_png(hstack({on_source, on_remeshed, on_target}), args.correspondence_picture);
    std::printf("eval-clone: wrote %s (the source's face regions on the source, on M0', on the target)\n",
                args.correspondence_picture.c_str());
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
  cmd->add_option(
      "--picture", args->picture,
      "PNG: the source's expressions (top), the target's authored (middle), grbf-cloned (bottom)");
  cmd->add_option("--motion-picture", args->motion_picture,
                  "PNG: displacement size of the source's expressions, the target's authored, grbf-cloned");
  cmd->add_option("--correspondence-picture", args->correspondence_picture,
                  "PNG: the source's face regions on the source, on M0' and carried to the target");
  cmd->add_flag("--no-optimize", args->no_optimize,
                "correspond through the G-RBF stage only (M0' without the mesh optimization)");
  cmd->add_option("--data", args->data, "data folder (default: $TOONFACE_DATA or ../shared/data)");
  cmd->callback([args] { run_eval_clone(*args); });
}

}  // namespace toonface::cli
