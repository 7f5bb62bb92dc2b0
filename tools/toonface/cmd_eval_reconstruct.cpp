// toonface eval-reconstruct: the PCA face fit (paper Eq. 10) on synthetic photos whose truth is known:
// random identities of the rig's identity space (not the PCA's training heads), random poses, the 68
// landmarks projected by a pinhole camera with a 200 px wide face and N(0, 1 px) noise.
#include "commands.h"
#include "common.h"
#include "head_models.h"

#include <avatar/builtin.h>
#include <avatar/pca_model.h>
#include <tracking/pca_fit.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>

namespace toonface::cli {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

struct EvalReconstructArgs {
  std::string model = "ict", report, data, pca;
  int n = 100, heads = 500, modes = 0, seed = 1;
  double variance = 0.99, noise = 1.0, face_px = 200.0, yaw = 25.0, pitch = 10.0, roll = 5.0, sigma = 1.0;
  bool direct = false;
};

/// The face area: vertices of the mean head inside the outline of jaw (0-16) and brows (26..17) seen
/// from the front, and not behind the jaw points (ears, back of the head).
std::vector<int> face_area(const PcaModel& model) {
  const Points mean = reconstruct(model, Eigen::VectorXd());
  std::vector<Eigen::Vector2d> outline;
  double zmin = 1e300;
  auto add = [&](int j) {
    const Eigen::RowVector3d p = mean.row(model.landmarks[j]);
    outline.emplace_back(p.x(), p.y());
    zmin = std::min(zmin, p.z());
  };
  for (int j = 0; j <= 16; ++j) add(j);
  for (int j = 26; j >= 17; --j) add(j);
  const double width = (outline[16] - outline[0]).norm();
  std::vector<int> area;
  for (int v = 0; v < mean.rows(); ++v) {
    const double x = mean(v, 0), y = mean(v, 1);
    if (mean(v, 2) < zmin - 0.1 * width) continue;
    bool inside = false;  // even-odd rule
    for (size_t i = 0, j = outline.size() - 1; i < outline.size(); j = i++)
      if ((outline[i].y() > y) != (outline[j].y() > y) &&
          x < (outline[j].x() - outline[i].x()) * (y - outline[i].y()) / (outline[j].y() - outline[i].y()) +
                  outline[i].x())
        inside = !inside;
    if (inside) area.push_back(v);
  }
  return area;
}

double rms_over(const Points& a, const Points& b, const std::vector<int>& vertices) {
  double sum = 0.0;
  for (int v : vertices) sum += (a.row(v) - b.row(v)).squaredNorm();
  return std::sqrt(sum / std::max<size_t>(vertices.size(), 1));
}

void run_eval_reconstruct(const EvalReconstructArgs& args) {
  const auto start = std::chrono::steady_clock::now();
  if (args.n < 1) throw std::invalid_argument("--n must be at least 1, got " + std::to_string(args.n));
  if (args.heads < 2)
    throw std::invalid_argument("--heads must be at least 2, got " + std::to_string(args.heads));
  const BlendshapeRig rig = identity_rig(args.model, args.data);
  PcaModel model;
  std::string model_source;
  if (!args.pca.empty()) {
    model = load_pca(args.pca);
    model_source = args.pca;
    if (model.vertex_count() != rig.vertex_count())
      throw std::runtime_error("PCA model '" + args.pca + "' has " + std::to_string(model.vertex_count()) +
                               " vertices, the " + rig.name + " rig " + std::to_string(rig.vertex_count()));
    if (model.landmarks.empty()) model.landmarks = rig.neutral.features;
  } else if (args.direct) {
    model = direct_head_model(rig, args.variance);
    model_source = rig.name + " identity space (exact)";
  } else {
    // The paper's model: PCA of sampled heads (seeds 1..heads; the test identities use other seeds).
    model = build_pca(sample_heads(rig, args.heads, 1, "sampling heads"), args.variance);
    model.triangles = rig.neutral.triangles;
    model.landmarks = rig.neutral.features;
    model_source = "PCA of " + std::to_string(args.heads) + " " + rig.name + " heads";
  }
  const std::vector<int> area = face_area(model);
  // ICT and the built-in family are in centimetres.
  const double to_mm = 10.0;

  PcaFitOptions options;
  options.camera = Camera::webcam(640, 480);
  options.modes = args.modes;
  options.sigma_px = args.sigma;
  const PcaFitter fitter(model, options);

  std::mt19937 rng(static_cast<unsigned>(args.seed));
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> sym(-1.0, 1.0);
  const Eigen::VectorXd none = Eigen::VectorXd::Zero(rig.expressions.size());
  std::vector<double> rms, mean_rms, reproj, truth_px, ms, pose_deg;
  ProgressBar bar("eval-reconstruct " + args.model, args.n);
  for (int i = 0; i < args.n; ++i) {
    const Points truth = rig.evaluate(
        builtin_identity_coefficients(1'000'000 + static_cast<std::uint64_t>(args.seed) * 10'000 + i,
                                      rig.identities.size()),
        none);
    HeadPose pose;
    pose.rotation =
        head_rotation(args.yaw * sym(rng) * kDeg, args.pitch * sym(rng) * kDeg, args.roll * sym(rng) * kDeg);
    const double width = (truth.row(model.landmarks[16]) - truth.row(model.landmarks[0])).norm();
    const double z = options.camera.focal * width / args.face_px;
    pose.translation = {0.1 * width * sym(rng), 0.1 * width * sym(rng), z};
    PixelLandmarks clean, u;
    for (int j = 0; j < 68; ++j) {
      clean.row(j) = project(options.camera, pose, truth.row(model.landmarks[j]).transpose()).transpose();
      u.row(j) = clean.row(j) + args.noise * Eigen::RowVector2d(normal(rng), normal(rng));
    }
    const auto t0 = std::chrono::steady_clock::now();
    const PcaFit fit = fitter.fit(u);
    ms.push_back(1e3 * seconds_since(t0));
    const Points head = reconstruct(model, fit.coefficients);
    rms.push_back(to_mm * rms_over(head, truth, area));
    mean_rms.push_back(to_mm * rms_over(reconstruct(model, Eigen::VectorXd()), truth, area));
    reproj.push_back(fit.rms_px);
    const PixelLandmarks back = fitter.project(fit);
    truth_px.push_back(std::sqrt((back - clean).rowwise().squaredNorm().mean()));
    pose_deg.push_back(rotation_difference_deg(fit.pose.rotation, pose.rotation));
    bar.update(i + 1);
  }
  bar.finish();
  auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return s / static_cast<double>(v.size());
  };
  auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  nlohmann::json report = {{"model", args.model},
                           {"model_source", model_source},
                           {"modes", fitter.mode_count()},
                           {"kept_variance", model.kept_fraction(model.mode_count())},
                           {"n", args.n},
                           {"face_vertices", static_cast<int>(area.size())},
                           {"vertex_rms_mm", mean(rms)},
                           {"vertex_rms_mm_median", median(rms)},
                           {"mean_face_rms_mm", mean(mean_rms)},
                           {"ratio_to_mean_face", mean(rms) / mean(mean_rms)},
                           {"landmark_reprojection_px", mean(reproj)},
                           {"landmark_error_to_noise_free_px", mean(truth_px)},
                           {"pose_error_deg", mean(pose_deg)},
                           {"ms_per_fit", mean(ms)},
                           {"ms_per_fit_median", median(ms)},
                           {"noise_px", args.noise},
                           {"face_px", args.face_px},
                           {"yaw_deg", args.yaw},
                           {"pitch_deg", args.pitch},
                           {"roll_deg", args.roll},
                           {"sigma_px", args.sigma},
                           {"seconds", seconds_since(start)}};
  if (!args.report.empty()) write_report(report, args.report);
  std::printf(
      "eval-reconstruct %s (%s, %d modes): vertex RMS %.3f mm (mean face %.3f mm, ratio %.2f), "
      "reprojection %.3f px, pose %.2f deg, %.2f ms per fit\n",
      args.model.c_str(), model_source.c_str(), fitter.mode_count(), mean(rms), mean(mean_rms),
      mean(rms) / mean(mean_rms), mean(reproj), mean(pose_deg), mean(ms));
}

}  // namespace

