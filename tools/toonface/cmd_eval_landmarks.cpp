// toonface eval-landmarks DIR... --tracker asm|dlib [--box detector|ground-truth] --report R.json
#include "commands.h"
#include "common.h"
#include "face_photos.h"
#include "tracking/asm.h"
#include "tracking/face_dataset.h"
#include "tracking/landmark_tracker.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>

namespace toonface::cli {
namespace {

double median_of(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

void add_eval_landmarks_command(CLI::App& app) {
  struct Args {
    std::vector<std::string> dirs;
    std::string tracker = "asm", box = "detector", report, model, detector = "dlib", per_face, candidates;
    bool holdout = false, validation = false, one_start = false;
    int holdout_every = kHoldoutEvery;
    int validation_fold = -1;
    bool no_ranker = false;
    int candidate_grid = 135;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd =
      app.add_subcommand("eval-landmarks", "Measure a landmark tracker on NAME.jpg|png + NAME.pts photos");
  cmd->add_option("dirs", args->dirs, "folders of annotated photos")->required();
  cmd->add_option("--tracker", args->tracker, "asm or dlib")->check(CLI::IsMember({"asm", "dlib"}));
  cmd->add_option("--box", args->box, "detector (default) or ground-truth")
      ->check(CLI::IsMember({"detector", "ground-truth"}));
  cmd->add_option("--report", args->report, "JSON report to write")->required();
  cmd->add_option("--model", args->model,
                  "model file (default: the committed ASM model / Debian's dlib model)");
  cmd->add_option("--detector", args->detector, "face detector: dlib (HOG) or haar")
      ->check(CLI::IsMember({"dlib", "haar"}));
  cmd->add_flag(
      "--holdout", args->holdout,
      "only the held-out faces of train-asm's split (every --holdout-every-th face by sorted name)");
  CLI::Option* validation =
      cmd->add_flag("--validation", args->validation,
                    "only the validation faces carved from the training ones (indices 4, 14, 24... of each "
                    "folder for --holdout-every 10; train-asm --holdout-every 5 leaves them out)");
  validation->excludes(cmd->get_option("--holdout"));
  cmd->add_option("--holdout-every", args->holdout_every, "the split's period (as given to train-asm)");
  cmd->add_option("--validation-fold", args->validation_fold,
                  "with --validation: the fold's index R mod --holdout-every (as given to train-asm "
                  "--validation-fold; default 4 for 10)");
  cmd->add_flag("--no-ranker", args->no_ranker,
                "ASM: choose among the default starts by the hand-made cost, not the model's ranker");
  cmd->add_flag("--one-start", args->one_start, "ASM: fit photos from the box prior only (no extra starts)");
  cmd->add_option("--candidates", args->candidates,
                  "ASM: also write one CSV line per face and per start of a grid of box starts "
                  "(quality, disagreement, NME), to choose the starts on a validation split");
  cmd->add_option("--candidate-grid", args->candidate_grid,
                  "the --candidates grid: 135 (scale 0.9/1/1.1 x dx, dy -0.1/0/0.1 x rotation 0/+-0.225/"
                  "+-0.45) or 45 (the same without dx shifts)")
      ->check(CLI::IsMember({45, 135}));
  cmd->add_option("--per-face", args->per_face, "also write NAME,detected,nme lines to this CSV");
  cmd->callback([args] {
    FaceSplit split = args->holdout ? FaceSplit::holdout : FaceSplit::all;
    if (args->validation) split = FaceSplit::validation;
    if (args->validation_fold >= 0 && !args->validation)
      throw std::invalid_argument("--validation-fold needs --validation");
    std::vector<FaceFile> files = select_faces(args->dirs, split, args->holdout_every, args->validation_fold);
    std::unique_ptr<LandmarkFitter> fitter = make_landmark_fitter(args->tracker, args->model);
    auto* asm_model = dynamic_cast<ActiveShapeModel*>(fitter.get());
    if ((args->one_start || args->no_ranker || !args->candidates.empty()) && !asm_model)
      throw std::invalid_argument("--one-start, --no-ranker and --candidates are for --tracker asm only");
    if (args->one_start || args->no_ranker) asm_model->set_use_ranker(false);
    if (args->one_start) asm_model->set_box_starts({BoxStart{}});
    std::ofstream candidates;
    if (!args->candidates.empty()) {
      candidates.open(args->candidates);
      if (!candidates) throw std::runtime_error("cannot write '" + args->candidates + "'");
      // The raw signals of each candidate (photo_fit_features() is computed from them and the shapes
      // of a face's other candidates), its NME, and its shape (x0 y0 ... x67 y67).
      candidates << "name,detected,scale,dx,dy,rotation,nme,quality,quality_raw_direct,quality_raw_mirrored";
      for (const char* side : {"direct", "mirrored"})
        for (const char* part : {"jaw", "brows", "nose", "eyes", "mouth"})
          candidates << ",part_" << part << "_" << side;
      candidates << ",disagreement,last_step_direct,last_step_mirrored,prev_step_direct,prev_step_mirrored,"
                    "shape_norm_direct,shape_norm_mirrored,clamped_direct,clamped_mirrored,log_scale,"
                    "offset_x,offset_y,roll";
      for (int i = 0; i < kNumLandmarks; ++i) candidates << ",x" << i << ",y" << i;
      candidates << "\n";
    }
    PhotoFaceFinder finder(args->detector);
    std::vector<double> errors, ms;
    int detected = 0;
    std::ofstream per_face;
    if (!args->per_face.empty()) {
      per_face.open(args->per_face);
      if (!per_face) throw std::runtime_error("cannot write '" + args->per_face + "'");
      per_face << "name,detected,nme\n";
    }
    ProgressBar bar("eval-landmarks " + args->tracker, static_cast<long>(files.size()));
    for (const FaceFile& f : files) {
      Landmarks truth = read_pts(f.pts);
      cv::Mat image = read_image(f.image);
      if (!(interocular_distance(truth) > 0))
        throw std::runtime_error("'" + f.pts + "': eye corners coincide");
      PhotoFace face = finder.find(image, truth);
      detected += face.detected;
      cv::Rect2f box = args->box == "detector" ? face.box : detector_like_box(truth);
      auto t0 = std::chrono::steady_clock::now();
      FitResult fit = fitter->fit(image, box);
      ms.push_back(1000.0 * seconds_since(t0));
      errors.push_back(nme(fit.landmarks, truth));
      if (per_face) per_face << f.name << "," << face.detected << "," << errors.back() << "\n";
      if (candidates.is_open()) {
        for (float sc : {0.9f, 1.f, 1.1f})
          for (float dx : {-0.1f, 0.f, 0.1f})
            for (float dy : {-0.1f, 0.f, 0.1f})
              for (float rot : {-0.45f, -0.225f, 0.f, 0.225f, 0.45f}) {
                if (args->candidate_grid == 45 && dx != 0.f) continue;
                PhotoFit c = asm_model->fit_photo(image, box, BoxStart{sc, dx, dy, rot});
                candidates << f.name << "," << face.detected << "," << sc << "," << dx << "," << dy << ","
                           << rot << "," << nme(c.fit.landmarks, truth) << "," << c.fit.quality << ","
                           << c.direct.quality_raw << "," << c.mirrored.quality_raw;
                for (const SearchSignals* g : {&c.direct, &c.mirrored})
                  for (float p : g->part_quality) candidates << "," << p;
                candidates << "," << c.disagreement << "," << c.direct.last_step << ","
                           << c.mirrored.last_step << "," << c.direct.prev_step << "," << c.mirrored.prev_step
                           << "," << c.direct.shape_norm << "," << c.mirrored.shape_norm << ","
                           << c.direct.clamped << "," << c.mirrored.clamped << "," << c.log_scale << ","
                           << c.offset_x << "," << c.offset_y << "," << c.roll;
                for (int i = 0; i < kNumLandmarks; ++i)
                  candidates << "," << c.fit.landmarks(i, 0) << "," << c.fit.landmarks(i, 1);
                candidates << "\n";
              }
      }
      bar.update(static_cast<long>(errors.size()));
    }
    bar.finish();
    const double n = static_cast<double>(errors.size());
    double sum = 0, fails = 0, auc = 0;
    for (double e : errors) {
      sum += e;
      fails += e > 0.08;
      auc += std::max(0.0, 1.0 - e / 0.08);  // area under the CED curve up to 0.08, normalized
    }
    nlohmann::json report = {{"n", errors.size()},
                             {"detection_rate", detected / n},
                             {"nme_mean", sum / n},
                             {"nme_median", median_of(errors)},
                             {"failure_rate", fails / n},
                             {"auc_08", auc / n},
                             {"ms_per_face_median", median_of(ms)}};
    write_report(report, args->report);
    std::printf(
        "eval-landmarks %s (--box %s): n %zu, detected %.3f, NME mean %.4f median %.4f, failures %.3f, "
        "AUC@0.08 %.3f, %.2f ms/face\n",
        args->tracker.c_str(), args->box.c_str(), errors.size(), detected / n, sum / n, median_of(errors),
        fails / n, auc / n, median_of(ms));
  });
}

}  // namespace toonface::cli
