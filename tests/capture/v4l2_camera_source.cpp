// The V4L2 camera source against a fake device layer: listing, negotiation, buffer cycling, decoding,
// device loss (ENODEV, EIO, silence) and retry.
#include "capture/v4l2_camera_source.h"

#include "capture/jpeg_decoder.h"

#include "fake_v4l2_device.h"
#include "mjpeg_clip.h"

#include <gtest/gtest.h>

#include <thread>

using namespace toonface;
using test::FakeCamera;
using test::FakeV4l2Device;

namespace {

std::shared_ptr<FakeV4l2Device> device_with(FakeCamera camera, const std::string& path = "/dev/video0") {
  auto device = std::make_shared<FakeV4l2Device>();
  device->cameras[path] = std::move(camera);
  return device;
}

void expect_colour(const Frame& frame, long n, double tolerance) {
  cv::Scalar mean = cv::mean(frame.image), want = test::fake_frame_colour(n);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(mean[c], want[c], tolerance) << "frame " << n << " channel " << c;
}

std::string open_error(V4l2CameraSource& source) {
  try {
    source.open();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

CameraInfo info_of(FakeCamera camera) {
  auto device = device_with(std::move(camera));
  return list_cameras(*device).at(0);
}

}  // namespace

TEST(V4l2Listing, ListsCaptureDevicesWithNamesFormatsSizesAndRates) {
  auto device = device_with(test::typical_webcam());
  FakeCamera metadata = test::typical_webcam();
  metadata.capture = false;
  device->cameras["/dev/video1"] = metadata;
  std::vector<CameraInfo> cameras = list_cameras(*device);
  ASSERT_EQ(cameras.size(), 1u) << "the metadata node is not a camera";
  const CameraInfo& camera = cameras[0];
  EXPECT_EQ(camera.path, "/dev/video0");
  EXPECT_EQ(camera.name, "HD Webcam C525");
  EXPECT_EQ(camera.driver, "uvcvideo");
  ASSERT_EQ(camera.formats.size(), 2u);
  EXPECT_EQ(fourcc_to_string(camera.formats[0].fourcc), "YUYV");
  EXPECT_EQ(fourcc_to_string(camera.formats[1].fourcc), "MJPG");
  EXPECT_EQ(camera.formats[1].description, "Motion-JPEG");
  ASSERT_EQ(camera.formats[0].sizes.size(), 3u);
  EXPECT_EQ(camera.formats[0].sizes[2].width, 1280);
  EXPECT_EQ(camera.formats[0].sizes[2].fps, std::vector<double>{10.0});
  EXPECT_EQ(camera.formats[0].sizes[0].fps, (std::vector<double>{30.0, 15.0}));
  EXPECT_EQ(device->cameras["/dev/video0"].open_fds, 0) << "listing closes what it opens";
}

TEST(V4l2Listing, NoCameraIsAnEmptyListAndFindCameraSaysSo) {
  FakeV4l2Device none;
  EXPECT_TRUE(list_cameras(none).empty());
  try {
    find_camera(none);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no camera found"), std::string::npos) << e.what();
  }
  auto device = device_with(test::typical_webcam());
  EXPECT_EQ(find_camera(*device).path, "/dev/video0");
  EXPECT_EQ(find_camera(*device, "/dev/video0").name, "HD Webcam C525");
  try {
    find_camera(*device, "/dev/video5");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "no camera at /dev/video5 (cameras found: /dev/video0 HD Webcam C525)");
  }
}

TEST(V4l2Negotiation, PrefersExactSizeThenRateThenMjpeg) {
  CameraInfo webcam = info_of(test::typical_webcam());
  CameraFormat f = choose_camera_format(webcam, {.width = 640, .height = 480, .fps = 30});
  EXPECT_EQ(fourcc_to_string(f.fourcc), "MJPG") << "a tie on size and rate goes to MJPEG";
  EXPECT_EQ(f.width, 640);
  EXPECT_EQ(f.fps, 30.0);
  f = choose_camera_format(webcam, {.width = 1280, .height = 720, .fps = 30});
  EXPECT_EQ(fourcc_to_string(f.fourcc), "MJPG") << "YUYV reaches only 10 fps at 1280x720";
  f = choose_camera_format(webcam, {.width = 640, .height = 480, .fps = 15});
  EXPECT_EQ(f.fps, 15.0) << "the listed rate that matches";
  f = choose_camera_format(webcam, {.width = 700, .height = 500, .fps = 30});
  EXPECT_EQ(f.width, 640) << "nearest size when the asked one is not listed";

  FakeCamera yuyv_only = test::typical_webcam();
  yuyv_only.formats.erase(yuyv_only.formats.begin() + 1);
  f = choose_camera_format(info_of(yuyv_only), {.width = 1280, .height = 720, .fps = 30});
  EXPECT_EQ(fourcc_to_string(f.fourcc), "YUYV");
  EXPECT_EQ(f.width, 1280) << "the asked size wins over the rate";
  EXPECT_EQ(f.fps, 10.0) << "then the best rate it has";

  FakeCamera split;
  split.formats = {{V4L2_PIX_FMT_MJPEG, "Motion-JPEG", {{1280, 720, {30}}}},
                   {V4L2_PIX_FMT_YUYV, "YUYV", {{640, 480, {30}}}}};
  f = choose_camera_format(info_of(split), {.width = 640, .height = 480, .fps = 30});
  EXPECT_EQ(fourcc_to_string(f.fourcc), "YUYV") << "the exact size wins over the format";
}

TEST(V4l2Negotiation, NoDecodableFormatIsAClearError) {
  FakeCamera odd;
  odd.formats = {{V4L2_PIX_FMT_H264, "H.264", {{640, 480, {30}}}},
                 {V4L2_PIX_FMT_GREY, "Grey", {{640, 480, {30}}}}};
  try {
    choose_camera_format(info_of(odd), {});
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(),
                 "camera /dev/video0 offers no format toonface can decode (it offers H264, GREY; needs MJPEG "
                 "or YUYV)");
  }
  auto device = device_with(odd);
  V4l2CameraSource source(device, "/dev/video0");
  EXPECT_NE(open_error(source).find("no format toonface can decode"), std::string::npos);
  EXPECT_EQ(device->cameras["/dev/video0"].open_fds, 0) << "a failed open releases the device";
}

