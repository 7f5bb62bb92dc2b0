// Capture benchmarks: decode cost per frame of the 400x300 clips and of a 1280x720 MJPEG clip (full
// size through OpenCV, fitted to 640x480 through JpegDecoder's DCT scaling), one camera buffer (MJPEG,
// YUYV) at 720p full size and fitted, and the latency of handing a frame from the capture thread to a
// consumer through the latest-frame slot on a paced source.
//   taskset -c 0 bench_capture [--benchmark_filter=Decode]   (clips from $TOONFACE_DATA or
//   ../shared/data/video; the 720p clip is made from the committed recordings/synthetic_human.mp4)
#include "capture/capture_thread.h"
#include "capture/jpeg_decoder.h"
#include "capture/video_file_source.h"
#include "capture/yuyv.h"
#include "evaluation/statistics.h"

#include <benchmark/benchmark.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <turbojpeg.h>

#include "data_paths.h"
#include "mjpeg_clip.h"

using namespace toonface;

namespace {

std::string clip_path(const std::string& name) { return test::data_file("video/" + name); }

/// A 400x300 MJPEG clip rendered once (so the benchmarks also run without ../shared).
std::string rendered_clip() {
  static std::string path = [] {
    std::string p = (std::filesystem::temp_directory_path() / "toonface_bench_capture_400x300.avi").string();
    cv::VideoWriter writer(p, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25.0, {400, 300});
    cv::Mat image(300, 400, CV_8UC3);
    for (int i = 0; i < 250; ++i) {
      image.setTo(cv::Scalar(90, 120, 160));
      cv::circle(image, {200 + (i % 50) - 25, 150}, 60, cv::Scalar(200, 180, 255), cv::FILLED);
      cv::putText(image, std::to_string(i), {10, 40}, cv::FONT_HERSHEY_SIMPLEX, 1.0, {255, 255, 255}, 2);
      writer.write(image);
    }
    return p;
  }();
  return path;
}

/// 1280x720 MJPEG, 100 frames (4 s) of the committed clip upscaled, as a webcam recording; written once.
std::string hd_mjpeg_clip() {
  static std::string path = [] {
    std::string p = (std::filesystem::temp_directory_path() / "toonface_bench_capture_1280x720.avi").string();
    if (!test::write_mjpeg_avi(p, test::synthetic_human_frames(TOONFACE_SOURCE_DIR, 100), 25.0))
      return std::string();
    return p;
  }();
  return path;
}

/// Decodes a whole clip as fast as possible; reports ms per decoded frame (BGR8 out).
void decode(benchmark::State& state, const std::string& path, cv::Size fit = {}) {
  if (path.empty()) {
    state.SkipWithError("clip absent (set TOONFACE_DATA)");
    return;
  }
  long frames = 0;
  double wall_ms = 0.0;  // wall clock: FFmpeg decodes on its own threads, so CPU time of this one lies
  for (auto _ : state) {
    auto start = CaptureClock::now();
    VideoFileSource source(path, {.fit = fit});
    source.open();
    while (auto frame = source.next()) {
      benchmark::DoNotOptimize(frame->image.data);
      ++frames;
    }
    wall_ms += ms_between(start, CaptureClock::now());
    state.counters["width"] = source.info().size.width;
  }
  state.counters["frames"] = static_cast<double>(frames) / state.iterations();
  state.counters["ms_per_frame"] = frames > 0 ? wall_ms / frames : 0.0;
}

void BM_DecodeCap12(benchmark::State& state) { decode(state, clip_path("cap12_edit.webm")); }
void BM_DecodeCap13(benchmark::State& state) { decode(state, clip_path("cap13_edit2.webm")); }
void BM_DecodeRenderedMjpeg400x300(benchmark::State& state) { decode(state, rendered_clip()); }
// The 720p MJPEG clip: OpenCV's FFmpeg decode at full size (the old path), the same plus the one
// INTER_AREA resize a tracker bounded to 640x480 would need, and JpegDecoder at full size and fitted.
void BM_DecodeMjpeg720pOpenCvFull(benchmark::State& state) { decode(state, hd_mjpeg_clip()); }
void BM_DecodeMjpeg720pTurboFull(benchmark::State& state) { decode(state, hd_mjpeg_clip(), {1280, 720}); }
void BM_DecodeMjpeg720pTurboFit640x480(benchmark::State& state) {
  decode(state, hd_mjpeg_clip(), {640, 480});
}

/// One frame of the committed clip at 1280x720, as a camera would send it.
cv::Mat hd_camera_image() {
  std::vector<cv::Mat> frames = test::synthetic_human_frames(TOONFACE_SOURCE_DIR, 1);
  return frames.empty() ? cv::Mat(720, 1280, CV_8UC3, cv::Scalar(90, 120, 160)) : frames[0];
}

std::vector<unsigned char> hd_camera_jpeg() {
  std::vector<unsigned char> jpeg;
  cv::imencode(".jpg", hd_camera_image(), jpeg, {cv::IMWRITE_JPEG_QUALITY, 80});
  return jpeg;
}

/// The 720p image as YUYV (through OpenCV's BGR->I420, BT.601 like its YUV2BGR_YUYV).
std::vector<std::uint8_t> hd_camera_yuyv() {
  cv::Mat i420;
  cv::cvtColor(hd_camera_image(), i420, cv::COLOR_BGR2YUV_I420);
  const int w = 1280, h = 720;
  const std::uint8_t* y_plane = i420.ptr<std::uint8_t>();
  const std::uint8_t* u_plane = y_plane + w * h;
  const std::uint8_t* v_plane = u_plane + w * h / 4;
  std::vector<std::uint8_t> data(std::size_t(w) * h * 2);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; x += 2) {
      std::uint8_t* p = data.data() + (std::size_t(y) * w + x) * 2;
      p[0] = y_plane[y * w + x];
      p[1] = u_plane[(y / 2) * (w / 2) + x / 2];
      p[2] = y_plane[y * w + x + 1];
      p[3] = v_plane[(y / 2) * (w / 2) + x / 2];
    }
  return data;
}

