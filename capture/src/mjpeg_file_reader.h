#pragma once
// Private: the compressed packets of a video file whose video stream is Motion-JPEG, read with
// libavformat, so that VideoFileSource can decode each one itself at the size it needs.
#include <opencv2/core.hpp>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

struct AVFormatContext;
struct AVPacket;

namespace toonface::detail {

/// One packet of the video stream; data stays valid until the next read() or the reader's end.
struct MjpegPacket {
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
  double timestamp_s = 0.0;  ///< presentation time (pts, else dts) from the stream start; NaN if none
};

/// \brief A video file's first video stream, as packets, when that stream is MJPEG.
///
/// Represents: one open libavformat demuxer positioned on the next packet.
/// Ensures: read() gives the video stream's packets in file order and returns false at the end of the
/// file or at a read error the demuxer cannot get past (a cut file); other streams are skipped.
class MjpegFileReader {
 public:
  /// \brief A reader of \p path, or nullptr when libavformat cannot open the file or its first video
  /// stream is not MJPEG (the caller then falls back to OpenCV's decode and its error messages).
  static std::unique_ptr<MjpegFileReader> open_if_mjpeg(const std::string& path);

  ~MjpegFileReader();
  MjpegFileReader(const MjpegFileReader&) = delete;
  MjpegFileReader& operator=(const MjpegFileReader&) = delete;

  /// \brief The next packet of the video stream. \return false at the end (see end_error()).
  bool read(MjpegPacket& packet);

  /// The stream's own frame size (its header; frames may say otherwise).
  cv::Size size() const { return size_; }
  /// Nominal rate as OpenCV's FFmpeg back end reports it (av_guess_frame_rate); 0 if unknown.
  double fps() const { return fps_; }
  /// The frame count the container claims: nb_frames, else duration x fps; 0 if it gives none.
  long container_frame_count() const { return container_count_; }
  /// Why read() last returned false: "" at a clean end of file, else FFmpeg's error text.
  const std::string& end_error() const { return end_error_; }

 private:
  MjpegFileReader() = default;

  AVFormatContext* format_ = nullptr;
  AVPacket* packet_ = nullptr;
  int stream_ = -1;
  double time_base_s_ = 0.0;
  std::int64_t start_time_ = 0;
  cv::Size size_;
  double fps_ = 0.0;
  long container_count_ = 0;
  std::string end_error_;
};

}  // namespace toonface::detail
