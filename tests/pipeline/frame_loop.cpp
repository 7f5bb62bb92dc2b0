// The frame loop (tools/pipeline/include/pipeline/frame_loop.h): solved faces from a feed, the hooks, the
// drive, the render only when wanted, and sinks that fail without stopping the others. No data needed.
#include "toy_rig.h"

#include <avatar/builtin.h>
#include <pipeline/file_sinks.h>
#include <pipeline/frame_loop.h>
#include <pipeline/output_sinks.h>

#include "../capture/fake_v4l2_device.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <vector>

using namespace toonface;
using toonface::test::FakeCamera;
using toonface::test::FakeV4l2Device;

namespace {

/// A feed of \p n solved faces whose jawOpen rises 0, 0.1, 0.2, ...
class RampFeed : public FrameFeed {
 public:
  explicit RampFeed(int n) : n_(n) {}
  std::optional<FeedFrame> next() override {
    if (i_ >= n_) return std::nullopt;
    FeedFrame f;
    f.frame.index = i_;
    f.frame.timestamp_s = i_ / 25.0;
    FaceFrame face;
    face.tracked = i_ % 2 == 0;
    face.arkit[size_t(arkit_index("jawOpen"))] = 0.1 * i_;
    f.face = face;
    ++i_;
    return f;
  }
  bool ended() const override { return i_ >= n_; }

 private:
  int n_, i_ = 0;
};

/// Keeps what it was given; throws at frame \p fail_at (never when negative).
class KeepingSink : public Sink {
 public:
  KeepingSink(std::string key, bool image, int fail_at = -1)
      : key_(std::move(key)), image_(image), fail_at_(fail_at) {}
  std::string key() const override { return key_; }
  bool wants_image() const override { return image_; }
  void write(const PipelineFrame& frame) override {
    if (frame.index == fail_at_) throw std::runtime_error("device gone");
    indices.push_back(frame.index);
    jaw.push_back(frame.face.arkit[size_t(arkit_index("jawOpen"))]);
    images.push_back(!frame.image.empty());
  }
  void close() noexcept override { ++closed; }
  std::vector<long> indices;
  std::vector<double> jaw;
  std::vector<bool> images;
  int closed = 0;

 private:
  std::string key_;
  bool image_;
  int fail_at_;
};

Avatar cartoon_avatar() {
  Avatar a;
  a.rig = builtin_cartoon_rig();
  drive_by_name(a);
  return a;
}

Avatar toy_avatar() {
  Avatar a;
  a.rig = test::toy_rig();
  drive_by_name(a);
  return a;
}

}  // namespace

TEST(FrameLoop, EverySinkGetsEveryFrameInOrderAndAFailingOneStopsAlone) {
  const Avatar avatar = toy_avatar();
  FrameLoop loop("test", nullptr, avatar, nullptr);
  KeepingSink& good = loop.add_sink(std::make_unique<KeepingSink>("good", false));
  KeepingSink& bad = loop.add_sink(std::make_unique<KeepingSink>("bad", false, 3));
  RampFeed feed(8);
  const LoopResult& r = loop.run(feed);
  EXPECT_EQ(r.frames, 8);
  EXPECT_EQ(r.tracked, 4);
  EXPECT_EQ(good.indices, (std::vector<long>{0, 1, 2, 3, 4, 5, 6, 7}));
  EXPECT_EQ(bad.indices, (std::vector<long>{0, 1, 2}));
  EXPECT_EQ(bad.closed, 2);  // at its failure, and again (idempotent) at the end
  ASSERT_EQ(r.failures.size(), 1u);
  EXPECT_EQ(r.failures[0].key, "bad");
  EXPECT_EQ(r.failures[0].frame, 3);
  EXPECT_EQ(r.failures[0].message, "device gone");
  const nlohmann::json report = loop.report();
  EXPECT_EQ(report["outputs"]["bad"]["failed"]["frame"], 3);
  EXPECT_FALSE(report["outputs"]["good"].contains("failed"));
  EXPECT_EQ(report["outputs_failed"], 1);
}

