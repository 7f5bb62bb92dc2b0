#pragma once
// A video file (anything OpenCV's FFmpeg back end reads) as a FrameSource.
#include "capture/frame_source.h"

#include <atomic>
#include <memory>
#include <string>

namespace cv {
class VideoCapture;
}

namespace toonface {

/// How fast a recorded source hands out frames.
enum class Pacing {
  as_fast_as_possible,  ///< each next() returns as soon as the frame is decoded (offline replay)
  source_rate,          ///< frames come out at their own timestamps, like a live camera would
};

/// Options of VideoFileSource.
struct VideoFileOptions {
  Pacing pacing = Pacing::as_fast_as_possible;
  /// Decode the whole file once in open() to know the exact frame count (about 0.15 ms per
  /// 400x300 frame). Without it info().frame_count is known only once the end is reached.
  bool count_frames = false;
};

/// \brief Frames of a video file, decoded with OpenCV's FFmpeg back end.
///
/// Represents: one video file read front to back.
/// Requires: a readable file with at least one decodable video frame.
/// Ensures: frames are BGR8 with timestamp_s = the frame's presentation time in seconds (gaps in a
/// variable-rate recording are kept); info().frame_count is the number of frames actually decoded (a
/// container's count can be wrong: cap12_edit.webm claims 1337 and holds 1316), known after the end or
/// at open() with count_frames; a file that ends well before the duration its header gives ends with
/// StreamEnd::truncated and a message saying where, after delivering every decodable frame.
class VideoFileSource : public FrameSource {
 public:
  explicit VideoFileSource(std::string path, VideoFileOptions options = {});
  ~VideoFileSource() override;

  /// \throw std::runtime_error if the file is missing, not a file, unreadable, not a video, or holds
  /// no decodable frame.
  void open() override;
  std::optional<Frame> next() override;
  void close() override;
  bool is_open() const override;
  SourceInfo info() const override;
  EndOfStream end() const override;
  void interrupt() override;

  /// \brief The frame count the container claims (0 if it gives none); may be wrong, see info().
  long container_frame_count() const { return container_count_; }

 private:
  bool read_frame(cv::Mat& image, double& timestamp_s);
  void finish();

  std::string path_;
  VideoFileOptions options_;
  std::unique_ptr<cv::VideoCapture> capture_;
  SourceInfo info_;
  EndOfStream end_;
  long container_count_ = 0;
  long delivered_ = 0;
  double last_timestamp_s_ = 0.0;
  cv::Mat pending_;  // the first frame, decoded by open() to validate the file
  double pending_timestamp_s_ = 0.0;
  bool has_pending_ = false;
  CaptureClock::time_point pace_start_{};
  double pace_first_s_ = 0.0;
  std::atomic<bool> interrupted_{false};
};

}  // namespace toonface
