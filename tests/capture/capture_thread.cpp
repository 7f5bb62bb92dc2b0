// CaptureThread: latest-frame slot semantics, drop counting, end and error reporting, prompt stop.
// Also run under ThreadSanitizer (build with -DTOONFACE_SANITIZE=thread).
#include "capture/capture_thread.h"
#include "capture/v4l2_camera_source.h"
#include "capture/video_file_source.h"

#include "fake_v4l2_device.h"
#include "test_data.h"

#include <opencv2/videoio.hpp>

#include <gtest/gtest.h>

#include <atomic>
#include <thread>

using namespace toonface;
using namespace std::chrono_literals;

namespace {

/// A source that makes `count` tiny frames, optionally slowly, failing or blocking at a given frame.
class ScriptedSource : public FrameSource {
 public:
  long count = 10;
  std::chrono::microseconds delay{0};
  long throw_at = -1;  ///< next() throws at this frame
  long block_at = -1;  ///< next() blocks at this frame until interrupt()
  bool open_fails = false;
  int opens = 0;

  void open() override {
    if (open_fails) throw std::runtime_error("scripted source cannot open");
    ++opens;
    open_ = true;
    next_ = 0;
    end_ = {};
    interrupted_ = false;
  }
  std::optional<Frame> next() override {
    if (next_ == block_at)
      while (!interrupted_) std::this_thread::sleep_for(1ms);
    if (interrupted_) {
      end_ = {StreamEnd::interrupted, "interrupted"};
      return std::nullopt;
    }
    if (next_ == throw_at) throw std::runtime_error("scripted failure at frame " + std::to_string(next_));
    if (next_ >= count) {
      end_ = {StreamEnd::finished, ""};
      return std::nullopt;
    }
    if (delay.count() > 0) std::this_thread::sleep_for(delay);
    Frame frame;
    frame.image = cv::Mat(4, 4, CV_8UC3, cv::Scalar::all(static_cast<double>(next_ % 256)));
    frame.index = next_++;
    frame.timestamp_s = frame.index / 25.0;
    frame.arrival = CaptureClock::now();
    return frame;
  }
  void close() override { open_ = false; }
  bool is_open() const override { return open_; }
  SourceInfo info() const override { return {"scripted", {4, 4}, 25.0, count}; }
  EndOfStream end() const override { return end_; }
  void interrupt() override { interrupted_ = true; }

 private:
  bool open_ = false;
  long next_ = 0;
  EndOfStream end_;
  std::atomic<bool> interrupted_{false};
};

/// Waits (bounded) until the thread is no longer running.
void wait_until_over(const CaptureThread& thread) {
  for (int i = 0; i < 5000 && thread.status().state == CaptureState::running; ++i)
    std::this_thread::sleep_for(1ms);
  ASSERT_NE(thread.status().state, CaptureState::running) << "capture thread did not finish";
}

}  // namespace

TEST(CaptureThread, SlowConsumerGetsTheNewestFrameAndDropsAreCounted) {
  ScriptedSource source;
  source.count = 50;
  CaptureThread thread(source);
  thread.start();
  wait_until_over(thread);
  EXPECT_FALSE(thread.done()) << "a frame still waits in the slot";
  auto frame = thread.try_take();
  ASSERT_TRUE(frame);
  EXPECT_EQ(frame->index, 49) << "only the newest frame is kept";
  EXPECT_FALSE(thread.try_take()) << "each frame is handed out once";
  CaptureStatus status = thread.status();
  EXPECT_EQ(status.state, CaptureState::ended);
  EXPECT_EQ(status.end, StreamEnd::finished);
  EXPECT_EQ(status.frames_captured, 50);
  EXPECT_EQ(status.frames_dropped, 49);
  EXPECT_EQ(status.frames_taken, 1);
  EXPECT_TRUE(thread.done());
  EXPECT_FALSE(thread.wait_take(1000ms)) << "returns at once when the stream is over";
}

TEST(CaptureThread, ConsumerNeverGetsAnOlderFrameAndCountsAddUp) {
  ScriptedSource source;
  source.count = 300;
  source.delay = 200us;
  CaptureThread thread(source);
  thread.start();
  long last = -1, received = 0;
  while (!thread.done()) {
    if (auto frame = thread.wait_take(100ms)) {
      EXPECT_GT(frame->index, last);
      last = frame->index;
      ++received;
      if (received % 7 == 0) std::this_thread::sleep_for(1ms);  // a consumer that falls behind now and then
    }
  }
  CaptureStatus status = thread.status();
  EXPECT_EQ(status.frames_captured, 300);
  EXPECT_EQ(status.frames_taken, received);
  EXPECT_EQ(status.frames_taken + status.frames_dropped, status.frames_captured);
  EXPECT_EQ(last, 299) << "the last frame is never dropped";
}

TEST(CaptureThread, EveryFramePolicyDeliversAllFramesInOrder) {
  ScriptedSource source;
  source.count = 100;
  CaptureThread thread(source, SlotPolicy::every_frame);
  thread.start();
  long expected = 0;
  while (!thread.done()) {
    if (auto frame = thread.wait_take(100ms)) {
      EXPECT_EQ(frame->index, expected++);
      if (expected % 10 == 0) std::this_thread::sleep_for(2ms);
    }
  }
  EXPECT_EQ(expected, 100);
  EXPECT_EQ(thread.status().frames_dropped, 0);
}