TEST(V4l2CameraSource, OpensWithTheNegotiatedFormatAndFewBuffers) {
  auto device = device_with(test::typical_webcam());
  V4l2CameraSource source(device, "/dev/video0", {.width = 640, .height = 480, .fps = 15, .buffers = 3});
  source.open();
  EXPECT_EQ(fourcc_to_string(source.format().fourcc), "MJPG");
  EXPECT_EQ(source.info().size, cv::Size(640, 480));
  EXPECT_EQ(source.info().fps, 15.0);
  EXPECT_EQ(device->cameras["/dev/video0"].last_fps, 15u) << "the rate was set with VIDIOC_S_PARM";
  EXPECT_EQ(source.buffer_count(), 3);
  EXPECT_EQ(source.info().name, "HD Webcam C525 (/dev/video0)");
  EXPECT_FALSE(source.info().frame_count.has_value());
}

TEST(V4l2CameraSource, KeepsWhatTheDriverAdjusted) {
  FakeCamera camera = test::typical_webcam();
  camera.enumerates_sizes = false;  // nothing listed: the request goes to the driver as is
  auto device = device_with(camera);
  V4l2CameraSource source(device, "/dev/video0", {.width = 800, .height = 600, .fps = 30});
  source.open();
  EXPECT_EQ(source.info().size, cv::Size(640, 480)) << "the driver's nearest size, not the asked one";
  auto frame = source.next();
  ASSERT_TRUE(frame);
  EXPECT_EQ(frame->image.size(), cv::Size(640, 480));
}

TEST(V4l2CameraSource, DriverGivingFewerBuffersIsFineButOneIsNot) {
  FakeCamera two = test::typical_webcam();
  two.max_buffers = 2;
  auto device = device_with(two);
  V4l2CameraSource source(device, "/dev/video0", {.buffers = 3});
  source.open();
  EXPECT_EQ(source.buffer_count(), 2);
  EXPECT_TRUE(source.next());

  FakeCamera one = test::typical_webcam();
  one.max_buffers = 1;
  auto device1 = device_with(one);
  V4l2CameraSource source1(device1, "/dev/video0");
  EXPECT_NE(open_error(source1).find("gave 1 buffer(s); need 2"), std::string::npos);
  EXPECT_EQ(device1->cameras["/dev/video0"].mapped, 0);
  EXPECT_EQ(device1->cameras["/dev/video0"].open_fds, 0);
}

