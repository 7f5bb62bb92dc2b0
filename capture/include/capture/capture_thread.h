#pragma once
// A thread that pulls frames from a FrameSource into a one-frame slot, so a slow consumer always gets
// the newest frame instead of a queue of old ones.
#include "capture/frame_source.h"

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

namespace toonface {

/// What the capture thread does when the slot still holds a frame nobody took.
enum class SlotPolicy {
  latest,       ///< overwrite it and count it dropped (live use: never show an old frame)
  every_frame,  ///< wait until it is taken (offline replay: decode ahead by one frame, drop nothing)
};

/// Where the capture thread is.
enum class CaptureState {
  idle,     ///< not started
  running,  ///< pulling frames
  ended,    ///< the source ended (finished, truncated, device lost): see CaptureStatus::end
  failed,   ///< the source threw: see CaptureStatus::message
  stopped,  ///< stop() was called
};

/// A snapshot of the capture thread for the consumer.
struct CaptureStatus {
  CaptureState state = CaptureState::idle;
  StreamEnd end = StreamEnd::none;  ///< why the source ended (state ended)
  std::string message;              ///< the source's end message, or the error text (state failed)
  long frames_captured = 0;         ///< frames the source delivered since start()
  long frames_dropped = 0;          ///< frames overwritten before anyone took them
  long frames_taken = 0;            ///< frames the consumer took
};

/// \brief Runs a FrameSource on its own thread into a bounded latest-frame slot.
///
/// Represents: one producer thread and one slot holding at most one frame.
/// Requires: \p source outlives the CaptureThread; while it runs, only the capture thread touches the
/// source (other threads use this class). One consumer thread takes frames.
/// Ensures: take/wait_take hand out each frame at most once, newest first, in increasing index; with
/// SlotPolicy::latest the producer never waits for the consumer and every overwritten frame counts in
/// frames_dropped (captured = taken + dropped + the one possibly in the slot); the end of the stream
/// and errors thrown by the source are reported in status(), never thrown on the consumer's thread;
/// stop() interrupts the source and joins within about one source poll slice (5-50 ms).
class CaptureThread {
 public:
  explicit CaptureThread(FrameSource& source, SlotPolicy policy = SlotPolicy::latest);
  ~CaptureThread();
  CaptureThread(const CaptureThread&) = delete;
  CaptureThread& operator=(const CaptureThread&) = delete;

  /// \brief Opens the source if it is not open (or was interrupted by stop()), then starts pulling
  /// frames. Counters restart. After a StreamEnd::device_lost, start() again is the retry.
  /// \pre not running
  /// \throw std::runtime_error from the source's open() (on the caller's thread, before any thread
  /// starts); std::logic_error if already running.
  void start();

  /// \brief Interrupts the source and joins the thread. Safe to call twice or before start().
  void stop();

  /// \brief The newest frame not taken yet, without waiting; std::nullopt if there is none.
  std::optional<Frame> try_take();

  /// \brief The newest frame not taken yet, waiting up to \p timeout for one to arrive.
  /// \return std::nullopt on timeout or when the stream is over (check status() or done()).
  std::optional<Frame> wait_take(std::chrono::milliseconds timeout);

  CaptureStatus status() const;

  /// \brief True once the thread no longer runs (ended, failed, stopped) and no frame waits in the slot.
  bool done() const;

 private:
  void run();
  bool over_locked() const;

  FrameSource& source_;
  SlotPolicy policy_;
  mutable std::mutex mutex_;
  std::condition_variable frame_ready_;  // consumer waits: a frame arrived or the stream is over
  std::condition_variable slot_free_;    // producer waits (every_frame): the slot was emptied or stop
  std::optional<Frame> slot_;
  CaptureStatus status_;
  bool stop_requested_ = false;
  bool source_interrupted_ = false;  // only touched by the owner's thread (start/stop)
  std::thread thread_;
};

/// \brief "running", "ended", ... for messages and reports.
const char* to_string(CaptureState state);

}  // namespace toonface