TEST(FrameLoop, TheAdjustHookRunsBeforeTheDriveAndSkipDropsFrames) {
  const Avatar avatar = toy_avatar();
  FrameLoop loop("test", nullptr, avatar, nullptr);
  KeepingSink& sink = loop.add_sink(std::make_unique<KeepingSink>("s", false));
  std::vector<double> driven;
  loop.hooks().adjust = [](FaceFrame& face, double) { face.arkit[size_t(arkit_index("jawOpen"))] *= 0.5; };
  loop.hooks().skip = [](const FeedFrame& f) { return f.frame.index == 2; };
  loop.hooks().after_frame = [&](const PipelineFrame& f) { driven.push_back(f.avatar_weights[0]); };
  RampFeed feed(5);
  const LoopResult& r = loop.run(feed);
  EXPECT_EQ(r.frames, 4);
  EXPECT_EQ(r.skipped, 1);
  EXPECT_EQ(sink.indices, (std::vector<long>{0, 1, 3, 4}));
  ASSERT_EQ(driven.size(), 4u);
  for (size_t i = 0; i < driven.size(); ++i) {
    EXPECT_DOUBLE_EQ(sink.jaw[i], 0.05 * double(sink.indices[i]));
    EXPECT_DOUBLE_EQ(driven[i], sink.jaw[i]);  // the toy rig's expression 0 is jawOpen, gain 1
  }
}

TEST(FrameLoop, KeepGoingEndsTheRun) {
  const Avatar avatar = toy_avatar();
  FrameLoop loop("test", nullptr, avatar, nullptr);
  loop.hooks().keep_going = [&] { return loop.result().frames < 3; };
  RampFeed feed(10);
  EXPECT_EQ(loop.run(feed).frames, 3);
}

TEST(FrameLoop, CameraFramesWithoutAPuppeteerAreALogicError) {
  const Avatar avatar = toy_avatar();
  FrameLoop loop("test", nullptr, avatar, nullptr);
  class CameraFeed : public FrameFeed {
   public:
    std::optional<FeedFrame> next() override { return FeedFrame{}; }
    bool ended() const override { return false; }
  } feed;
  EXPECT_THROW(loop.step(feed), std::logic_error);
}

TEST(StageTimes, SumsWithinAFrameAndReportsQuantiles) {
  StageTimes t;
  for (int f = 0; f < 5; ++f) {
    t.add("solve", 1.0);
    t.add("solve", double(f));  // twice in one frame: summed
    t.add("render", 2.0);
    t.end_frame();
  }
  EXPECT_EQ(t.samples("solve"), (std::vector<double>{1, 2, 3, 4, 5}));
  EXPECT_DOUBLE_EQ(t.median("solve"), 3.0);
  EXPECT_DOUBLE_EQ(t.total("render"), 10.0);
  EXPECT_TRUE(t.samples("decode").empty());
  const nlohmann::json j = t.json();
  EXPECT_DOUBLE_EQ(j["solve"]["ms_p95"].get<double>(), 4.8);
  EXPECT_DOUBLE_EQ(percentile({}, 0.5), 0.0);
  EXPECT_DOUBLE_EQ(percentile({3, 1, 2}, 0.5), 2.0);
}

