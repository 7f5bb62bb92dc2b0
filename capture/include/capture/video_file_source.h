#pragma once
// A video file (anything OpenCV's FFmpeg back end reads) as a FrameSource, optionally shrunk to fit a
// bound as it is decoded (MJPEG files through libjpeg-turbo's DCT scaling).
#include "capture/frame_source.h"

#include <atomic>
#include <memory>
#include <string>

namespace cv {
class VideoCapture;
}

namespace toonface {

class JpegDecoder;
namespace detail {
class MjpegFileReader;
}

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
  /// Frames handed out fit inside this size, aspect kept, never enlarged (0x0: the file's own size; a
  /// 0 side leaves that side free). An MJPEG stream is then decoded directly at a smaller DCT scale
  /// (see JpegDecoder: the largest scale that fits, so a frame may be smaller than fit_size); any
  /// other codec is decoded at full size and shrunk once with cv::INTER_AREA to fit_size.
  cv::Size fit{};
};

/// \brief Frames of a video file, decoded with OpenCV's FFmpeg back end, or, for an MJPEG stream read
/// with a fit, demuxed with libavformat and decoded with JpegDecoder at the scale that fits.
///
/// Represents: one video file read front to back.
/// Requires: a readable file with at least one decodable video frame.
/// Ensures: frames are BGR8 with timestamp_s = the frame's presentation time in seconds (gaps in a
/// variable-rate recording are kept); info().frame_count is the number of frames actually decoded (a
/// container's count can be wrong: cap12_edit.webm claims 1337 and holds 1316), known after the end or
/// at open() with count_frames; a file that ends well before the duration its header gives ends with
/// StreamEnd::truncated and a message saying where, after delivering every decodable frame; info().size
/// is the size of the frames handed out, info().native_size the stream's own; on the MJPEG path a
/// packet that does not decode (corrupt, cut) is skipped and counted in dropped_frames().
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
  /// \brief Packets skipped because they did not decode, since open(): MJPEG path only (OpenCV's
  /// decode skips bad packets without telling, so 0 there).
  long dropped_frames() const { return dropped_; }

 private:
  bool read_frame(cv::Mat& image, double& timestamp_s);
  bool decode_opencv(cv::Mat& image, double& timestamp_s);
  bool decode_mjpeg(cv::Mat& image, double& timestamp_s);
  long count_mjpeg_frames();
  void finish();

  std::string path_;
  VideoFileOptions options_;
  std::unique_ptr<cv::VideoCapture> capture_;       // every codec, or no fit
  std::unique_ptr<detail::MjpegFileReader> mjpeg_;  // an MJPEG stream read with a fit
  std::unique_ptr<JpegDecoder> jpeg_;
  SourceInfo info_;
  EndOfStream end_;
  long container_count_ = 0;
  long delivered_ = 0;
  long dropped_ = 0;
  double last_timestamp_s_ = 0.0;
  cv::Mat pending_;  // the first frame, decoded by open() to validate the file
  double pending_timestamp_s_ = 0.0;
  bool has_pending_ = false;
  CaptureClock::time_point pace_start_{};
  double pace_first_s_ = 0.0;
  std::atomic<bool> interrupted_{false};
};

}  // namespace toonface