TEST(V4l2CameraSource, MjpegFramesDecodeWithDriverTimestamps) {
  auto device = device_with(test::typical_webcam());
  V4l2CameraSource source(device, "/dev/video0", {.width = 320, .height = 240, .fps = 30});
  source.open();
  ASSERT_EQ(fourcc_to_string(source.format().fourcc), "MJPG");
  double previous = 0.0;
  for (long n = 0; n < 5; ++n) {
    auto frame = source.next();
    ASSERT_TRUE(frame);
    EXPECT_EQ(frame->index, n);
    EXPECT_EQ(frame->image.type(), CV_8UC3);
    EXPECT_EQ(frame->image.size(), cv::Size(320, 240));
    expect_colour(*frame, n, 3.0);
    // Driver timestamps are CLOCK_MONOTONIC, the clock of arrival times.
    double arrival_s = std::chrono::duration<double>(frame->arrival.time_since_epoch()).count();
    EXPECT_NEAR(frame->timestamp_s, arrival_s, 0.5);
    EXPECT_LE(frame->timestamp_s, arrival_s);
    EXPECT_GE(frame->timestamp_s, previous);
    previous = frame->timestamp_s;
  }
}

TEST(V4l2CameraSource, YuyvFramesConvertToBgr) {
  FakeCamera camera = test::typical_webcam();
  camera.formats.erase(camera.formats.begin() + 1);  // YUYV only
  auto device = device_with(camera);
  V4l2CameraSource source(device, "/dev/video0", {.width = 320, .height = 240, .fps = 30});
  source.open();
  ASSERT_EQ(fourcc_to_string(source.format().fourcc), "YUYV");
  for (long n = 0; n < 4; ++n) {
    auto frame = source.next();
    ASSERT_TRUE(frame);
    expect_colour(*frame, n, 3.0);
  }
}

TEST(V4l2CameraSource, CyclesEveryBufferAndHandsEachBackAtOnce) {
  auto device = device_with(test::typical_webcam());
  V4l2CameraSource source(device, "/dev/video0", {.width = 320, .height = 240, .fps = 30, .buffers = 3});
  source.open();
  for (int i = 0; i < 21; ++i) {
    ASSERT_TRUE(source.next());
    EXPECT_EQ(device->held_by_app_now(), 0) << "the buffer is requeued before next() returns";
  }
  FakeCamera& camera = device->cameras["/dev/video0"];
  ASSERT_EQ(camera.dequeues_per_buffer.size(), 3u);
  for (auto [index, count] : camera.dequeues_per_buffer) EXPECT_EQ(count, 7) << "buffer " << index;
  EXPECT_LE(camera.max_held_by_app, 1);
  EXPECT_EQ(camera.mapped, 3);
  source.close();
  EXPECT_EQ(camera.mapped, 0);
  EXPECT_EQ(camera.open_fds, 0);
}

TEST(V4l2CameraSource, CorruptFramesAreSkippedAndCounted) {
  FakeCamera camera = test::typical_webcam();
  camera.corrupt_frames = {2};
  auto device = device_with(camera);
  V4l2CameraSource source(device, "/dev/video0", {.width = 320, .height = 240});
  source.open();
  for (long n : {0L, 1L, 3L, 4L}) {
    auto frame = source.next();
    ASSERT_TRUE(frame);
    expect_colour(*frame, n, 3.0);
  }
  EXPECT_EQ(source.corrupt_frames(), 1);
}

TEST(V4l2CameraSource, DisconnectMidStreamEndsCleanly) {
  FakeCamera camera = test::typical_webcam();
  camera.lose_after_frames = 5;
  camera.lose_errno = ENODEV;
  auto device = device_with(camera);
  V4l2CameraSource source(device, "/dev/video0", {.width = 320, .height = 240});
  source.open();
  int frames = 0;
  while (source.next()) ++frames;
  EXPECT_EQ(frames, 5);
  EXPECT_EQ(source.end().reason, StreamEnd::device_lost);
  // Unplugged between DQBUF and QBUF: the dequeued frame is still delivered, then the stream ends.
  EXPECT_EQ(source.end().message,
            "camera HD Webcam C525 (/dev/video0) was disconnected (VIDIOC_QBUF: No such device)");
  EXPECT_FALSE(source.is_open());
  EXPECT_FALSE(source.next()) << "asking again is not an error";
  EXPECT_EQ(device->cameras["/dev/video0"].mapped, 0) << "buffers released";
  EXPECT_EQ(device->cameras["/dev/video0"].open_fds, 0) << "device closed";
}

TEST(V4l2CameraSource, IoErrorMidStreamEndsCleanly) {
  FakeCamera camera = test::typical_webcam();
  camera.lose_after_frames = 3;
  camera.lose_errno = EIO;
  camera.qbuf_fails_when_lost = false;  // this time the error shows at DQBUF
  auto device = device_with(camera);
  V4l2CameraSource source(device, "/dev/video0", {.width = 320, .height = 240});
  source.open();
  int frames = 0;
  while (source.next()) ++frames;
  EXPECT_EQ(frames, 3);
  EXPECT_EQ(source.end().reason, StreamEnd::device_lost);
  EXPECT_NE(source.end().message.find("stopped with an error (VIDIOC_DQBUF: Input/output error)"),
            std::string::npos)
      << source.end().message;
  EXPECT_EQ(device->cameras["/dev/video0"].open_fds, 0);
}