TEST(TakeFeed, GivesTheTakesWeightsAndHeadAsSolvedFaces) {
  LiveLinkTake take;
  take.weights.resize(3);
  take.head.resize(3);
  for (int f = 0; f < 3; ++f) {
    take.weights[size_t(f)][size_t(arkit_index("eyeBlinkLeft"))] = 0.25 * f;
    take.head[size_t(f)] = Eigen::Vector3d(0.1 * f, -0.1, 0.05);
  }
  TakeFeed feed(take, 50.0, true);
  for (int f = 0; f < 3; ++f) {
    const std::optional<FeedFrame> in = feed.next();
    ASSERT_TRUE(in && in->face);
    EXPECT_EQ(in->frame.index, f);
    EXPECT_DOUBLE_EQ(in->frame.timestamp_s, f / 50.0);
    EXPECT_DOUBLE_EQ(in->face->arkit[size_t(arkit_index("eyeBlinkLeft"))], 0.25 * f);
    EXPECT_DOUBLE_EQ(in->face->pose.yaw, 0.1 * f);
    EXPECT_DOUBLE_EQ(in->face->pose.pitch, -0.1);
  }
  EXPECT_FALSE(feed.next());
  EXPECT_TRUE(feed.ended());
  TakeFeed still(take, 50.0, false);
  EXPECT_DOUBLE_EQ(still.next()->face->pose.roll, 0.0);
}

TEST(FrameLoop, RendersOnlyWhenASinkWantsThePicture) {
  const Avatar avatar = cartoon_avatar();
  ViewOptions options;
  options.size = {160, 120};
  AvatarView view(avatar, options);
  FrameLoop blind("test", nullptr, avatar, &view);
  KeepingSink& data_only = blind.add_sink(std::make_unique<KeepingSink>("data", false));
  RampFeed feed(3);
  blind.run(feed);
  EXPECT_EQ(data_only.images, (std::vector<bool>{false, false, false}));
  EXPECT_TRUE(blind.result().stages.samples("render").empty());

  FrameLoop seeing("test", nullptr, avatar, &view);
  KeepingSink& pictures = seeing.add_sink(std::make_unique<KeepingSink>("pictures", true));
  RampFeed feed2(3);
  seeing.run(feed2);
  EXPECT_EQ(pictures.images, (std::vector<bool>{true, true, true}));
  EXPECT_EQ(seeing.last().image.size(), cv::Size(160, 120));
  EXPECT_EQ(seeing.result().stages.samples("render").size(), 3u);
}

TEST(FrameLoop, AVirtualCameraThatVanishesStopsAloneAndTheRecordingKeepsEveryFrame) {
  const Avatar avatar = cartoon_avatar();
  ViewOptions view_options;
  view_options.size = {160, 120};
  AvatarView view(avatar, view_options);
  FakeCamera loopback;
  loopback.card = "toonface";
  loopback.driver = "v4l2 loopback";
  loopback.capture = false;
  loopback.output = true;
  loopback.exclusive_caps = true;
  loopback.fail_write_after = 4;  // then write() fails (ENODEV by default: unplugged)
  loopback.write_errno = ENODEV;
  auto device = std::make_shared<FakeV4l2Device>();
  device->cameras["/dev/video42"] = loopback;
  VirtualCameraOptions vc;
  vc.path = "/dev/video42";
  vc.fps = 1000;  // pacing must not slow the test
  vc.pacing = PacingMode::drop;
  FrameLoop loop("test", nullptr, avatar, &view);
  loop.add_sink(std::make_unique<VirtualCameraSink>(device, vc, false));
  KeepingSink& kept = loop.add_sink(std::make_unique<KeepingSink>("kept", true));
  RampFeed feed(10);
  const LoopResult& r = loop.run(feed);
  EXPECT_EQ(kept.indices.size(), 10u);  // nothing else is lost
  ASSERT_EQ(r.failures.size(), 1u);
  EXPECT_EQ(r.failures[0].key, "virtual_camera");
  EXPECT_NE(r.failures[0].message.find("/dev/video42"), std::string::npos) << r.failures[0].message;
  EXPECT_EQ(device->cameras["/dev/video42"].written.size(), 4u);
}

TEST(RecordingSink, TakesAfterTheFirstAreNumbered) {
  EXPECT_EQ(take_path("out/live.mp4", 1), "out/live.mp4");
  EXPECT_EQ(take_path("out/live.mp4", 2), "out/live-2.mp4");
  EXPECT_EQ(take_path("live.mp4", 3), "live-3.mp4");
}
