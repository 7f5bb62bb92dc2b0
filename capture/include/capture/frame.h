#pragma once
// One captured image with where it sits in its stream (index, source time) and when it reached us.
#include <opencv2/core.hpp>

#include <chrono>

namespace toonface {

/// The clock all arrival times use (CLOCK_MONOTONIC on Linux, the clock V4L2 drivers stamp with).
using CaptureClock = std::chrono::steady_clock;

/// \brief One frame handed out by a FrameSource.
///
/// Represents: an 8-bit BGR image, its 0-based position in the stream, the time the source gives it
/// (the file position for videos and image sequences, the driver's timestamp for cameras) and the
/// moment the source handed it out on CaptureClock (for latency measurements).
/// Ensures (when produced by a FrameSource): image is CV_8UC3, non-empty and owns its pixels (it never
/// aliases a driver or decoder buffer, so it stays valid after the source moves on).
struct Frame {
  cv::Mat image;                       ///< BGR8 pixels
  long index = 0;                      ///< 0-based, counts frames handed out since open()
  double timestamp_s = 0.0;            ///< source time in seconds (file position or driver timestamp)
  CaptureClock::time_point arrival{};  ///< when the source handed the frame out
};

/// Milliseconds from \p earlier to \p later on CaptureClock.
inline double ms_between(CaptureClock::time_point earlier, CaptureClock::time_point later) {
  return std::chrono::duration<double, std::milli>(later - earlier).count();
}

}  // namespace toonface
