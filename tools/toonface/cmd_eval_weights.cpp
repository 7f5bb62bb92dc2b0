// toonface eval-weights --rig ict|builtin --n N --report R.json [--seed S]
//
// Synthetic check of the weights/pose solver (issue 4): N random identities; for each, calibration
// on 10 neutral frames at random poses, then 20 frames with 0-4 random active expressions at random
// poses (yaw +-30, pitch +-20, roll +-15 degrees), landmarks projected with a webcam camera for a
// 200 px wide face and perturbed by N(0, 1 px) noise, solved frame by frame.
#include "blink_flags.h"
#include "commands.h"
#include "common.h"

#include <avatar/builtin.h>
#include <avatar/rig.h>
#include <tracking/expression_tracker.h>
#include <tracking/eye_openness.h>
#include <tracking/eye_openness_model.h>
#include <tracking/face_detector.h>
#include <tracking/filter_metrics.h>
#include <tracking/landmark_tracker.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <numeric>
#include <random>

namespace toonface::cli {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

const std::vector<std::string> kMainExpressions = {
    "jawOpen",       "mouthSmile_L",  "mouthSmile_R", "browInnerUp_L", "browInnerUp_R",
    "browOuterUp_L", "browOuterUp_R", "browDown_L",   "browDown_R",    "eyeBlink_L",
    "eyeBlink_R",    "mouthFunnel",   "mouthPucker"};

double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = p * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const auto hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

BlendshapeRig load_rig(const std::string& which, const std::string& data_flag) {
  if (which == "builtin") return builtin_human_rig(0);
  const auto data = find_data_dir(data_flag);
  if (!data)
    throw std::runtime_error(
        "--rig ict needs ../shared/data/meshes/ict-facekit (or --data / $TOONFACE_DATA); "
        "use --rig builtin without data");
  return load_ict_pack(*data + "/meshes/ict-facekit");
}

// One eye's patch, enlarged, with the tracker's six eye points (red: lids, green: corners) and the
// measured openness (EyeOpenness scale) in its corner.
cv::Mat eye_crop(const cv::Mat& image, const Landmarks& landmarks, bool left_eye, double openness) {
  constexpr int kZoom = 3;
  cv::Matx23f to_image;
  const cv::Mat patch = eye_patch(image, landmarks, left_eye, 32, &to_image);
  cv::Mat big, colour;
  cv::resize(patch, big, cv::Size(), kZoom, kZoom, cv::INTER_NEAREST);
  cv::cvtColor(big, colour, cv::COLOR_GRAY2BGR);
  cv::Matx23f to_patch;
  cv::invertAffineTransform(to_image, to_patch);
  const int o = left_eye ? 42 : 36;
  for (int k = 0; k < 6; ++k) {
    const cv::Point2f p(landmarks(o + k, 0), landmarks(o + k, 1));
    const cv::Point2f q(to_patch(0, 0) * p.x + to_patch(0, 1) * p.y + to_patch(0, 2),
                        to_patch(1, 0) * p.x + to_patch(1, 1) * p.y + to_patch(1, 2));
    cv::circle(colour, (q + cv::Point2f(0.5f, 0.5f)) * kZoom, 2,
               k == 0 || k == 3 ? cv::Scalar(0, 200, 0) : cv::Scalar(0, 0, 255), cv::FILLED);
  }
  char label[16];
  std::snprintf(label, sizeof label, "%.2f", openness);
  cv::putText(colour, label, cv::Point(3, 14), cv::FONT_HERSHEY_PLAIN, 1.0, cv::Scalar(0, 255, 255), 1);
  cv::rectangle(colour, cv::Rect(0, 0, colour.cols, colour.rows), cv::Scalar(255, 255, 255));
  return colour;
}

}  // namespace