TEST(V4l2CameraSource, RetryFailsClearlyWhileUnpluggedAndWorksOncePluggedBack) {
  FakeCamera camera = test::typical_webcam();
  camera.lose_after_frames = 2;
  auto device = device_with(camera);
  V4l2CameraSource source(device, "/dev/video0", {.width = 320, .height = 240});
  source.open();
  while (source.next()) {
  }
  ASSERT_EQ(source.end().reason, StreamEnd::device_lost);
  FakeCamera& fake = device->cameras["/dev/video0"];
  fake.present = false;  // unplugged
  EXPECT_EQ(open_error(source), "camera /dev/video0 not found (unplugged?)");
  fake.present = true;  // plugged back in, working again
  fake.lose_after_frames = -1;
  source.open();
  auto frame = source.next();
  ASSERT_TRUE(frame);
  EXPECT_EQ(frame->index, 0) << "a new stream counts from 0";
  EXPECT_EQ(source.end().reason, StreamEnd::none);
}

TEST(V4l2CameraSource, SilentCameraEndsAfterTheTimeoutInsteadOfHanging) {
  FakeCamera camera = test::typical_webcam();
  camera.silent = true;
  auto device = device_with(camera);
  V4l2CameraSource source(device, "/dev/video0", {.width = 320, .height = 240, .timeout_ms = 200});
  source.open();
  EXPECT_FALSE(source.next());
  EXPECT_EQ(source.end().reason, StreamEnd::device_lost);
  EXPECT_EQ(source.end().message,
            "camera HD Webcam C525 (/dev/video0) delivered no frame for 0.2 s; stream ended");
}

TEST(V4l2CameraSource, InterruptWakesAWaitingNext) {
  FakeCamera camera = test::typical_webcam();
  camera.silent = true;
  auto device = device_with(camera);
  V4l2CameraSource source(device, "/dev/video0", {.width = 320, .height = 240, .timeout_ms = 60000});
  source.open();
  std::thread interrupter([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    source.interrupt();
  });
  EXPECT_FALSE(source.next());  // would take a minute without the interrupt
  interrupter.join();
  EXPECT_EQ(source.end().reason, StreamEnd::interrupted);
}

TEST(V4l2CameraSource, OpenErrorsNameTheCameraAndTheReason) {
  auto device = device_with(test::typical_webcam());
  device->cameras["/dev/video0"].busy = true;
  FakeCamera metadata = test::typical_webcam();
  metadata.capture = false;
  device->cameras["/dev/video1"] = metadata;
  V4l2CameraSource busy(device, "/dev/video0");
  EXPECT_EQ(open_error(busy), "camera /dev/video0 is busy (another program is using it)");
  V4l2CameraSource meta(device, "/dev/video1");
  EXPECT_EQ(open_error(meta), "/dev/video1 is not a video capture device");
  EXPECT_EQ(device->cameras["/dev/video1"].open_fds, 0);
  V4l2CameraSource absent(device, "/dev/video7");
  EXPECT_EQ(open_error(absent), "camera /dev/video7 not found (unplugged?)");
  V4l2CameraSource unopened(device, "/dev/video0");
  EXPECT_THROW(unopened.next(), std::runtime_error);
}

TEST(V4l2Listing, DescribeCameraForUsers) {
  CameraInfo camera = info_of(test::typical_webcam());
  EXPECT_EQ(describe_camera(camera),
            "/dev/video0  HD Webcam C525  (uvcvideo, usb-fake-1)\n"
            "  YUYV  YUYV 4:2:2: 640x480 @ 30/15 fps, 320x240 @ 30 fps, 1280x720 @ 10 fps\n"
            "  MJPG  Motion-JPEG: 640x480 @ 30/15 fps, 1280x720 @ 30 fps, 320x240 @ 30 fps\n");
}

// --- A fit: the frames handed out are small, the capture stays at the negotiated size.