void add_eval_reconstruct_command(CLI::App& app) {
  auto args = std::make_shared<EvalReconstructArgs>();
  CLI::App* cmd = app.add_subcommand(
      "eval-reconstruct", "Evaluate the PCA face fit (paper Eq. 10) on synthetic landmarks of known heads");
  cmd->add_option("--model", args->model, "ict or builtin")->check(CLI::IsMember({"ict", "builtin"}));
  cmd->add_option("--n", args->n, "How many random identities (default 100)");
  cmd->add_option("--report", args->report, "Write a JSON report")->required();
  cmd->add_option("--heads", args->heads, "Heads sampled for the PCA (default 500)");
  cmd->add_option("--variance", args->variance, "Variance the PCA keeps (default 0.99)")
      ->check(CLI::Range(1e-6, 1.0));
  cmd->add_flag("--direct", args->direct, "Use the exact model of the identity space instead of sampling");
  cmd->add_option("--pca", args->pca, "Use this PCA model file (from build-pca) instead");
  cmd->add_option("--modes", args->modes, "Modes fitted (0 = all kept)");
  cmd->add_option("--sigma", args->sigma, "Landmark sigma of the prior, px (default 1)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--noise", args->noise, "Landmark noise, px (default 1)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--face-px", args->face_px, "Face width in pixels (default 200)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--yaw", args->yaw, "Max |yaw|, degrees (default 25)");
  cmd->add_option("--pitch", args->pitch, "Max |pitch|, degrees (default 10)");
  cmd->add_option("--roll", args->roll, "Max |roll|, degrees (default 5)");
  cmd->add_option("--seed", args->seed, "Random seed (default 1)");
  cmd->add_option("--data", args->data, "Data folder (default: $TOONFACE_DATA, then ../shared/data)");
  cmd->callback([args] { run_eval_reconstruct(*args); });
}

}  // namespace toonface::cli
