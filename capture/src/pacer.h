#pragma once
// Private: sleeping until a recorded frame is due, in short slices so interrupt() takes effect fast.
#include "capture/frame.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <thread>

namespace toonface::detail {

/// \brief Sleeps until \p due or until \p interrupted is set. \return false if interrupted.
inline bool sleep_until_due(CaptureClock::time_point due, const std::atomic<bool>& interrupted) {
  constexpr auto slice = std::chrono::milliseconds(5);
  while (!interrupted.load(std::memory_order_relaxed)) {
    auto now = CaptureClock::now();
    if (now >= due) return true;
    std::this_thread::sleep_until(std::min(due, now + slice));
  }
  return false;
}

/// \brief Paces frames at their source times: the first frame is due at once, frame t at
/// start + (t - t_first). When a frame is already more than \p max_lag late (a slow consumer in
/// blocking mode), the clock restarts from it instead of bursting to catch up, as a camera would.
/// \return false if interrupted.
inline bool pace(double timestamp_s, bool first, CaptureClock::time_point& start, double& first_s,
                 const std::atomic<bool>& interrupted) {
  constexpr double max_lag_s = 0.5;
  auto now = CaptureClock::now();
  if (first) {
    start = now;
    first_s = timestamp_s;
    return !interrupted.load();
  }
  auto due = start + std::chrono::duration_cast<CaptureClock::duration>(
                         std::chrono::duration<double>(timestamp_s - first_s));
  if (std::chrono::duration<double>(now - due).count() > max_lag_s) {
    start = now;
    first_s = timestamp_s;
    return !interrupted.load();
  }
  return sleep_until_due(due, interrupted);
}

}  // namespace toonface::detail