TEST(CaptureThread, SourceErrorsAreReportedNotThrown) {
  ScriptedSource source;
  source.throw_at = 3;
  CaptureThread thread(source, SlotPolicy::every_frame);
  thread.start();
  long received = 0;
  while (!thread.done())
    if (thread.wait_take(100ms)) ++received;
  EXPECT_EQ(received, 3);
  CaptureStatus status = thread.status();
  EXPECT_EQ(status.state, CaptureState::failed);
  EXPECT_EQ(status.message, "scripted failure at frame 3");
}

TEST(CaptureThread, StartRethrowsOpenErrorsOnTheCallersThread) {
  ScriptedSource source;
  source.open_fails = true;
  CaptureThread thread(source);
  EXPECT_THROW(thread.start(), std::runtime_error);
  EXPECT_EQ(thread.status().state, CaptureState::idle);
  thread.stop();  // harmless before a start
}

TEST(CaptureThread, WaitTakeTimesOutWhileTheSourceIsSilent) {
  ScriptedSource source;
  source.block_at = 0;
  CaptureThread thread(source);
  thread.start();
  EXPECT_FALSE(thread.wait_take(20ms));
  EXPECT_EQ(thread.status().state, CaptureState::running);
  thread.stop();
  EXPECT_EQ(thread.status().state, CaptureState::stopped);
}

TEST(CaptureThread, StopInterruptsABlockedSourceAndJoins) {
  ScriptedSource source;
  source.block_at = 5;
  CaptureThread thread(source);
  thread.start();
  while (thread.status().frames_captured < 5) std::this_thread::sleep_for(1ms);
  auto before = CaptureClock::now();
  thread.stop();
  // Generous bound: this checks "does not hang", not speed.
  EXPECT_LT(ms_between(before, CaptureClock::now()), 2000.0);
  EXPECT_EQ(thread.status().state, CaptureState::stopped);
  thread.stop();  // twice is fine
}

TEST(CaptureThread, StopWhileTheProducerWaitsForASlot) {
  ScriptedSource source;
  source.count = 1000;
  CaptureThread thread(source, SlotPolicy::every_frame);
  thread.start();
  while (thread.status().frames_captured < 1) std::this_thread::sleep_for(1ms);
  thread.stop();  // the producer is parked waiting for the consumer
  EXPECT_EQ(thread.status().state, CaptureState::stopped);
}

TEST(CaptureThread, RestartAfterStopReopensTheSource) {
  ScriptedSource source;
  source.block_at = 3;
  CaptureThread thread(source, SlotPolicy::every_frame);
  thread.start();
  ASSERT_TRUE(thread.wait_take(1000ms));
  thread.stop();
  thread.start();
  EXPECT_EQ(source.opens, 2);
  auto frame = thread.wait_take(1000ms);
  ASSERT_TRUE(frame);
  EXPECT_EQ(frame->index, 0);
  thread.stop();
}

TEST(CaptureThread, PacedVideoFileThroughTheSlot) {
  std::string path = test::scratch_dir("thread_video") + "/clip.avi";
  {
    cv::VideoWriter writer(path, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 100.0,
                           {32, 32});
    for (int i = 0; i < 25; ++i) writer.write(cv::Mat(32, 32, CV_8UC3, cv::Scalar::all(i * 10)));
  }
  VideoFileSource source(path, {.pacing = Pacing::source_rate});
  CaptureThread thread(source);
  thread.start();
  long received = 0;
  while (!thread.done())
    if (auto frame = thread.wait_take(200ms)) {
      ++received;
      EXPECT_GE(ms_between(frame->arrival, CaptureClock::now()), 0.0);
    }
  CaptureStatus status = thread.status();
  EXPECT_EQ(status.end, StreamEnd::finished);
  EXPECT_EQ(status.frames_captured, 25);
  EXPECT_EQ(received + status.frames_dropped, 25);
}

TEST(CaptureThread, CameraLossEndsTheStreamAndStartRetries) {
  auto device = std::make_shared<test::FakeV4l2Device>();
  test::FakeCamera camera = test::typical_webcam();
  // YUYV only: the first use of OpenCV's imgcodecs (MJPEG) runs GDAL's one-time driver registration,
  // which ThreadSanitizer flags as a lock-order inversion inside libgdal itself (not our locks).
  camera.formats.erase(camera.formats.begin() + 1);
  camera.lose_after_frames = 4;
  device->cameras["/dev/video0"] = camera;
  V4l2CameraSource source(device, "/dev/video0", {.width = 320, .height = 240});
  CaptureThread thread(source, SlotPolicy::every_frame);
  thread.start();
  long received = 0;
  while (!thread.done())
    if (thread.wait_take(200ms)) ++received;
  EXPECT_EQ(received, 4);
  CaptureStatus status = thread.status();
  EXPECT_EQ(status.state, CaptureState::ended);
  EXPECT_EQ(status.end, StreamEnd::device_lost);
  EXPECT_NE(status.message.find("was disconnected"), std::string::npos) << status.message;
  device->cameras["/dev/video0"].lose_after_frames = -1;  // plugged back in
  thread.start();                                         // the retry
  EXPECT_TRUE(thread.wait_take(1000ms));
  thread.stop();
}
