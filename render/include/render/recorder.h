#pragma once
/// \file recorder.h
/// \brief Writes rendered frames (the avatar alone, or side by side with the camera) to a video file
/// (H.264 in mp4 through OpenCV's FFmpeg writer, MPEG-4 part 2 as the fallback), and the weights
/// that drove them to a CSV beside it. Both stay valid when recording stops early: on an error, a full
/// disk, or Ctrl-C (the app sets a flag, stops its loop and the recorder's destructor finalizes).

#include <render/rig_renderer.h>

#include <opencv2/core.hpp>

#include <cstdint>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

namespace toonface {

/// \brief How a Recorder encodes.
struct RecorderOptions {
  std::string codec = "auto";                   ///< "auto" (avc1, else mp4v), "avc1" or "mp4v"
  std::uintmax_t min_free_bytes = 32ull << 20;  ///< stop and finalize when the disk has less free space
};

/// \brief Where a Recorder's frames go: the encoder, behind an interface so that tests can inject a
/// failing one (a full disk cannot be staged here).
class VideoSink {
 public:
  virtual ~VideoSink() = default;
  /// \brief Starts a stream of \p size frames at \p fps. \throw std::runtime_error if it cannot.
  virtual void open(cv::Size size, double fps) = 0;
  /// \brief Appends one frame of the opened size. \throw std::runtime_error when it cannot be written.
  virtual void write(const cv::Mat& bgr) = 0;
  /// \brief Finalizes the stream (writes the index that makes the file playable). Idempotent, no throw.
  virtual void close() noexcept = 0;
  /// \brief The codec in use ("avc1", "mp4v"), empty before open().
  virtual std::string codec() const = 0;
};

/// \brief The real sink: OpenCV's FFmpeg video writer on \p path.
///
/// OpenCV's writer does not report failed writes, so before each frame it checks the free space of
/// the output's file system and refuses below options.min_free_bytes, leaving room to finalize.
std::unique_ptr<VideoSink> make_ffmpeg_sink(const std::string& path, const RecorderOptions& options = {});

/// \brief A video file being recorded.
///
/// Represents: one output file, opened (encoder started) at the first frame with that frame's size.
/// Requires: every frame the same size, CV_8UC3. Ensures: after close() or destruction -- also during
/// stack unwinding from an error -- the file holds every frame written so far and is playable; odd
/// frame sizes are padded to even ones (H.264 needs them); a recording without frames leaves no file.
class Recorder {
 public:
  /// \brief Checks that \p path can be written (creating it) and remembers \p fps (the source's rate).
  /// \throw std::invalid_argument for fps <= 0 or an unknown codec; std::runtime_error
  /// "cannot record to 'PATH': ..." if the folder is missing or the file is not writable.
  Recorder(const std::string& path, double fps, const RecorderOptions& options = {});
  /// \brief Records through \p sink (tests); \p path only names the recording in messages.
  Recorder(std::unique_ptr<VideoSink> sink, const std::string& path, double fps);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  /// \brief Appends \p bgr. \throw std::invalid_argument for an empty, non-BGR or resized frame;
  /// std::runtime_error "recording 'PATH' stopped after N frames: <why>; the file is finalized" when the
  /// sink fails (the file is closed first, so it stays playable); also when called after such a stop.
  void write(const cv::Mat& bgr);
  /// \brief Finalizes the file. Idempotent; never throws.
  void close() noexcept;

  int frames() const { return frames_; }
  double fps() const { return fps_; }
  const std::string& path() const { return path_; }
  std::string codec() const { return sink_ ? sink_->codec() : std::string(); }
  bool is_open() const { return !closed_; }

 private:
  std::unique_ptr<VideoSink> sink_;
  std::string path_;
  double fps_;
  bool remove_if_empty_ = false;
  cv::Size size_;  // the first frame's size (before padding)
  int frames_ = 0;
  bool closed_ = false;
  std::string failure_;
};

/// \brief The per-frame weights and pose that drove a recording, as CSV (one header line, then one
/// line per frame: frame,time_s,tracked,yaw,pitch,roll,tx,ty,tz,<expression names...>).
/// Each line is flushed, so the file is complete up to the last frame even if the process dies.
class WeightsCsv {
 public:
  /// \throw std::runtime_error "cannot write weights to 'PATH': ..." if the file cannot be created.
  WeightsCsv(const std::string& path, const std::vector<std::string>& names);
  /// \throw std::invalid_argument if weights.size() != names.size(); std::runtime_error on a failed write.
  void write(long frame, double time_s, bool tracked, const Eigen::VectorXd& weights,
             const RenderPose& pose = {});
  void close();
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  size_t count_;
  std::ofstream out_;
};

}  // namespace toonface
