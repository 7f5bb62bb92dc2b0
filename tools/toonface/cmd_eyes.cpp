// toonface train-eyes DIR... -o MODEL: trains the learned eye-openness measure on annotated photos.
// toonface eval-eyes DIR... --report R.json: how well it (and the tracker's own eye aspect ratio)
// tells the annotated lid gap, on the held-out or validation faces.
#include "commands.h"
#include "common.h"
#include "face_photos.h"
#include "tracking/asm.h"
#include "tracking/blink.h"
#include "tracking/eye_openness.h"
#include "tracking/eye_openness_model.h"
#include "tracking/face_dataset.h"
#include "tracking/landmark_tracker.h"
#include "video_eyes.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <set>

namespace toonface::cli {

namespace {

/// The faces of the training split, without the validation faces when \p without_validation.
std::vector<FaceFile> training_faces(const std::vector<std::string>& dirs, bool without_validation) {
  std::vector<FaceFile> train = select_faces(dirs, FaceSplit::train);
  if (!without_validation) return train;
  std::set<std::string> skip;
  for (const FaceFile& f : select_faces(dirs, FaceSplit::validation)) skip.insert(f.pts);
  std::erase_if(train, [&skip](const FaceFile& f) { return skip.count(f.pts) > 0; });
  return train;
}

cv::Mat read_grey(const std::string& path) {
  cv::Mat grey;
  cv::cvtColor(read_image(path), grey, cv::COLOR_BGR2GRAY);
  return grey;
}

/// Area under the ROC curve of \p score telling closed (positive) from open eyes: the chance that a
/// closed eye scores lower (more closed) than an open one; ties count half.
double closed_auc(const std::vector<double>& closed_scores, const std::vector<double>& open_scores) {
  if (closed_scores.empty() || open_scores.empty()) return 0.0;
  double wins = 0;
  for (double c : closed_scores)
    for (double o : open_scores) wins += c < o ? 1.0 : (c == o ? 0.5 : 0.0);
  return wins / (static_cast<double>(closed_scores.size()) * static_cast<double>(open_scores.size()));
}

double pearson(const std::vector<double>& a, const std::vector<double>& b) {
  const auto n = static_cast<double>(a.size());
  if (a.size() < 2) return 0.0;
  double ma = 0, mb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) ma += a[i], mb += b[i];
  ma /= n, mb /= n;
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return saa > 0 && sbb > 0 ? sab / std::sqrt(saa * sbb) : 0.0;
}

/// Per-eye values split by the eyes' states.
struct ByState {
  std::vector<double> closed, narrow, open;
};

ByState by_state(const std::vector<EyeState>& state, const std::vector<double>& values) {
  ByState out;
  for (std::size_t i = 0; i < values.size(); ++i)
    (state[i] == EyeState::closed   ? out.closed
     : state[i] == EyeState::narrow ? out.narrow
                                    : out.open)
        .push_back(values[i]);
  return out;
}

double mean(const std::vector<double>& v) {
  double sum = 0;
  for (double x : v) sum += x;
  return v.empty() ? 0.0 : sum / static_cast<double>(v.size());
}

/// The cross-validation's figures on the labelled video eyes: how the model's raw predictions (and the
/// ASM's own lid gaps) part closed eyes from open and from narrow ones. \p references: the closed and
/// open references (openness 0 and 1; "read closed" is openness < 0.25, as for the photos).
nlohmann::json video_report(const std::vector<EyeState>& state, const std::vector<double>& raw,
                            const std::vector<double>& asm_gap, std::pair<double, double> references,
                            bool trained_on) {
  const double read_closed = references.first + 0.25 * (references.second - references.first);
  auto rate = [read_closed](const std::vector<double>& v) {
    if (v.empty()) return 0.0;
    return static_cast<double>(std::count_if(v.begin(), v.end(), [&](double g) { return g < read_closed; })) /
           static_cast<double>(v.size());
  };
  const auto [closed, narrow, open] = by_state(state, raw);
  const ByState lids = by_state(state, asm_gap);
  return {{"trained_on", trained_on},
          {"closed_eyes", closed.size()},
          {"narrow_eyes", narrow.size()},
          {"open_eyes", open.size()},
          {"mean_prediction_closed", mean(closed)},
          {"mean_prediction_narrow", mean(narrow)},
          {"mean_prediction_open", mean(open)},
          {"closed_vs_open_auc", closed_auc(closed, open)},
          {"closed_vs_narrow_auc", closed_auc(closed, narrow)},
          {"closed_read_closed_rate", rate(closed)},
          {"narrow_read_closed_rate", rate(narrow)},
          {"open_read_closed_rate", rate(open)},
          {"asm_closed_vs_open_auc", closed_auc(lids.closed, lids.open)},
          {"asm_closed_vs_narrow_auc", closed_auc(lids.closed, lids.narrow)}};
}

}  // namespace