void add_eval_weights_command(CLI::App& app) {
  struct Args {
    std::string rig = "ict", report, data, blink = "solver";
    int n = 20;
    unsigned seed = 1;
    int calibration = 10, frames = 20;
    double noise = 1.0, face_px = 200.0;
    bool oracle_identity = false;
    WeightsSolverOptions solver;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("eval-weights",
                                     "Measure the blendshape weights and head pose solver on "
                                     "synthetic landmarks of random faces");
  cmd->add_option("--rig", args->rig, "ict (ICT-FaceKit from the data folder) or builtin")
      ->check(CLI::IsMember({"ict", "builtin"}));
  cmd->add_option("--n", args->n, "number of random identities")->check(CLI::PositiveNumber);
  cmd->add_option("--report", args->report, "JSON report to write")->required();
  cmd->add_option("--seed", args->seed, "random seed");
  cmd->add_option("--data", args->data, "data folder (default $TOONFACE_DATA or ../shared/data)");
  cmd->add_option("--blink", args->blink, "eyeBlink from the solver (default) or from the eye aspect ratio")
      ->check(CLI::IsMember({"solver", "ear"}));
  cmd->add_option("--noise", args->noise, "landmark noise sigma in pixels")->check(CLI::NonNegativeNumber);
  cmd->add_option("--calibration-frames", args->calibration,
                  "neutral frames per identity (0: no calibration)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--iterations", args->solver.iterations, "joint Gauss-Newton steps per frame");
  cmd->add_option("--l1", args->solver.l1, "L1 prior on the weights (px^2)");
  cmd->add_option("--l2", args->solver.l2, "L2 prior on the weights (px^2)");
  cmd->add_option("--jaw-weight", args->solver.jaw_weight, "residual weight of the jaw contour points");
  cmd->add_flag("--oracle-identity", args->oracle_identity,
                "give the solver the true identity (isolates the expression solve from identity fitting)");
  cmd->callback([args] {
    const BlendshapeRig rig = load_rig(args->rig, args->data);
    const Camera camera = Camera::webcam(640, 480);
    ExpressionTrackerOptions options;
    options.solver = args->solver;
    options.solver.camera = camera;
    options.calibration_frames = args->calibration;
    options.ear_blink = args->blink == "ear";
    // Ground truth: a solver on the same rig only used to project (it holds the true identity).
    WeightsSolver truth(rig, options.solver);
    const int k_count = truth.expression_count();
    std::vector<int> main_index;
    for (const auto& name : kMainExpressions)
      if (int k = truth.find(name); k >= 0) main_index.push_back(k);

    std::mt19937 rng(args->seed);
    std::normal_distribution<double> normal(0.0, 1.0);
    std::uniform_real_distribution<double> sym(-1.0, 1.0), unit(0.0, 1.0);
    std::uniform_int_distribution<int> active_count(0, 4), pick(0, k_count - 1);
    auto random_pose = [&](double face_width) {
      HeadPose pose;
      pose.rotation = head_rotation(30 * sym(rng) * kDeg, 20 * sym(rng) * kDeg, 15 * sym(rng) * kDeg);
      const double z = camera.focal * face_width / args->face_px;
      pose.translation = {0.1 * face_width * sym(rng), 0.1 * face_width * sym(rng), z};
      return pose;
    };
    auto observe = [&](const HeadPose& pose, const Eigen::VectorXd& w) {
      PixelLandmarks u = truth.project(pose, w);
      for (int j = 0; j < 68; ++j) u.row(j) += args->noise * Eigen::RowVector2d(normal(rng), normal(rng));
      return u;
    };

    double abs_sum = 0.0, abs_sum_main = 0.0, zero_sum_main = 0.0, active_sum_main = 0.0;
    long count = 0, count_main = 0, count_active_main = 0;
    std::vector<double> pose_errors, wall_ms, cpu_ms, calib_ms;
    std::vector<double> per_main_sum(main_index.size(), 0.0);
    ProgressBar bar("eval-weights " + args->rig, args->n);
    for (int person = 0; person < args->n; ++person) {
      Eigen::VectorXd alpha(truth.identity_count());
      for (int k = 0; k < alpha.size(); ++k) alpha[k] = normal(rng);
      truth.set_identity(alpha);
      const Eigen::VectorXd zero = Eigen::VectorXd::Zero(k_count);
      const RigLandmarks x0 = truth.landmarks_3d(zero);
      const double face_width = (x0.row(16) - x0.row(0)).norm();
      ExpressionTrackerOptions person_options = options;
      if (args->oracle_identity) person_options.fit_identity = false;
      ExpressionTracker tracker(rig, person_options);
      if (args->oracle_identity) tracker.set_identity(alpha);
      double time_s = 0.0;
      const auto calib_start = std::chrono::steady_clock::now();
      for (int f = 0; f < args->calibration; ++f, time_s += 1.0 / 30)
        tracker.update(observe(random_pose(face_width), zero), time_s);
      calib_ms.push_back(1e3 * seconds_since(calib_start));
      for (int f = 0; f < args->frames; ++f, time_s += 1.0 / 30) {
        Eigen::VectorXd w = Eigen::VectorXd::Zero(k_count);
        const int active = active_count(rng);
        for (int a = 0; a < active; ++a) w[pick(rng)] = unit(rng);
        const HeadPose pose = random_pose(face_width);
        const PixelLandmarks u = observe(pose, w);
        const auto wall0 = std::chrono::steady_clock::now();
        const double cpu0 = thread_cpu_seconds();
        const ExpressionFrame out = tracker.update(u, time_s);
        cpu_ms.push_back(1e3 * (thread_cpu_seconds() - cpu0));
        wall_ms.push_back(1e3 * seconds_since(wall0));
        const Eigen::VectorXd err = (out.weights - w).cwiseAbs();
        abs_sum += err.sum();
        count += k_count;
        for (std::size_t m = 0; m < main_index.size(); ++m) {
          abs_sum_main += err[main_index[m]];
          per_main_sum[m] += err[main_index[m]];
          zero_sum_main += w[main_index[m]];
          if (w[main_index[m]] > 0) {
            active_sum_main += err[main_index[m]];
            ++count_active_main;
          }
        }
        count_main += static_cast<long>(main_index.size());
        pose_errors.push_back(rotation_difference_deg(out.pose.rotation, pose.rotation));
      }
      bar.update(person + 1);
    }
    bar.finish();

    nlohmann::json per_main;
    for (std::size_t m = 0; m < main_index.size(); ++m)
      per_main[truth.expression_names()[static_cast<std::size_t>(main_index[m])]] =
          per_main_sum[m] / (static_cast<double>(args->n) * args->frames);
    const double pose_mean =
        std::accumulate(pose_errors.begin(), pose_errors.end(), 0.0) / pose_errors.size();
    nlohmann::json report = {
        {"rig", args->rig},
        {"n", args->n},
        {"seed", args->seed},
        {"frames_solved", static_cast<long>(pose_errors.size())},
        {"expressions", k_count},
        {"blink", args->blink},
        {"calibration_frames", args->calibration},
        {"oracle_identity", args->oracle_identity},
        {"noise_px", args->noise},
        {"face_px", args->face_px},
        {"focal_px", camera.focal},
        {"weights_mae", abs_sum / std::max(count, 1L)},
        {"weights_mae_main", abs_sum_main / std::max(count_main, 1L)},
        {"weights_mae_main_per_expression", per_main},
        // What answering 0 for everything would score, and the error where the truth is active.
        {"weights_mae_main_zero_baseline", zero_sum_main / std::max(count_main, 1L)},
        {"weights_mae_main_active", active_sum_main / std::max(count_active_main, 1L)},
        {"pose_error_deg", pose_mean},
        {"pose_error_deg_median", percentile(pose_errors, 0.5)},
        {"pose_error_deg_p95", percentile(pose_errors, 0.95)},
        {"ms_per_solve_median", percentile(wall_ms, 0.5)},
        {"ms_per_solve_p95", percentile(wall_ms, 0.95)},
        {"ms_per_solve_cpu_median", percentile(cpu_ms, 0.5)},
        {"ms_calibration_median", percentile(calib_ms, 0.5)},
    };
    write_report(report, args->report);
    std::printf(
        "weights_mae %.4f  weights_mae_main %.4f (active %.4f, zero baseline %.4f)  pose_error_deg %.3f  "
        "ms_per_solve_median %.3f (cpu %.3f)\n",
        report["weights_mae"].get<double>(), report["weights_mae_main"].get<double>(),
        report["weights_mae_main_active"].get<double>(),
        report["weights_mae_main_zero_baseline"].get<double>(), pose_mean,
        report["ms_per_solve_median"].get<double>(), report["ms_per_solve_cpu_median"].get<double>());
  });

  // toonface eval-weights-yale --tracker asm|dlib --report R.json: the Yale Face Database check of
  // issue 4: per subject, calibrate on `normal`, then happy must smile more, surprised must open the
  // jaw or raise the inner brows more, and wink must show a left/right blink asymmetry.
  struct YaleArgs {
    std::string tracker = "asm", rig = "ict", report, data, model, eye_crops, eye_measure = "model",
                eye_model, eye_placement = "own";
    double wink_asymmetry = 0.3;
    bool eye_openness = true;
    BlinkOptions blink;
  };
  auto yale = std::make_shared<YaleArgs>();
  CLI::App* ycmd = app.add_subcommand("eval-weights-yale",
                                      "Check expression weights on the Yale faces "
                                      "(happy/surprised/wink against normal)");
  ycmd->add_option("--tracker", yale->tracker, "landmark tracker: asm or dlib")
      ->check(CLI::IsMember({"asm", "dlib"}));
  ycmd->add_option("--rig", yale->rig, "ict or builtin")->check(CLI::IsMember({"ict", "builtin"}));
  ycmd->add_option("--model", yale->model, "tracker model file (default: the tracker's own)");
  ycmd->add_option("--report", yale->report, "JSON report to write")->required();
  ycmd->add_option("--data", yale->data, "data folder (default $TOONFACE_DATA or ../shared/data)");
  add_blink_flags(*ycmd, yale->blink);
  ycmd->add_option("--eye-openness", yale->eye_openness,
                   "blinks also from the eye openness seen in the image (default true; false: EAR only)");
  ycmd->add_option("--eye-measure", yale->eye_measure,
                   "the image's eye openness: model (the learned eyes.tfeye) or templates (similarity to "
                   "the eye in `normal`)")
      ->check(CLI::IsMember({"model", "templates"}));
  ycmd->add_option("--eye-model", yale->eye_model,
                   "eye-openness model (default: tracking/models/eyes.tfeye)");
  ycmd->add_option("--eye-placement", yale->eye_placement,
                   "where the model's eye patches sit: own (the tracker's eye corners, as replay and live), "
                   "face (from the rest of the face) or both (averaged)")
      ->check(CLI::IsMember({"own", "face", "both"}));
  ycmd->add_option("--eye-crops", yale->eye_crops,
                   "write a PNG of the eye patches (normal and wink, both eyes) with the tracked eye points");
  ycmd->add_option("--wink-asymmetry", yale->wink_asymmetry,
                   "|eyeBlink_L - eyeBlink_R| that counts as a wink");
  ycmd->callback([yale] {
    const EyeOpennessModel eye_model =
        EyeOpennessModel::load(yale->eye_model.empty() ? default_eye_model_path() : yale->eye_model);
    const EyePlacement placement = yale->eye_placement == "both"   ? EyePlacement::both
                                   : yale->eye_placement == "face" ? EyePlacement::face
                                                                   : EyePlacement::own;
    const auto data = find_data_dir(yale->data);
    if (!data) throw std::runtime_error("eval-weights-yale needs ../shared/data/faces/yale (or --data)");
    const std::string folder = *data + "/faces/yale";
    if (!std::filesystem::is_directory(folder)) throw std::runtime_error("no Yale folder '" + folder + "'");
    const BlendshapeRig rig = load_rig(yale->rig, yale->data);
    std::unique_ptr<LandmarkFitter> fitter = make_landmark_fitter(yale->tracker, yale->model);
    std::unique_ptr<FaceDetector> detector = make_face_detector("dlib");
    std::vector<cv::Mat> crop_rows;  // --eye-crops: per subject, normal and wink, both eyes
    cv::Mat last_image;
    Landmarks last_landmarks;
    auto landmarks_of = [&](const std::string& path) -> std::optional<PixelLandmarks> {
      const cv::Mat image = cv::imread(path, cv::IMREAD_GRAYSCALE);
      if (image.empty()) return std::nullopt;
      const auto boxes = detector->detect(image);
      if (boxes.empty()) return std::nullopt;
      const FitResult fit = fitter->fit(image, boxes.front());
      if (fit.quality < fitter->lost_quality()) return std::nullopt;
      last_image = image;
      last_landmarks = fit.landmarks;
      return PixelLandmarks(fit.landmarks.cast<double>());
    };
    auto openness_of = [&eye_model, placement](const cv::Mat& image, const Landmarks& u,
                                               const EyeTemplates& t) {
      const EyeOpenness similar = t.measure(image, u), learned = eye_model.measure(image, u, placement);
      const EyeOpenness gap = eye_model.measure_raw(image, u, placement);
      return nlohmann::json{{"dark_run_left", eye_openness(image, u, true)},
                            {"dark_run_right", eye_openness(image, u, false)},
                            {"template_left", similar.left},
                            {"template_right", similar.right},
                            {"model_left", learned.left},
                            {"model_right", learned.right},
                            {"model_gap_left", gap.left},
                            {"model_gap_right", gap.right}};
    };
    ExpressionTrackerOptions options;
    options.solver.camera = Camera::webcam(320, 243);
    options.calibration_frames = 0;
    options.ear_blink = true;
    options.blink = yale->blink;
    nlohmann::json subjects = nlohmann::json::array();
    int wink_left = 0, wink_relative = 0, wink_correct = 0;
    int happy_ok = 0, happy_n = 0, surprised_ok = 0, surprised_n = 0, wink_ok = 0, wink_n = 0;
    for (int id = 1; id <= 15; ++id) {
      char name[32];
      std::snprintf(name, sizeof name, "subject%02d", id);
      const auto normal = landmarks_of(folder + "/" + name + ".normal.png");
      const cv::Mat normal_image = last_image;
      const Landmarks normal_landmarks = last_landmarks;
      nlohmann::json entry = {{"subject", name}};
      if (!normal) {
        entry["error"] = "no face found in normal";
        subjects.push_back(entry);
        continue;
      }
      ExpressionTracker tracker(rig, options);
      // Eye openness: each eye's similarity to its open template from `normal` (1 on `normal` itself).
      EyeTemplates templates;
      templates.calibrate(normal_image, normal_landmarks);
      auto eyes_in = [&](const cv::Mat& image, const Landmarks& u) {
        return yale->eye_measure == "model" ? eye_model.measure(image, u, placement)
                                            : templates.measure(image, u);
      };
      if (yale->eye_openness)
        tracker.calibrate({*normal}, {eyes_in(normal_image, normal_landmarks)});
      else
        tracker.calibrate({*normal});
      // The weights of the last photo landmarks_of() fitted.
      auto weights_of = [&](const PixelLandmarks& u) {
        const EyeOpenness eyes = eyes_in(last_image, last_landmarks);
        const ExpressionFrame f = tracker.update(u, 0.0, yale->eye_openness ? &eyes : nullptr);
        auto w = [&](const char* n) {
          const int k = tracker.solver().find(n);
          return k >= 0 ? f.weights[k] : 0.0;
        };
        return nlohmann::json{{"mouthSmile", 0.5 * (w("mouthSmile_L") + w("mouthSmile_R"))},
                              {"jawOpen", w("jawOpen")},
                              {"browInnerUp", 0.5 * (w("browInnerUp_L") + w("browInnerUp_R"))},
                              {"eyeBlink_L", w("eyeBlink_L")},
                              {"eyeBlink_R", w("eyeBlink_R")},
                              {"eyeSquint_L", w("eyeSquint_L")},
                              {"eyeSquint_R", w("eyeSquint_R")},
                              {"cheekSquint_L", w("cheekSquint_L")},
                              {"cheekSquint_R", w("cheekSquint_R")}};
      };
      const nlohmann::json base = weights_of(*normal);  // last_* are still the normal photo's
      entry["normal"] = base;
      entry["normal_openness"] = openness_of(normal_image, normal_landmarks, templates);
      if (const auto u = landmarks_of(folder + "/" + name + ".happy.png")) {
        const nlohmann::json h = weights_of(*u);
        const bool ok = h["mouthSmile"].get<double>() > base["mouthSmile"].get<double>();
        entry["happy"] = h;
        entry["happy_ok"] = ok;
        ++happy_n;
        happy_ok += ok;
      }
      if (const auto u = landmarks_of(folder + "/" + name + ".surprised.png")) {
        const nlohmann::json h = weights_of(*u);
        const bool ok = h["jawOpen"].get<double>() > base["jawOpen"].get<double>() ||
                        h["browInnerUp"].get<double>() > base["browInnerUp"].get<double>();
        entry["surprised"] = h;
        entry["surprised_ok"] = ok;
        ++surprised_n;
        surprised_ok += ok;
      }
      if (landmarks_of(folder + "/" + name + ".sleepy.png"))
        entry["sleepy_openness"] = openness_of(last_image, last_landmarks, templates);
      const auto wink = landmarks_of(folder + "/" + name + ".wink.png");
      if (!yale->eye_crops.empty() && wink) {
        std::vector<cv::Mat> tiles;
        for (int which = 0; which < 2; ++which)
          for (bool left : {false, true}) {
            const cv::Mat& image = which ? last_image : normal_image;
            const Landmarks& u = which ? last_landmarks : normal_landmarks;
            const EyeOpenness seen = eyes_in(image, u);
            tiles.push_back(eye_crop(image, u, left, left ? seen.left : seen.right));
          }
        cv::Mat row;
        cv::hconcat(tiles, row);
        crop_rows.push_back(row);
      }
      if (const auto& u = wink) {
        const nlohmann::json h = weights_of(*u);
        const bool ok =
            std::abs(h["eyeBlink_L"].get<double>() - h["eyeBlink_R"].get<double>()) >= yale->wink_asymmetry;
        entry["wink"] = h;
        entry["wink_openness"] = openness_of(last_image, last_landmarks, templates);
        entry["wink_ok"] = ok;
        wink_left += h["eyeBlink_L"].get<double>() > h["eyeBlink_R"].get<double>();
        wink_correct += ok && h["eyeBlink_L"].get<double>() > h["eyeBlink_R"].get<double>();
        const double hi = std::max(h["eyeBlink_L"].get<double>(), h["eyeBlink_R"].get<double>());
        const double lo = std::min(h["eyeBlink_L"].get<double>(), h["eyeBlink_R"].get<double>());
        wink_relative += hi >= 0.1 && lo <= 0.75 * hi;
        ++wink_n;
        wink_ok += ok;
      }
      subjects.push_back(entry);
    }
    auto rate = [](int ok, int n) { return n > 0 ? static_cast<double>(ok) / n : 0.0; };
    const nlohmann::json report = {
        {"tracker", yale->tracker},
        {"rig", yale->rig},
        {"happy_smile_rate", rate(happy_ok, happy_n)},
        {"surprised_rate", rate(surprised_ok, surprised_n)},
        {"wink_rate", rate(wink_ok, wink_n)},
        // Left eye more closed than right (all Yale subjects wink the same eye),
        // and the closer eye at most 3/4 of the other's blink (>= 0.1).
        {"wink_left_more_closed_rate", rate(wink_left, wink_n)},
        {"wink_relative_rate", rate(wink_relative, wink_n)},
        // A wink (as wink_rate) of the eye the subjects wink: the left.
        {"wink_correct_eye_rate", rate(wink_correct, wink_n)},
        {"subjects_measured", {{"happy", happy_n}, {"surprised", surprised_n}, {"wink", wink_n}}},
        {"wink_asymmetry", yale->wink_asymmetry},
        {"blink_symmetric_band", yale->blink.symmetric_band},
        {"blink", blink_flags_json(yale->blink)},
        {"eye_openness", yale->eye_openness},
        {"eye_measure", yale->eye_openness ? yale->eye_measure : "none"},
        {"eye_placement", yale->eye_placement},
        {"subjects", subjects}};
    write_report(report, yale->report);
    if (!yale->eye_crops.empty() && !crop_rows.empty()) {
      cv::Mat mosaic;
      cv::vconcat(crop_rows, mosaic);
      if (!cv::imwrite(yale->eye_crops, mosaic))
        throw std::runtime_error("cannot write '" + yale->eye_crops + "'");
    }
    std::printf(
        "happy_smile_rate %.2f (%d)  surprised_rate %.2f (%d)  wink_rate %.2f (%d, the left eye %.2f)\n",
        rate(happy_ok, happy_n), happy_n, rate(surprised_ok, surprised_n), surprised_n, rate(wink_ok, wink_n),
        wink_n, rate(wink_correct, wink_n));
  });

  // toonface eval-weights-video VIDEO --report R.json: the weights of a real clip solved twice from the
  // same tracked landmarks, raw and through the One Euro weights filter; reports how much the filter
  // cuts the weights' jitter and how many frames it delays them (issue 4: on franck.webm it must halve
  // the jitter at <= 1 frame of added lag).
  struct VideoArgs {
    std::string video, tracker = "asm", rig = "ict", report, data, model;
    OneEuroParams filter = default_weights_filter();
    int calibration = 25;
    long max_frames = 0;
    BlinkOptions blink;
  };
  auto vargs = std::make_shared<VideoArgs>();
  CLI::App* vcmd = app.add_subcommand("eval-weights-video",
                                      "Measure the jitter and lag of the One Euro weights filter on a video");
  vcmd->add_option("video", vargs->video, "video file")->required();
  vcmd->add_option("--tracker", vargs->tracker, "landmark tracker: asm or dlib")
      ->check(CLI::IsMember({"asm", "dlib"}));
  vcmd->add_option("--rig", vargs->rig, "ict or builtin")->check(CLI::IsMember({"ict", "builtin"}));
  vcmd->add_option("--model", vargs->model, "tracker model file (default: the tracker's own)");
  vcmd->add_option("--report", vargs->report, "JSON report to write")->required();
  vcmd->add_option("--data", vargs->data, "data folder (default $TOONFACE_DATA or ../shared/data)");
  vcmd->add_option("--min-cutoff", vargs->filter.min_cutoff, "One Euro cutoff at rest (Hz)")
      ->check(CLI::PositiveNumber);
  vcmd->add_option("--beta", vargs->filter.beta, "One Euro cutoff increase per unit of speed")
      ->check(CLI::NonNegativeNumber);
  vcmd->add_option("--d-cutoff", vargs->filter.d_cutoff, "One Euro cutoff of the speed estimate (Hz)")
      ->check(CLI::PositiveNumber);
  vcmd->add_option("--calibration-frames", vargs->calibration, "frames calibrated on at the start (skipped)")
      ->check(CLI::NonNegativeNumber);
  vcmd->add_option("--max-frames", vargs->max_frames, "stop after this many frames (0: all)");
  add_blink_flags(*vcmd, vargs->blink);
  vcmd->callback([vargs] {
    cv::VideoCapture video;
    if (std::filesystem::is_regular_file(vargs->video)) video.open(vargs->video);
    if (!video.isOpened()) throw std::runtime_error("cannot open video '" + vargs->video + "'");
    double fps = video.get(cv::CAP_PROP_FPS);
    if (!(fps > 1 && fps < 1000)) fps = 25.0;
    const BlendshapeRig rig = load_rig(vargs->rig, vargs->data);
    LandmarkTracker landmarks(make_landmark_fitter(vargs->tracker, vargs->model), make_face_detector("dlib"));
    const EyeOpennessModel eye_model = EyeOpennessModel::load(default_eye_model_path());
    ExpressionTrackerOptions options;
    options.solver.camera = Camera::webcam(static_cast<int>(video.get(cv::CAP_PROP_FRAME_WIDTH)),
                                           static_cast<int>(video.get(cv::CAP_PROP_FRAME_HEIGHT)));
    options.calibration_frames = vargs->calibration;
    options.ear_blink = true;
    options.blink = vargs->blink;
    ExpressionTracker raw(rig, options);
    options.weights_filter = vargs->filter;
    ExpressionTracker filtered(rig, options);
    std::vector<int> main_index;
    for (const auto& name : kMainExpressions)
      if (int k = raw.solver().find(name); k >= 0) main_index.push_back(k);
    // Rows of the main weights per frame, raw and filtered; lost frames end a run of frames (the
    // metrics are taken over the longest tracked run).
    std::vector<Eigen::VectorXd> raw_rows, filtered_rows;
    std::vector<Eigen::VectorXd> best_raw, best_filtered;
    auto end_run = [&] {
      if (raw_rows.size() > best_raw.size()) {
        best_raw = raw_rows;
        best_filtered = filtered_rows;
      }
      raw_rows.clear();
      filtered_rows.clear();
    };
    auto main_of = [&](const Eigen::VectorXd& w) {
      Eigen::VectorXd m(static_cast<Eigen::Index>(main_index.size()));
      for (std::size_t i = 0; i < main_index.size(); ++i) m[static_cast<Eigen::Index>(i)] = w[main_index[i]];
      return m;
    };
    long frames = 0, tracked = 0;
    cv::Mat frame;
    ProgressBar bar("eval-weights-video", static_cast<long>(video.get(cv::CAP_PROP_FRAME_COUNT)));
    while (video.read(frame) && !frame.empty()) {
      const double time_s = static_cast<double>(frames) / fps;
      const TrackedFrame t = landmarks.track(frame);
      if (t.tracked) {
        const PixelLandmarks u = t.landmarks.cast<double>();
        // As the pipeline: blinks also from the eye openness in the image.
        const EyeOpenness eyes = eye_model.measure(frame, t.landmarks, EyePlacement::own);
        const ExpressionFrame a = raw.update(u, time_s, &eyes), b = filtered.update(u, time_s, &eyes);
        ++tracked;
        if (!a.calibrating && raw.calibrated()) {
          raw_rows.push_back(main_of(a.weights));
          filtered_rows.push_back(main_of(b.weights));
        }
      } else {
        raw.update_lost(time_s);
        filtered.update_lost(time_s);
        end_run();
      }
      bar.update(++frames);
      if (vargs->max_frames > 0 && frames >= vargs->max_frames) break;
    }
    bar.finish();
    end_run();
    if (frames == 0) throw std::runtime_error("video '" + vargs->video + "' has no decodable frames");
    if (best_raw.size() < 30)
      throw std::runtime_error("video '" + vargs->video +
                               "': fewer than 30 tracked frames after calibration");
    auto matrix = [](const std::vector<Eigen::VectorXd>& rows) {
      Eigen::MatrixXd m(static_cast<Eigen::Index>(rows.size()), rows.front().size());
      for (std::size_t i = 0; i < rows.size(); ++i) m.row(static_cast<Eigen::Index>(i)) = rows[i].transpose();
      return m;
    };
    const Eigen::MatrixXd r = matrix(best_raw), f = matrix(best_filtered);
    const double jitter_raw = mean_abs_difference(r), jitter_filtered = mean_abs_difference(f);
    const double hf_raw = high_pass_rms(r), hf_filtered = high_pass_rms(f);
    const double lag = lag_frames(r, f);
    // Steady stretches, found on the raw series (the same frames for both).
    const std::vector<bool> steady = steady_frames(r);
    const long steady_count = std::count(steady.begin(), steady.end(), true);
    const double steady_raw = mean_abs_difference(r, steady),
                 steady_filtered = mean_abs_difference(f, steady);
    // Frames that show a wink (|eyeBlink_L - eyeBlink_R| >= 0.3, as eval-weights-yale counts one), and
    // runs of 3 or more such frames (a wink one sees; a blink's onset in one eye lasts a frame or two).
    // On a clip without winks they are false winks.
    auto column = [&](const char* name) {
      const auto k = std::find(main_index.begin(), main_index.end(), raw.solver().find(name));
      if (k == main_index.end())
        throw std::runtime_error("eval-weights-video: the rig has no " + std::string(name));
      return static_cast<Eigen::Index>(k - main_index.begin());
    };
    const Eigen::Index blink_l = column("eyeBlink_L"), blink_r = column("eyeBlink_R");
    const AsymmetricFrames winks_raw = asymmetric_frames(r, blink_l, blink_r),
                           winks = asymmetric_frames(f, blink_l, blink_r);
    const nlohmann::json report = {{"video", vargs->video},
                                   {"tracker", vargs->tracker},
                                   {"rig", vargs->rig},
                                   {"blink", blink_flags_json(vargs->blink)},
                                   {"wink_frames_raw", winks_raw.frames},
                                   {"wink_runs_raw", winks_raw.runs},
                                   {"wink_frames", winks.frames},
                                   {"wink_runs", winks.runs},
                                   {"frames", frames},
                                   {"frames_tracked", tracked},
                                   {"frames_measured", static_cast<long>(r.rows())},
                                   {"fps", fps},
                                   {"min_cutoff", vargs->filter.min_cutoff},
                                   {"beta", vargs->filter.beta},
                                   {"d_cutoff", vargs->filter.d_cutoff},
                                   {"weights_jitter_raw", jitter_raw},
                                   {"weights_jitter_filtered", jitter_filtered},
                                   {"jitter_ratio", jitter_filtered / std::max(jitter_raw, 1e-12)},
                                   {"weights_hf_jitter_raw", hf_raw},
                                   {"weights_hf_jitter_filtered", hf_filtered},
                                   {"hf_jitter_ratio", hf_filtered / std::max(hf_raw, 1e-12)},
                                   {"steady_frames", steady_count},
                                   {"weights_jitter_steady_raw", steady_raw},
                                   {"weights_jitter_steady_filtered", steady_filtered},
                                   {"steady_jitter_ratio", steady_filtered / std::max(steady_raw, 1e-12)},
                                   {"lag_frames", lag}};
    write_report(report, vargs->report);
    std::printf(
        "eval-weights-video %s: %ld frames (%ld measured)  jitter raw %.4f filtered %.4f (x%.2f)  high-pass "
        "%.4f -> %.4f (x%.2f)  steady (%ld frames) %.4f -> %.4f (x%.2f)  lag %.2f frames\n",
        vargs->tracker.c_str(), frames, static_cast<long>(r.rows()), jitter_raw, jitter_filtered,
        jitter_filtered / std::max(jitter_raw, 1e-12), hf_raw, hf_filtered,
        hf_filtered / std::max(hf_raw, 1e-12), steady_count, steady_raw, steady_filtered,
        steady_filtered / std::max(steady_raw, 1e-12), lag);
  });
}

}  // namespace toonface::cli