// One 720p camera buffer, MJPEG: cv::imdecode (the old path) + INTER_AREA to 640x360, and JpegDecoder
// at full size and at fit 640x480 (DCT 1/2).
void BM_CameraMjpeg720pImdecodeResize(benchmark::State& state) {
  std::vector<unsigned char> jpeg = hd_camera_jpeg();
  for (auto _ : state) {
    cv::Mat bgr = cv::imdecode(jpeg, cv::IMREAD_COLOR), small;
    cv::resize(bgr, small, {640, 360}, 0.0, 0.0, cv::INTER_AREA);
    benchmark::DoNotOptimize(small.data);
  }
  state.counters["jpeg_bytes"] = static_cast<double>(jpeg.size());
}

void BM_CameraMjpeg720pJpegDecoder(benchmark::State& state) {
  std::vector<unsigned char> jpeg = hd_camera_jpeg();
  JpegDecoder decoder;
  const cv::Size fit(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  for (auto _ : state) {
    cv::Mat bgr = decoder.decode(jpeg.data(), jpeg.size(), fit);
    benchmark::DoNotOptimize(bgr.data);
  }
}

// One 720p YUYV buffer: cvtColor + INTER_AREA to 640x360 (the old path plus a resize) against
// yuyv_to_bgr at fit 640x480 (2x2 blocks, one pass).
void BM_CameraYuyv720pCvtColorResize(benchmark::State& state) {
  std::vector<std::uint8_t> yuyv = hd_camera_yuyv();
  cv::Mat bgr, small;
  for (auto _ : state) {
    cv::cvtColor(cv::Mat(720, 1280, CV_8UC2, yuyv.data()), bgr, cv::COLOR_YUV2BGR_YUYV);
    cv::resize(bgr, small, {640, 360}, 0.0, 0.0, cv::INTER_AREA);
    benchmark::DoNotOptimize(small.data);
  }
}

void BM_CameraYuyv720pFit(benchmark::State& state) {
  std::vector<std::uint8_t> yuyv = hd_camera_yuyv();
  const cv::Size fit(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  for (auto _ : state) {
    cv::Mat bgr = yuyv_to_bgr(yuyv.data(), {1280, 720}, 1280 * 2, fit);
    benchmark::DoNotOptimize(bgr.data);
  }
}

/// turbojpeg flags on the 720p camera JPEG at scale range(1)/8: time, and the mean absolute difference
/// (of 255) from the accurate default. Why JpegDecoder keeps the accurate IDCT (jpeg_decoder.cpp).
void BM_TurboJpeg720pFlags(benchmark::State& state) {
  std::vector<unsigned char> jpeg = hd_camera_jpeg();
  const int flags = static_cast<int>(state.range(0));
  const int w = 1280 * static_cast<int>(state.range(1)) / 8, h = 720 * static_cast<int>(state.range(1)) / 8;
  tjhandle handle = tjInitDecompress();
  cv::Mat accurate(h, w, CV_8UC3), out(h, w, CV_8UC3);
  tjDecompress2(handle, jpeg.data(), jpeg.size(), accurate.data, w, 0, h, TJPF_BGR, 0);
  for (auto _ : state) {
    tjDecompress2(handle, jpeg.data(), jpeg.size(), out.data, w, 0, h, TJPF_BGR, flags);
    benchmark::DoNotOptimize(out.data);
  }
  tjDestroy(handle);
  state.counters["mean_abs_diff"] = test::mean_abs_diff(out, accurate);
}

/// What V4l2CameraSource does to each camera buffer: YUYV -> BGR (cvtColor) or MJPEG -> BGR
/// (cv::imdecode), at 640x480, on a camera-like image.
cv::Mat camera_like_image() {
  cv::Mat image(480, 640, CV_8UC3);
  cv::randu(image, 0, 255);
  cv::GaussianBlur(image, image, {0, 0}, 3.0);  // smooth like a real scene, so JPEG sizes are realistic
  return image;
}

void BM_CameraYuyvToBgr640x480(benchmark::State& state) {
  cv::Mat yuyv(480, 640, CV_8UC2), bgr;  // the conversion's cost does not depend on the pixels
  cv::randu(yuyv, 0, 255);
  for (auto _ : state) {
    cv::cvtColor(yuyv, bgr, cv::COLOR_YUV2BGR_YUYV);
    benchmark::DoNotOptimize(bgr.data);
  }
}

void BM_CameraMjpegDecode640x480(benchmark::State& state) {
  std::vector<unsigned char> jpeg;
  cv::imencode(".jpg", camera_like_image(), jpeg, {cv::IMWRITE_JPEG_QUALITY, 80});
  for (auto _ : state) {
    cv::Mat bgr = cv::imdecode(jpeg, cv::IMREAD_COLOR);
    benchmark::DoNotOptimize(bgr.data);
  }
  state.counters["jpeg_bytes"] = static_cast<double>(jpeg.size());
}

/// A paced source (frames at the file's own rate, like a camera) feeding the capture thread; the
/// consumer waits on the slot, takes each frame and does range(0) ms of work. Latency = take time -
/// the frame's arrival time (when the source handed it out).
void BM_SlotHandoffLatency(benchmark::State& state) {
  std::string path = clip_path("cap13_edit2.webm");
  if (path.empty()) path = rendered_clip();
  const long frames_per_run = 75;  // 3 s at 25 fps
  const auto work = std::chrono::milliseconds(state.range(0));
  std::vector<double> latencies;
  long dropped = 0, captured = 0;
  for (auto _ : state) {
    VideoFileSource source(path, {.pacing = Pacing::source_rate});
    CaptureThread thread(source);
    thread.start();
    long taken = 0;
    while (taken < frames_per_run && !thread.done()) {
      auto frame = thread.wait_take(std::chrono::milliseconds(500));
      if (!frame) continue;
      latencies.push_back(ms_between(frame->arrival, CaptureClock::now()));
      ++taken;
      if (work.count() > 0) {
        auto until = CaptureClock::now() + work;  // busy, like tracking + rendering
        while (CaptureClock::now() < until) {
        }
      }
    }
    thread.stop();
    dropped += thread.status().frames_dropped;
    captured += thread.status().frames_captured;
  }
  state.counters["handoff_ms_median"] = percentile(latencies, 0.5);
  state.counters["handoff_ms_p95"] = percentile(latencies, 0.95);
  state.counters["handoff_ms_max"] = percentile(latencies, 1.0);
  state.counters["frames"] = static_cast<double>(latencies.size());
  state.counters["dropped"] = static_cast<double>(dropped);
  state.counters["captured"] = static_cast<double>(captured);
}

}  // namespace

BENCHMARK(BM_DecodeCap12)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();
BENCHMARK(BM_DecodeCap13)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();
BENCHMARK(BM_DecodeRenderedMjpeg400x300)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();
BENCHMARK(BM_DecodeMjpeg720pOpenCvFull)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();
BENCHMARK(BM_DecodeMjpeg720pTurboFull)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();
BENCHMARK(BM_DecodeMjpeg720pTurboFit640x480)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();
BENCHMARK(BM_CameraYuyvToBgr640x480)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CameraMjpegDecode640x480)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CameraMjpeg720pImdecodeResize)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CameraMjpeg720pJpegDecoder)
    ->Args({0, 0})
    ->Args({640, 480})
    ->Args({320, 240})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CameraYuyv720pCvtColorResize)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CameraYuyv720pFit)
    ->Args({0, 0})
    ->Args({640, 480})
    ->Args({320, 240})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_TurboJpeg720pFlags)
    ->ArgsProduct({{0, TJFLAG_FASTDCT, TJFLAG_FASTUPSAMPLE, TJFLAG_FASTDCT | TJFLAG_FASTUPSAMPLE}, {8, 4}})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SlotHandoffLatency)->Arg(0)->Arg(5)->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime();

BENCHMARK_MAIN();
