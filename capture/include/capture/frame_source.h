#pragma once
// The one interface every image producer (camera, video file, image sequence) implements.
#include "capture/frame.h"

#include <opencv2/core.hpp>

#include <optional>
#include <string>

namespace toonface {

/// What a FrameSource tells about itself once open.
struct SourceInfo {
  std::string name;                 ///< what to show a user: a path, or "camera name (/dev/video0)"
  cv::Size size;                    ///< size of the frames handed out, in pixels
  double fps = 0.0;                 ///< nominal frames per second (0 if unknown)
  std::optional<long> frame_count;  ///< exact number of frames when known (never a container's guess)
  cv::Size native_size;             ///< the source's own size (larger than size when shrunk to a fit)
};

/// Why a stream stopped giving frames.
enum class StreamEnd {
  none,         ///< still running (or never opened)
  finished,     ///< the normal end: last frame of a file or sequence
  truncated,    ///< a file ended before its header said it would (the frames so far were delivered)
  device_lost,  ///< a camera disappeared or stopped delivering; close() and open() again to retry
  interrupted,  ///< interrupt() was called
};

/// The state of a stream once next() returned std::nullopt.
struct EndOfStream {
  StreamEnd reason = StreamEnd::none;
  std::string message;  ///< one line for the user; empty for a plain StreamEnd::finished
};

/// \brief A source of frames: open it, pull frames with next() until it returns std::nullopt, close it.
///
/// Requires: one thread calls open/next/close; interrupt() may be called from any thread.
/// Ensures: every failure to start is a std::runtime_error naming the source; a stream that ends
/// (normally, truncated, device lost) makes next() return std::nullopt with end() saying why, and
/// never blocks longer than the source's timeout.
class FrameSource {
 public:
  virtual ~FrameSource() = default;

  /// \brief Opens (or re-opens after close(), which is how a lost camera is retried).
  /// \throw std::runtime_error with a one-line reason naming the source.
  virtual void open() = 0;

  /// \brief The next frame, or std::nullopt at the end of the stream (see end()).
  /// \pre is_open()
  /// \throw std::runtime_error on an error that is not an end of stream (e.g. an unreadable image).
  virtual std::optional<Frame> next() = 0;

  /// \brief Releases the file or device; safe to call twice.
  virtual void close() = 0;

  virtual bool is_open() const = 0;

  /// \brief Size, rate, count and name. \pre is_open() (or was open: values stay after an end).
  virtual SourceInfo info() const = 0;

  /// \brief Why the stream ended; reason StreamEnd::none while frames still come.
  virtual EndOfStream end() const = 0;

  /// \brief Makes a next() blocked in another thread return std::nullopt soon (StreamEnd::interrupted).
  /// Thread-safe. The flag is cleared by open().
  virtual void interrupt() = 0;
};

/// \brief "finished", "truncated", ... for messages and reports.
const char* to_string(StreamEnd reason);

}  // namespace toonface
