#pragma once
// 1280x720 MJPEG clips made at test time from the committed recordings/synthetic_human.mp4 (640x480
// H.264), the way a webcam or `ffmpeg -c:v mjpeg` would write them; for tests and benchmarks of the
// scaled decode.
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <string>
#include <vector>

namespace toonface::test {

/// The first \p count frames of recordings/synthetic_human.mp4 below \p source_root, resized to \p size
/// (INTER_LINEAR: an upscale, like a sharper camera would give); empty if the clip cannot be read.
inline std::vector<cv::Mat> synthetic_human_frames(const std::string& source_root, int count,
                                                   cv::Size size = {1280, 720}) {
  cv::VideoCapture video(source_root + "/recordings/synthetic_human.mp4", cv::CAP_FFMPEG);
  std::vector<cv::Mat> frames;
  for (cv::Mat frame; static_cast<int>(frames.size()) < count && video.read(frame) && !frame.empty();) {
    cv::Mat resized;
    cv::resize(frame, resized, size, 0.0, 0.0, cv::INTER_LINEAR);
    frames.push_back(resized);
  }
  return frames;
}

/// Writes \p frames as an MJPEG .avi (OpenCV's own writer, fourcc MJPG) at \p fps; \return success.
inline bool write_mjpeg_avi(const std::string& path, const std::vector<cv::Mat>& frames, double fps) {
  if (frames.empty()) return false;
  cv::VideoWriter writer(path, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps,
                         frames.front().size());
  if (!writer.isOpened()) return false;
  for (const cv::Mat& frame : frames) writer.write(frame);
  return true;
}

/// Mean absolute difference per channel value between two images of one size and type.
inline double mean_abs_diff(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  cv::Scalar m = cv::mean(diff);
  return (m[0] + m[1] + m[2]) / a.channels();
}

}  // namespace toonface::test