void add_eyes_commands(CLI::App& app) {
  struct TrainArgs {
    std::vector<std::string> dirs;
    std::string output, report;
    bool without_validation = false;
    unsigned seed = 1;
    int cv_folds = 0;
    double test_jitter_sd = 0.08;
    bool no_face_placement = false;
    std::string closed_examples;
    std::string placement = "both";
    std::string target = "lid-gap";
    std::vector<std::string> video_labels;
    std::string data;
    bool video_test_only = false, video_without_narrow = false;
    EyeSampleOptions samples;
    EyeTrainOptions train;
  };
  auto t = std::make_shared<TrainArgs>();
  CLI::App* train = app.add_subcommand(
      "train-eyes",
      "Train the eye-openness model on NAME.jpg|png + NAME.pts photos (the training split of train-asm: "
      "every 10th face of each folder is held out)");
  train->add_option("dirs", t->dirs, "folders of annotated photos (e.g. 300w/afw 300w/helen-train)")
      ->required();
  train->add_option("-o,--output", t->output, "model file to write (trained on all the training faces)");
  train->add_option("--ridge", t->train.ridge, "ridge penalty per sample (on standardized descriptors)")
      ->check(CLI::PositiveNumber);
  train->add_option("--closed-weight", t->train.closed_weight, "weight of nearly closed eyes (gap < 0.1)")
      ->check(CLI::PositiveNumber);
  train->add_option("--cell", t->train.cell, "HOG cell size, 4 or 8 px")->check(CLI::IsMember({4, 8}));
  train->add_option("--hidden", t->train.hidden, "hidden units of a small network (0: linear ridge)")
      ->check(CLI::Range(0, 256));
  train->add_option("--epochs", t->train.epochs, "network training passes")->check(CLI::Range(1, 500));
  train->add_option("--learning-rate", t->train.learning_rate, "network Adam step")
      ->check(CLI::PositiveNumber);
  train->add_option("--weight-decay", t->train.weight_decay, "network L2 penalty")
      ->check(CLI::NonNegativeNumber);
  train->add_flag("--without-validation", t->without_validation,
                  "also leave out the validation faces (to choose options with eval-eyes --validation)");
  train->add_option("--jitters", t->samples.jitters, "extra patches per eye with jittered corners")
      ->check(CLI::Range(0, 20));
  train->add_option("--jitter-sd", t->samples.jitter_sd, "corner jitter in eye widths")
      ->check(CLI::Range(0.0, 0.5));
  train->add_option("--seed", t->seed, "random seed (training is deterministic for a seed)");
  train
      ->add_option("--cv-folds", t->cv_folds,
                   "cross-validate over K folds of the training faces first (needs --report)")
      ->check(CLI::Range(2, 20));
  train
      ->add_option("--test-jitter-sd", t->test_jitter_sd,
                   "corner jitter of the cross-validation's test patches, in eye widths (a tracker's error)")
      ->check(CLI::Range(0.0, 0.5));
  train->add_option("--report", t->report, "JSON report of the cross-validation");
  train->add_flag("--synthetic-closed", t->samples.synthetic_closed,
                  "also train on a painted-closed copy of each clearly open eye (labelled closed)");
  train->add_flag("--synthetic-narrow", t->samples.synthetic_narrow,
                  "also train on a narrowed (squinting) copy of each clearly open eye, labelled with its "
                  "narrowed gap");
  train->add_flag("--synthetic-squeezed", t->samples.synthetic_squeezed,
                  "also train on a squeezed-shut copy of each clearly open eye (closed, with lid folds and "
                  "crow's feet, as in a wink), labelled closed");
  train->add_option(
      "--closed-examples", t->closed_examples,
      "write a PNG of the first 12 faces' eyes: open, painted closed, narrowed (factor 0.4) and "
      "squeezed, to check the synthetic eyes");
  train->add_flag("--no-face-placement", t->no_face_placement,
                  "train on patches at the annotated eye corners only (not also at the face-placed ones)");
  train->add_option("--placement", t->placement, "the cross-validation's patch placement: own, face or both")
      ->check(CLI::IsMember({"own", "face", "both"}));
  train->add_option("--video-labels", t->video_labels,
                    "hand-made eye states of a clip (tracking/data/*-eye-states.csv): its frames train the "
                    "model too and the cross-validation tests on them, one stretch of the clip per fold");
  train->add_flag("--video-test-only", t->video_test_only,
                  "use the labelled video frames only to test the cross-validation, not to train");
  train
      ->add_option(
          "--target", t->target,
          "what the model predicts: lid-gap (the lids' distance) or upper-lid (the upper lid's height "
          "above the eye corners; video frames then only test)")
      ->check(CLI::IsMember({"lid-gap", "upper-lid"}));
  train->add_flag("--video-without-narrow", t->video_without_narrow,
                  "train on the labelled closed and open video frames only (a narrow frame's gap is dlib's, "
                  "bounded: a guess); the cross-validation still tests on all");
  train->add_option("--data", t->data,
                    "data folder the labels' clips are in (default: $TOONFACE_DATA, ../shared/data)");
  train->callback([t] {
    const auto start = std::chrono::steady_clock::now();
    t->train.target = t->target == "upper-lid" ? EyeTarget::upper_lid : EyeTarget::lid_gap;
    if (t->cv_folds > 0 && t->report.empty()) throw std::invalid_argument("--cv-folds needs --report");
    if (t->cv_folds == 0 && t->output.empty())
      throw std::invalid_argument("train-eyes needs -o MODEL or --cv-folds");
    if (!t->video_labels.empty() && !t->video_test_only && t->train.target == EyeTarget::upper_lid)
      throw std::invalid_argument(
          "train-eyes: video frames have no upper-lid heights; add --video-test-only");
    for (const std::string& labels : t->video_labels)
      read_eye_state_labels(labels);  // fail before the slow part
    const std::vector<FaceFile> files = training_faces(t->dirs, t->without_validation);
    struct Face {
      cv::Mat grey;
      Landmarks truth;
    };
    std::vector<Face> faces;
    ProgressBar bar("reading", static_cast<long>(files.size()));
    for (const FaceFile& f : files) {
      faces.push_back({read_grey(f.image), read_pts(f.pts)});
      bar.update(static_cast<long>(faces.size()));
    }
    bar.finish();
    std::vector<VideoEye> video;
    for (const std::string& labels : t->video_labels) {
      std::vector<VideoEye> v = read_video_eyes(labels, t->data);
      std::move(v.begin(), v.end(), std::back_inserter(video));
    }
    const bool train_on_video = !t->video_test_only;
    if (!t->closed_examples.empty()) {
      std::vector<cv::Mat> rows;
      std::mt19937 example_rng(t->train.seed);
      for (std::size_t i = 0; i < faces.size() && rows.size() < 12; ++i) {
        std::vector<cv::Mat> tiles;
        for (bool left : {false, true}) {
          tiles.push_back(canonical_eye_patch(faces[i].grey, faces[i].truth, left));
          tiles.push_back(
              canonical_eye_patch(close_eye(faces[i].grey, faces[i].truth, left), faces[i].truth, left));
          tiles.push_back(canonical_eye_patch(narrow_eye(faces[i].grey, faces[i].truth, left, 0.4),
                                              faces[i].truth, left));
          tiles.push_back(canonical_eye_patch(squeeze_eye(faces[i].grey, faces[i].truth, left, example_rng),
                                              faces[i].truth, left));
        }
        cv::Mat row;
        cv::hconcat(tiles, row);
        rows.push_back(row);
      }
      cv::Mat mosaic;
      cv::vconcat(rows, mosaic);
      cv::resize(mosaic, mosaic, cv::Size(), 3, 3, cv::INTER_NEAREST);
      if (!cv::imwrite(t->closed_examples, mosaic))
        throw std::runtime_error("cannot write '" + t->closed_examples + "'");
    }
    // The mean face shape that places eye patches from the rest of the face (EyePlacement::face).
    Landmarks mean_shape;
    {
      std::vector<Landmarks> shapes;
      for (const Face& f : faces) shapes.push_back(f.truth);
      generalized_procrustes(shapes, &mean_shape);
    }
    if (!t->no_face_placement) t->samples.mean_shape = &mean_shape;
    const EyePlacement placement = t->placement == "own"    ? EyePlacement::own
                                   : t->placement == "face" ? EyePlacement::face
                                                            : EyePlacement::both;
    std::mt19937 rng(t->seed);
    // The training examples: the faces \p keep takes and (train_on_video) the video frames \p keep_video
    // takes.
    auto samples_of = [&](auto keep, auto keep_video) {
      std::vector<EyeSample> samples;
      for (std::size_t i = 0; i < faces.size(); ++i) {
        if (!keep(i)) continue;
        const std::vector<EyeSample> s = eye_samples(faces[i].grey, faces[i].truth, t->samples, rng);
        samples.insert(samples.end(), s.begin(), s.end());
      }
      for (const VideoEye& v : video) {
        if (!train_on_video || !keep_video(v) || (t->video_without_narrow && v.state == EyeState::narrow))
          continue;
        const std::vector<EyeSample> s =
            eye_samples_at(v.grey, v.placement, v.gap_right, v.gap_left, t->samples, rng);
        samples.insert(samples.end(), s.begin(), s.end());
      }
      return samples;
    };
    // The fold of a video frame: the clip cut into cv_folds stretches (neighbouring frames look alike).
    auto video_fold = [&t](const VideoEye& v) {
      return std::min(t->cv_folds - 1, static_cast<int>(v.position * t->cv_folds));
    };
    std::optional<std::pair<double, double>> cv_references;
    if (t->cv_folds > 0) {
      // Per eye of each fold: the annotated gap and the openness the fold's model sees at corners moved
      // as a tracker would place them.
      std::vector<double> truth, gap, openness, raw_gap;
      // Per eye of the video frames: state, the model's raw prediction, the ASM's lid gap.
      std::vector<EyeState> video_state;
      std::vector<double> video_raw, video_asm_gap;
      for (int k = 0; k < t->cv_folds; ++k) {
        const auto fold = static_cast<std::size_t>(k), folds = static_cast<std::size_t>(t->cv_folds);
        EyeOpennessModel model =
            EyeOpennessModel::train(samples_of([&](std::size_t i) { return i % folds != fold; },
                                               [&](const VideoEye& v) { return video_fold(v) != k; }),
                                    t->train);
        model.set_mean_shape(mean_shape);
        for (const VideoEye& v : video) {
          if (video_fold(v) != k) continue;
          const EyeOpenness seen = model.measure_raw(v.grey, v.placement, EyePlacement::own);
          for (bool left : {false, true}) {
            video_state.push_back(v.state);
            video_raw.push_back(left ? seen.left : seen.right);
            video_asm_gap.push_back(lid_gap_ratio(v.placement, left));
          }
        }
        std::normal_distribution<float> noise(0.f, 1.f);
        for (std::size_t i = fold; i < faces.size(); i += folds) {
          // Every point moved as a tracker's would be, by test_jitter_sd eye widths.
          Landmarks u = faces[i].truth;
          const float width = 0.5f * ((u.row(39) - u.row(36)).norm() + (u.row(45) - u.row(42)).norm());
          for (int p = 0; p < kNumLandmarks; ++p)
            u.row(p) +=
                Eigen::RowVector2f(noise(rng), noise(rng)) * static_cast<float>(t->test_jitter_sd) * width;
          const EyeOpenness seen = model.measure_raw(faces[i].grey, u, placement);
          const double closed = model.closed_reference(), span = model.open_reference() - closed;
          for (bool left : {false, true}) {
            truth.push_back(lid_gap_ratio(faces[i].truth, left));
            raw_gap.push_back(left ? seen.left : seen.right);
            openness.push_back(model.openness(raw_gap.back()));
            gap.push_back(closed + span * openness.back());  // the measured gap (clamped at the closed one)
          }
        }
      }
      double mae = 0;
      int closed = 0, closed_found = 0, open = 0, open_false = 0;
      std::vector<double> closed_scores, open_scores;
      for (std::size_t i = 0; i < truth.size(); ++i) {
        mae += std::abs(gap[i] - truth[i]);
        if (truth[i] < 0.08) closed_scores.push_back(gap[i]);
        if (truth[i] > 0.2) open_scores.push_back(gap[i]);
        if (truth[i] < 0.05) ++closed, closed_found += openness[i] < 0.25;
        if (truth[i] > 0.2) ++open, open_false += openness[i] < 0.25;
      }
      nlohmann::json report = {
          {"faces", faces.size()},
          {"folds", t->cv_folds},
          {"eyes", truth.size()},
          {"test_jitter_sd", t->test_jitter_sd},
          {"ridge", t->train.ridge},
          {"closed_weight", t->train.closed_weight},
          {"cell", t->train.cell},
          {"hidden", t->train.hidden},
          {"epochs", t->train.epochs},
          {"jitters", t->samples.jitters},
          {"jitter_sd", t->samples.jitter_sd},
          {"face_placement_training", !t->no_face_placement},
          {"synthetic_closed", t->samples.synthetic_closed},
          {"synthetic_narrow", t->samples.synthetic_narrow},
          {"synthetic_squeezed", t->samples.synthetic_squeezed},
          {"placement", t->placement},
          {"cv_mae", mae / static_cast<double>(truth.size())},
          {"cv_correlation", pearson(gap, truth)},
          {"cv_closed_auc", closed_auc(closed_scores, open_scores)},
          {"closed_eyes", closed},
          {"closed_detected_rate", closed > 0 ? static_cast<double>(closed_found) / closed : 0.0},
          {"open_eyes", open},
          {"open_false_closed_rate", open > 0 ? static_cast<double>(open_false) / open : 0.0}};
      // The references the written model gets: the cross-validated predictions of closed and open eyes.
      std::vector<double> closed_pred, open_pred;
      for (std::size_t i = 0; i < truth.size(); ++i) {
        if (truth[i] < 0.05) closed_pred.push_back(raw_gap[i]);
        if (truth[i] > 0.25) open_pred.push_back(raw_gap[i]);
      }
      std::sort(closed_pred.begin(), closed_pred.end());
      std::sort(open_pred.begin(), open_pred.end());
      if (closed_pred.empty() || open_pred.empty())
        throw std::runtime_error("train-eyes: the cross-validation saw no closed or no open eye");
      cv_references = {closed_pred[closed_pred.size() / 2], open_pred[open_pred.size() / 2]};
      // The mean measured gap per band of annotated gaps: how well closed, narrow and open eyes separate.
      nlohmann::json bands = nlohmann::json::array();
      const double edges[] = {0.0, 0.03, 0.08, 0.15, 0.25, 1.0};
      for (int b = 0; b < 5; ++b) {
        double sum = 0;
        int count = 0;
        for (std::size_t i = 0; i < truth.size(); ++i)
          if (truth[i] >= edges[b] && truth[i] < edges[b + 1]) sum += raw_gap[i], ++count;
        bands.push_back({{"gap_from", edges[b]},
                         {"gap_to", edges[b + 1]},
                         {"eyes", count},
                         {"mean_predicted_gap", count ? sum / count : 0.0}});
      }
      report["bands"] = bands;
      // Closed (gap < 0.03) against narrow eyes (0.08-0.2): what a wink with the other eye squeezed needs.
      std::vector<double> closed_gaps, narrow_gaps;
      for (std::size_t i = 0; i < truth.size(); ++i) {
        if (truth[i] < 0.03) closed_gaps.push_back(raw_gap[i]);
        if (truth[i] >= 0.08 && truth[i] < 0.2) narrow_gaps.push_back(raw_gap[i]);
      }
      report["cv_closed_vs_narrow_auc"] = closed_auc(closed_gaps, narrow_gaps);
      if (!video.empty())
        report["video"] = video_report(video_state, video_raw, video_asm_gap, *cv_references, train_on_video);
      report["cv_closed_reference"] = cv_references->first;
      report["cv_open_reference"] = cv_references->second;
      write_report(report, t->report);
      std::printf("train-eyes: closed vs narrow auc %.3f\n", report["cv_closed_vs_narrow_auc"].get<double>());
      if (report.contains("video"))
        std::printf(
            "train-eyes: video (%s): closed vs open auc %.3f, closed vs narrow %.3f; read closed: "
            "closed %.2f narrow %.2f open %.2f (ASM lid points: %.3f / %.3f)\n",
            train_on_video ? "trained on the other folds" : "test only",
            report["video"]["closed_vs_open_auc"].get<double>(),
            report["video"]["closed_vs_narrow_auc"].get<double>(),
            report["video"]["closed_read_closed_rate"].get<double>(),
            report["video"]["narrow_read_closed_rate"].get<double>(),
            report["video"]["open_read_closed_rate"].get<double>(),
            report["video"]["asm_closed_vs_open_auc"].get<double>(),
            report["video"]["asm_closed_vs_narrow_auc"].get<double>());
      std::printf(
          "train-eyes: %d-fold cv over %zu eyes: mae %.4f r %.3f closed_auc %.3f; closed (gap < 0.05) "
          "read closed %d/%d; open (> 0.2) read closed %d/%d\n",
          t->cv_folds, truth.size(), report["cv_mae"].get<double>(), report["cv_correlation"].get<double>(),
          report["cv_closed_auc"].get<double>(), closed_found, closed, open_false, open);
    }
    if (t->output.empty()) return;
    const std::vector<EyeSample> samples =
        samples_of([](std::size_t) { return true; }, [](const VideoEye&) { return true; });
    EyeOpennessModel model = EyeOpennessModel::train(samples, t->train);
    model.set_mean_shape(mean_shape);
    if (cv_references) model.set_references(cv_references->first, cv_references->second);
    model.save(t->output);
    std::printf("train-eyes: wrote %s (%zu faces, %zu patches; closed/open reference %.3f / %.3f; %.1f s)\n",
                t->output.c_str(), faces.size(), samples.size(), model.closed_reference(),
                model.open_reference(), seconds_since(start));
  });

  struct EvalArgs {
    std::vector<std::string> dirs;
    std::string model, tracker = "asm", tracker_model, report;
    bool holdout = false, validation = false;
  };
  auto e = std::make_shared<EvalArgs>();
  CLI::App* eval = app.add_subcommand(
      "eval-eyes",
      "Measure the eye-openness model against annotated lid gaps (and the tracker's own eye points)");
  eval->add_option("dirs", e->dirs, "folders of annotated photos")->required();
  eval->add_option("--model", e->model, "eye model (default: the committed tracking/models/eyes.tfeye)");
  eval->add_option("--tracker", e->tracker,
                   "where the eye corners come from: asm or dlib (fitted from the detector box), or truth")
      ->check(CLI::IsMember({"asm", "dlib", "truth"}));
  eval->add_option("--tracker-model", e->tracker_model, "the tracker's model file (default: its own)");
  eval->add_option("--report", e->report, "JSON report to write")->required();
  CLI::Option* holdout = eval->add_flag("--holdout", e->holdout, "only the held-out faces (every 10th)");
  eval->add_flag("--validation", e->validation,
                 "only the validation faces (indices 4, 14, 24... of each folder)")
      ->excludes(holdout);
  eval->callback([e] {
    const auto start = std::chrono::steady_clock::now();
    const EyeOpennessModel model =
        EyeOpennessModel::load(e->model.empty() ? default_eye_model_path() : e->model);
    const FaceSplit split = e->holdout      ? FaceSplit::holdout
                            : e->validation ? FaceSplit::validation
                                            : FaceSplit::all;
    const std::vector<FaceFile> files = select_faces(e->dirs, split);
    std::unique_ptr<LandmarkFitter> fitter;
    std::unique_ptr<PhotoFaceFinder> finder;
    if (e->tracker != "truth") {
      fitter = make_landmark_fitter(e->tracker, e->tracker_model);
      finder = std::make_unique<PhotoFaceFinder>();
    }
    // Per eye: annotated gap, the model's predicted gap, the tracker's eye aspect ratio.
    std::vector<double> truth, predicted, tracker_ear, fused_mean, fused_min;
    for (const FaceFile& f : files) {
      const cv::Mat grey = read_grey(f.image);
      const Landmarks gt = read_pts(f.pts);
      Landmarks u = gt;
      if (fitter) {
        cv::Mat colour;
        cv::cvtColor(grey, colour, cv::COLOR_GRAY2BGR);
        u = fitter->fit(grey, finder->find(colour, gt).box).landmarks;
      }
      const EyeOpenness seen = model.measure(grey, u);
      const double closed = model.closed_reference(), span = model.open_reference() - closed;
      for (bool left : {false, true}) {
        truth.push_back(lid_gap_ratio(gt, left));
        predicted.push_back(closed + span * (left ? seen.left : seen.right));
        tracker_ear.push_back(lid_gap_ratio(u, left));
        fused_mean.push_back(0.5 * (predicted.back() + tracker_ear.back()));
        fused_min.push_back(std::min(predicted.back(), tracker_ear.back()));
      }
    }
    auto summary = [&truth](const std::vector<double>& v) {
      double mae = 0;
      std::vector<double> closed, open;
      for (std::size_t i = 0; i < v.size(); ++i) {
        mae += std::abs(v[i] - truth[i]);
        if (truth[i] < 0.08) closed.push_back(v[i]);
        if (truth[i] > 0.2) open.push_back(v[i]);
      }
      return nlohmann::json{{"mae", v.empty() ? 0.0 : mae / static_cast<double>(v.size())},
                            {"correlation", pearson(v, truth)},
                            {"closed_auc", closed_auc(closed, open)}};
    };
    int closed_n = 0, open_n = 0;
    for (double g : truth) closed_n += g<0.08, open_n += g> 0.2;
    nlohmann::json report = {{"faces", files.size()},
                             {"eyes", truth.size()},
                             {"closed_eyes", closed_n},
                             {"open_eyes", open_n},
                             {"corners_from", e->tracker},
                             {"model", summary(predicted)},
                             {"seconds_total", seconds_since(start)}};
    if (fitter) {
      report["tracker_ear"] = summary(tracker_ear);
      report["mean_of_both"] = summary(fused_mean);
      report["min_of_both"] = summary(fused_min);
    }
    write_report(report, e->report);
    std::printf("eval-eyes: %zu eyes (%d closed), model mae %.3f r %.2f closed_auc %.3f", truth.size(),
                closed_n, report["model"]["mae"].get<double>(), report["model"]["correlation"].get<double>(),
                report["model"]["closed_auc"].get<double>());
    if (fitter)
      std::printf("; %s eye points mae %.3f r %.2f closed_auc %.3f", e->tracker.c_str(),
                  report["tracker_ear"]["mae"].get<double>(),
                  report["tracker_ear"]["correlation"].get<double>(),
                  report["tracker_ear"]["closed_auc"].get<double>());
    if (fitter)
      std::printf("; mean of both r %.2f closed_auc %.3f; min of both r %.2f closed_auc %.3f",
                  report["mean_of_both"]["correlation"].get<double>(),
                  report["mean_of_both"]["closed_auc"].get<double>(),
                  report["min_of_both"]["correlation"].get<double>(),
                  report["min_of_both"]["closed_auc"].get<double>());
    std::printf("\n");
  });

  struct VideoArgs {
    std::vector<std::string> labels;
    std::string model, data, report;
  };
  auto v = std::make_shared<VideoArgs>();
  CLI::App* veval = app.add_subcommand(
      "eval-eyes-video",
      "Measure eye closure on hand-labelled video frames (closed, narrow, open): the eye model, the "
      "calibrated eye templates, their fusions and the ASM's lid points");
  veval->add_option("labels", v->labels, "eye-state labels files (tracking/data/*-eye-states.csv)")
      ->required();
  veval->add_option("--model", v->model, "eye model (default: the committed tracking/models/eyes.tfeye)");
  veval->add_option("--data", v->data, "data folder of the clips (default: $TOONFACE_DATA, ../shared/data)");
  veval->add_option("--report", v->report, "JSON report to write")->required();
  veval->callback([v] {
    const auto start = std::chrono::steady_clock::now();
    const EyeOpennessModel model =
        EyeOpennessModel::load(v->model.empty() ? default_eye_model_path() : v->model);
    // Per eye: its state and each measure's closure relative to the clip's first open frame (0 = as open
    // as then, 1 = closed).
    std::vector<EyeState> state;
    std::map<std::string, std::vector<double>> closure;
    for (const std::string& labels : v->labels) {
      const std::vector<VideoEye> eyes = read_video_eyes(labels, v->data);
      const auto first_open =
          std::find_if(eyes.begin(), eyes.end(), [](const VideoEye& x) { return !x.labelled; });
      if (first_open == eyes.end())
        throw std::runtime_error("eye labels '" + labels + "': no open frame to calibrate on");
      EyeTemplates templates;
      templates.calibrate(first_open->grey, first_open->placement);
      const EyeOpenness model_open =
          model.measure(first_open->grey, first_open->placement, EyePlacement::own);
      for (const VideoEye& eye : eyes) {
        const EyeOpenness m = model.measure(eye.grey, eye.placement, EyePlacement::own);
        const EyeOpenness similar = templates.measure(eye.grey, eye.placement);
        for (bool left : {false, true}) {
          // As BlinkEstimator: closure relative to the calibration frame (not trusted below 0.25).
          const double open = left ? model_open.left : model_open.right;
          const double cm = std::clamp(1.0 - (left ? m.left : m.right) / std::max(open, 0.25), 0.0, 1.0);
          const double ct = std::clamp(1.0 - (left ? similar.left : similar.right), 0.0, 1.0);
          const double open_ear = lid_gap_ratio(first_open->placement, left);
          const double ca =
              std::clamp(1.0 - lid_gap_ratio(eye.placement, left) / std::max(open_ear, 1e-3), 0.0, 1.0);
          state.push_back(eye.state);
          closure["model"].push_back(cm);
          closure["templates"].push_back(ct);
          closure["mean_model_templates"].push_back(0.5 * (cm + ct));
          closure["max_model_templates"].push_back(std::max(cm, ct));
          closure["asm_lid_points"].push_back(ca);
        }
      }
    }
    nlohmann::json report = {{"labels", v->labels}, {"eyes", state.size()}};
    for (EyeState s : {EyeState::closed, EyeState::narrow, EyeState::open})
      report[std::string(eye_state_name(s)) + "_eyes"] = std::count(state.begin(), state.end(), s);
    std::printf("eval-eyes-video: %zu eyes\n", state.size());
    for (const auto& [name, c] : closure) {
      // closed_auc(a, b) is the chance that a scores lower than b: here the less closed side goes first.
      const auto [closed, narrow, open] = by_state(state, c);
      report[name] = {{"closed_vs_open_auc", closed_auc(open, closed)},
                      {"closed_vs_narrow_auc", closed_auc(narrow, closed)},
                      {"narrow_vs_open_auc", closed_auc(open, narrow)},
                      {"mean_closure_closed", mean(closed)},
                      {"mean_closure_narrow", mean(narrow)},
                      {"mean_closure_open", mean(open)}};
      std::printf(
          "  %-22s closed vs open %.3f, closed vs narrow %.3f; mean closure closed %.2f narrow %.2f "
          "open %.2f\n",
          name.c_str(), report[name]["closed_vs_open_auc"].get<double>(),
          report[name]["closed_vs_narrow_auc"].get<double>(), mean(closed), mean(narrow), mean(open));
    }
    report["seconds_total"] = seconds_since(start);
    write_report(report, v->report);
  });
}

}  // namespace toonface::cli
