// toonface train-asm DIR... -o MODEL: trains the Active Shape Model on annotated photos.
#include "commands.h"
#include "common.h"
#include "face_photos.h"
#include "tracking/asm.h"
#include "tracking/face_dataset.h"

#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cstdio>

namespace toonface::cli {

void add_train_asm_command(CLI::App& app) {
  struct Args {
    std::vector<std::string> dirs;
    std::string output;
    int holdout_every = kHoldoutEvery;
    int starts = 8;
    unsigned seed = 1;
    int threads = 2;
    float ridge = 0.1f;
    float box_rotation = 0.08f;
    bool no_mirror = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "train-asm",
      "Train the ASM landmark model on NAME.jpg|png + NAME.pts photos (every --holdout-every-th face "
      "of each folder, by sorted name, is held out)");
  cmd->add_option("dirs", args->dirs, "folders of annotated photos (e.g. 300w/afw 300w/helen-train)")
      ->required();
  cmd->add_option("-o,--output", args->output, "model file to write")->required();
  cmd->add_option("--holdout-every", args->holdout_every, "hold out every N-th face (0: train on all)");
  cmd->add_option("--starts", args->starts, "perturbed starting shapes per face and mirror");
  cmd->add_option("--seed", args->seed, "random seed (training is deterministic for a seed)");
  cmd->add_option("--threads", args->threads, "worker threads");
  cmd->add_option("--ridge", args->ridge, "ridge regularization (relative)");
  cmd->add_option("--box-rotation", args->box_rotation,
                  "rotation jitter (radians, sd) of the training starts from the detector box");
  cmd->add_flag("--no-mirror", args->no_mirror, "no mirroring augmentation");
  cmd->callback([args] {
    auto start = std::chrono::steady_clock::now();
    std::vector<FaceFile> files = select_faces(
        args->dirs, args->holdout_every > 0 ? FaceSplit::train : FaceSplit::all, args->holdout_every);
    std::fprintf(stderr, "train-asm: %zu training faces\n", files.size());
    PhotoFaceFinder finder;
    std::vector<AsmTrainingFace> faces;
    ProgressBar bar("reading and detecting", static_cast<long>(files.size()));
    int found = 0;
    for (const FaceFile& f : files) {
      AsmTrainingFace face;
      cv::Mat colour = read_image(f.image);
      face.landmarks = read_pts(f.pts);
      PhotoFace pf = finder.find(colour, face.landmarks);
      if (pf.detected) {
        face.detection = pf.box;
        ++found;
      }
      cv::cvtColor(colour, face.image, cv::COLOR_BGR2GRAY);
      faces.push_back(std::move(face));
      bar.update(static_cast<long>(faces.size()));
    }
    bar.finish();
    std::fprintf(stderr, "train-asm: detector found %d of %zu faces (%.1f s)\n", found, faces.size(),
                 seconds_since(start));
    AsmTrainOptions options;
    options.starts_per_face = args->starts;
    options.seed = args->seed;
    options.threads = args->threads;
    options.ridge = args->ridge;
    options.mirror = !args->no_mirror;
    options.box_rotation_sd = args->box_rotation;
    ActiveShapeModel model = ActiveShapeModel::train(faces, options);
    model.save(args->output);
    std::printf("train-asm: wrote %s (%zu faces, %.1f s)\n", args->output.c_str(), faces.size(),
                seconds_since(start));
  });
}

}  // namespace toonface::cli
