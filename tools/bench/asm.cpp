// Benchmarks of the landmark trackers: one ASM fit from a detector box on a photo, one tracked video
// frame (ASM and dlib, both starting from the previous frame's shape), one face detection.
#include "tracking/asm.h"
#include "tracking/dlib_tracker.h"
#include "tracking/face_detector.h"
#include "tracking/landmark_tracker.h"

#include <benchmark/benchmark.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include <cstdlib>
#include <filesystem>

#include "data_paths.h"

using namespace toonface;

namespace {

std::string data_path(const std::string& relative) { return test::data_file(relative); }

// The ASM model to time: $TOONFACE_BENCH_ASM_MODEL when set (to compare a candidate model before it is
// committed), else the committed one.
std::string asm_model_path() {
  const char* env = std::getenv("TOONFACE_BENCH_ASM_MODEL");
  return env && *env ? std::string(env) : default_asm_model_path();
}

std::unique_ptr<LandmarkFitter> make_fitter(const std::string& name) {
  return make_landmark_fitter(name, name == "asm" ? asm_model_path() : std::string());
}

// A frame of a real clip (frame 100 of headtrackr-capture5) and the tracker's shape on the frame before.
struct VideoFixture {
  cv::Mat previous_frame, frame;
  Landmarks previous;
  bool ok = false;
  explicit VideoFixture(const LandmarkFitter& fitter) {
    std::string path = data_path("video/headtrackr-capture5.mp4");
    if (path.empty()) return;
    cv::VideoCapture video(path);
    LandmarkTracker tracker(make_fitter(fitter.name()), make_face_detector("dlib"));
    cv::Mat f;
    for (int i = 0; i <= 100 && video.read(f); ++i) {
      TrackedFrame t = tracker.track(f);
      if (i == 99) {
        previous = t.landmarks;
        ok = t.tracked;
      }
      if (i == 100) frame = f.clone();
    }
    ok = ok && !frame.empty();
  }
};

// Loading the model file (issue 3: under 100 ms).
void BM_AsmLoad(benchmark::State& state) {
  const std::string path = asm_model_path();
  for (auto _ : state) benchmark::DoNotOptimize(ActiveShapeModel::load(path));
}
BENCHMARK(BM_AsmLoad)->Unit(benchmark::kMillisecond);

void BM_AsmFitPhoto(benchmark::State& state) {
  ActiveShapeModel model = ActiveShapeModel::load(asm_model_path());
  std::string img = data_path("faces/300w/helen-train/100032540_1.jpg");
  if (img.empty()) {
    state.SkipWithError("needs ../shared/data (faces/300w)");
    return;
  }
  cv::Mat image = cv::imread(img);
  Landmarks truth = read_pts(data_path("faces/300w/helen-train/100032540_1.pts"));
  cv::Rect2f box = detector_like_box(truth);
  for (auto _ : state) benchmark::DoNotOptimize(model.fit(image, box));
}
BENCHMARK(BM_AsmFitPhoto)->Unit(benchmark::kMicrosecond);

template <const char* Name>
void BM_TrackedFrame(benchmark::State& state) {
  std::unique_ptr<LandmarkFitter> fitter = make_fitter(Name);
  VideoFixture fx(*fitter);
  if (!fx.ok) {
    state.SkipWithError("needs ../shared/data/video/headtrackr-capture5.mp4");
    return;
  }
  for (auto _ : state) benchmark::DoNotOptimize(fitter->fit_from(fx.frame, fx.previous));
}
// The ASM with every stage resampling its own frame, as in training (no frame reuse between the two
// finest stages): what the reuse saves.
void BM_TrackedFrameAsmExact(benchmark::State& state) {
  ActiveShapeModel model = ActiveShapeModel::load(asm_model_path());
  model.set_reuse_frames(false);
  VideoFixture fx(model);
  if (!fx.ok) {
    state.SkipWithError("needs ../shared/data/video/headtrackr-capture5.mp4");
    return;
  }
  for (auto _ : state) benchmark::DoNotOptimize(model.fit_from(fx.frame, fx.previous));
}
BENCHMARK(BM_TrackedFrameAsmExact)->Name("BM_TrackedFrame/asm_exact")->Unit(benchmark::kMicrosecond);

constexpr char kAsm[] = "asm";
constexpr char kDlib[] = "dlib";
BENCHMARK(BM_TrackedFrame<kAsm>)->Name("BM_TrackedFrame/asm")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_TrackedFrame<kDlib>)->Name("BM_TrackedFrame/dlib")->Unit(benchmark::kMicrosecond);

void BM_DetectDlibHog(benchmark::State& state) {
  std::string path = data_path("video/headtrackr-capture5.mp4");
  if (path.empty()) {
    state.SkipWithError("needs ../shared/data/video");
    return;
  }
  cv::VideoCapture video(path);
  cv::Mat frame;
  video.read(frame);
  auto detector = make_face_detector(state.range(0) ? "haar" : "dlib");
  for (auto _ : state) benchmark::DoNotOptimize(detector->detect(frame));
  state.SetLabel(state.range(0) ? "haar" : "dlib-hog");
}
BENCHMARK(BM_DetectDlibHog)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
