#include "capture/capture_thread.h"

#include <stdexcept>

namespace toonface {

const char* to_string(CaptureState state) {
  switch (state) {
    case CaptureState::idle:
      return "idle";
    case CaptureState::running:
      return "running";
    case CaptureState::ended:
      return "ended";
    case CaptureState::failed:
      return "failed";
    case CaptureState::stopped:
      return "stopped";
  }
  return "unknown";
}

CaptureThread::CaptureThread(FrameSource& source, SlotPolicy policy) : source_(source), policy_(policy) {}

CaptureThread::~CaptureThread() { stop(); }

void CaptureThread::start() {
  if (thread_.joinable()) {
    {
      std::lock_guard lock(mutex_);
      if (status_.state == CaptureState::running) throw std::logic_error("capture thread is already running");
    }
    thread_.join();  // it ended on its own
  }
  // An interrupted source stays interrupted until it is opened again.
  if (!source_.is_open() || source_interrupted_) source_.open();
  source_interrupted_ = false;
  {
    std::lock_guard lock(mutex_);
    slot_.reset();
    status_ = {};
    status_.state = CaptureState::running;
    stop_requested_ = false;
  }
  thread_ = std::thread([this] { run(); });
}

void CaptureThread::stop() {
  if (!thread_.joinable()) return;
  {
    std::lock_guard lock(mutex_);
    stop_requested_ = true;
  }
  source_.interrupt();
  source_interrupted_ = true;
  slot_free_.notify_all();
  thread_.join();
  std::lock_guard lock(mutex_);
  if (status_.state == CaptureState::running) status_.state = CaptureState::stopped;
  frame_ready_.notify_all();
}

void CaptureThread::run() {
  while (true) {
    std::optional<Frame> frame;
    try {
      frame = source_.next();
    } catch (const std::exception& e) {
      std::lock_guard lock(mutex_);
      status_.state = CaptureState::failed;
      status_.message = e.what();
      frame_ready_.notify_all();
      return;
    }
    std::unique_lock lock(mutex_);
    if (!frame) {
      EndOfStream end = source_.end();
      status_.state = stop_requested_ ? CaptureState::stopped : CaptureState::ended;
      status_.end = end.reason;
      status_.message = end.message;
      frame_ready_.notify_all();
      return;
    }
    if (policy_ == SlotPolicy::every_frame) slot_free_.wait(lock, [&] { return !slot_ || stop_requested_; });
    if (stop_requested_) {
      status_.state = CaptureState::stopped;
      frame_ready_.notify_all();
      return;
    }
    if (slot_) ++status_.frames_dropped;
    slot_ = std::move(frame);
    ++status_.frames_captured;
    frame_ready_.notify_all();
  }
}

bool CaptureThread::over_locked() const {
  return status_.state != CaptureState::running && status_.state != CaptureState::idle;
}

std::optional<Frame> CaptureThread::try_take() {
  std::optional<Frame> frame;
  {
    std::lock_guard lock(mutex_);
    if (!slot_) return std::nullopt;
    frame = std::move(slot_);
    slot_.reset();
    ++status_.frames_taken;
  }
  slot_free_.notify_all();
  return frame;
}

std::optional<Frame> CaptureThread::wait_take(std::chrono::milliseconds timeout) {
  std::optional<Frame> frame;
  {
    std::unique_lock lock(mutex_);
    if (!frame_ready_.wait_for(lock, timeout, [&] { return slot_.has_value() || over_locked(); }))
      return std::nullopt;
    if (!slot_) return std::nullopt;
    frame = std::move(slot_);
    slot_.reset();
    ++status_.frames_taken;
  }
  slot_free_.notify_all();
  return frame;
}

CaptureStatus CaptureThread::status() const {
  std::lock_guard lock(mutex_);
  return status_;
}

bool CaptureThread::done() const {
  std::lock_guard lock(mutex_);
  return over_locked() && !slot_;
}

}  // namespace toonface