namespace {

cv::Mat textured_picture() {
  std::vector<cv::Mat> frames = test::synthetic_human_frames(TOONFACE_SOURCE_DIR, 1);
  EXPECT_EQ(frames.size(), 1u);
  return frames.empty() ? cv::Mat(720, 1280, CV_8UC3, cv::Scalar(90, 120, 160)) : frames[0];
}

FakeCamera only_format(std::uint32_t fourcc) {
  FakeCamera camera = test::typical_webcam();
  std::erase_if(camera.formats, [&](const test::FakeFormat& f) { return f.fourcc != fourcc; });
  return camera;
}

/// The first frame of a 1280x720 capture of \p camera with \p fit.
Frame first_frame(const FakeCamera& camera, cv::Size fit, SourceInfo* info = nullptr) {
  auto device = device_with(camera);
  V4l2CameraSource source(device, "/dev/video0", {.width = 1280, .height = 720, .fps = 30, .fit = fit});
  source.open();
  if (info) *info = source.info();
  auto frame = source.next();
  EXPECT_TRUE(frame.has_value());
  return frame ? *frame : Frame{};
}

}  // namespace

// MJPEG at the DCT scale that fits, YUYV converted shrunk: 720p captured, 640x360 handed out.
TEST(V4l2CameraSource, FramesWithAFitAreDecodedShrunk) {
  for (std::uint32_t fourcc : {V4L2_PIX_FMT_MJPEG, V4L2_PIX_FMT_YUYV}) {
    auto device = device_with(only_format(fourcc));
    V4l2CameraSource source(device, "/dev/video0",
                            {.width = 1280, .height = 720, .fps = 30, .fit = {640, 480}});
    source.open();
    ASSERT_EQ(source.format().fourcc, fourcc);
    EXPECT_EQ(source.format().width, 1280) << "the camera still captures at 720p";
    EXPECT_EQ(source.info().size, cv::Size(640, 360));
    EXPECT_EQ(source.info().native_size, cv::Size(1280, 720));
    for (long n = 0; n < 3; ++n) {
      auto frame = source.next();
      ASSERT_TRUE(frame) << fourcc_to_string(fourcc);
      EXPECT_EQ(frame->image.size(), cv::Size(640, 360));
      expect_colour(*frame, n, 3.0);
    }
  }
}

TEST(V4l2CameraSource, FittedFramesAreCloseToTheFullFramesShrunk) {
  for (std::uint32_t fourcc : {V4L2_PIX_FMT_MJPEG, V4L2_PIX_FMT_YUYV}) {
    FakeCamera camera = only_format(fourcc);
    camera.picture = textured_picture();
    Frame full = first_frame(camera, {});
    SourceInfo info;
    Frame fitted = first_frame(camera, {640, 480}, &info);
    ASSERT_EQ(full.image.size(), cv::Size(1280, 720));
    ASSERT_EQ(fitted.image.size(), cv::Size(640, 360)) << fourcc_to_string(fourcc);
    EXPECT_EQ(info.size, fitted.image.size());
    cv::Mat shrunk;
    cv::resize(full.image, shrunk, fitted.image.size(), 0.0, 0.0, cv::INTER_AREA);
    EXPECT_LT(test::mean_abs_diff(fitted.image, shrunk), fourcc == V4L2_PIX_FMT_YUYV ? 2.0 : 3.0)
        << fourcc_to_string(fourcc);
  }
}

TEST(V4l2CameraSource, CutAndGarbageMjpegBuffersAreCountedDrops) {
  FakeCamera camera = only_format(V4L2_PIX_FMT_MJPEG);
  camera.cut_frames = {1, 2};
  camera.corrupt_frames = {4};
  auto device = device_with(camera);
  V4l2CameraSource source(device, "/dev/video0", {.width = 640, .height = 480, .fit = {320, 240}});
  source.open();
  for (long n : {0L, 3L, 5L, 6L}) {
    auto frame = source.next();
    ASSERT_TRUE(frame);
    EXPECT_EQ(frame->image.size(), cv::Size(320, 240));
    expect_colour(*frame, n, 3.0);
  }
  EXPECT_EQ(source.corrupt_frames(), 3);
  EXPECT_EQ(source.end().reason, StreamEnd::none);
}

TEST(V4l2CameraSource, AFitLargerThanTheCaptureChangesNothing) {
  auto device = device_with(only_format(V4L2_PIX_FMT_MJPEG));
  V4l2CameraSource source(device, "/dev/video0", {.width = 640, .height = 480, .fit = {1280, 720}});
  source.open();
  EXPECT_EQ(source.info().size, cv::Size(640, 480));
  EXPECT_EQ(source.next()->image.size(), cv::Size(640, 480));
  V4l2CameraSource negative(device, "/dev/video0", {.fit = {-1, 0}});
  EXPECT_THROW(negative.open(), std::invalid_argument);
}
