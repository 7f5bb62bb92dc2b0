// Recorder: frames to mp4 that OpenCV reads back, finalized on failures and unwinding; weights CSV.
#include <render/recorder.h>

#include "test_data.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <unistd.h>

#include <filesystem>
#include <fstream>

using namespace toonface;
namespace fs = std::filesystem;

namespace {

cv::Mat frame(int i, cv::Size size = {400, 300}) {
  cv::Mat image(size, CV_8UC3, cv::Scalar(40, 120, 200));
  cv::circle(image, {40 + 10 * i, size.height / 2}, 30, cv::Scalar(255, 255, 255), cv::FILLED);
  return image;
}

struct ReadBack {
  int frames = 0;
  double fps = 0;
  cv::Size size;
  cv::Mat first;
};

// Decodes every frame (the container's count can lie, decoding cannot).
ReadBack read_back(const std::string& path) {
  ReadBack r;
  cv::VideoCapture capture(path, cv::CAP_FFMPEG);
  if (!capture.isOpened()) return r;
  r.fps = capture.get(cv::CAP_PROP_FPS);
  cv::Mat image;
  while (capture.read(image)) {
    if (r.frames++ == 0) r.first = image.clone();
    r.size = image.size();
  }
  return r;
}

// Wraps the real sink and fails like a full disk after a number of frames.
class FailingSink : public VideoSink {
 public:
  FailingSink(std::unique_ptr<VideoSink> inner, int fail_after)
      : inner_(std::move(inner)), left_(fail_after) {}
  void open(cv::Size size, double fps) override { inner_->open(size, fps); }
  void write(const cv::Mat& bgr) override {
    if (left_-- <= 0) throw std::runtime_error("No space left on device");
    inner_->write(bgr);
  }
  void close() noexcept override { inner_->close(); }
  std::string codec() const override { return inner_->codec(); }

 private:
  std::unique_ptr<VideoSink> inner_;
  int left_;
};

}  // namespace

TEST(Recorder, WritesAPlayableMp4WithEveryFrameAtTheSourceRate) {
  const std::string path = test::scratch_dir("recorder_basic") + "/out.mp4";
  {
    Recorder recorder(path, 25.0);
    for (int i = 0; i < 40; ++i) recorder.write(frame(i));
    EXPECT_EQ(recorder.frames(), 40);
    EXPECT_TRUE(recorder.codec() == "avc1" || recorder.codec() == "mp4v") << recorder.codec();
    recorder.close();
    EXPECT_FALSE(recorder.is_open());
    EXPECT_THROW(recorder.write(frame(0)), std::runtime_error);
  }
  ReadBack r = read_back(path);
  EXPECT_EQ(r.frames, 40);
  EXPECT_NEAR(r.fps, 25.0, 0.01);
  EXPECT_EQ(r.size, cv::Size(400, 300));
  // The picture survives encoding: mean colour close to what was written.
  cv::Scalar written = cv::mean(frame(0)), decoded = cv::mean(r.first);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(decoded[c], written[c], 6);
}

TEST(Recorder, KeepsNonIntegerRatesAndPadsOddSizes) {
  const std::string path = test::scratch_dir("recorder_odd") + "/odd.mp4";
  {
    Recorder recorder(path, 20.3);
    for (int i = 0; i < 12; ++i) recorder.write(frame(i, {321, 241}));
    EXPECT_THROW(recorder.write(frame(0)), std::invalid_argument);  // another size
  }
  ReadBack r = read_back(path);
  EXPECT_EQ(r.frames, 12);
  EXPECT_NEAR(r.fps, 20.3, 0.05);
  EXPECT_EQ(r.size, cv::Size(322, 242));
}

TEST(Recorder, UnwritablePathFailsAtOpenWithAClearMessage) {
  try {
    Recorder recorder("/nonexistent-folder/out.mp4", 25);
    FAIL() << "opened a recorder in a missing folder";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot record to '/nonexistent-folder/out.mp4'"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos) << e.what();
  }
  const std::string dir = test::scratch_dir("recorder_dir");
  EXPECT_THROW(Recorder(dir, 25), std::runtime_error);  // a folder, not a file
  if (geteuid() != 0) {                                 // root writes anywhere
    fs::permissions(dir, fs::perms::owner_read | fs::perms::owner_exec);
    EXPECT_THROW(Recorder(dir + "/out.mp4", 25), std::runtime_error);
    fs::permissions(dir, fs::perms::owner_all);
  }
  EXPECT_THROW(Recorder(dir + "/out.mp4", 0), std::invalid_argument);
  RecorderOptions bad;
  bad.codec = "divx";
  EXPECT_THROW(Recorder(dir + "/out.mp4", 25, bad), std::invalid_argument);
}

TEST(Recorder, FailingWriteFinalizesWhatWasWritten) {
  const std::string path = test::scratch_dir("recorder_full") + "/full.mp4";
  Recorder recorder(std::make_unique<FailingSink>(make_ffmpeg_sink(path), 15), path, 25);
  std::string message;
  try {
    for (int i = 0; i < 40; ++i) recorder.write(frame(i));
  } catch (const std::runtime_error& e) {
    message = e.what();
  }
  EXPECT_NE(message.find("stopped after 15 frames"), std::string::npos) << message;
  EXPECT_NE(message.find("No space left on device"), std::string::npos) << message;
  EXPECT_NE(message.find("playable"), std::string::npos) << message;
  EXPECT_EQ(recorder.frames(), 15);
  EXPECT_FALSE(recorder.is_open());
  EXPECT_THROW(recorder.write(frame(0)), std::runtime_error);  // stays stopped
  ReadBack r = read_back(path);
  EXPECT_EQ(r.frames, 15);
  EXPECT_NEAR(r.fps, 25.0, 0.01);
}

TEST(Recorder, FreeSpaceReserveStopsCleanly) {
  const std::string path = test::scratch_dir("recorder_reserve") + "/reserve.mp4";
  RecorderOptions options;
  options.min_free_bytes = ~std::uintmax_t(0);  // no disk has that much: "full" from the start
  Recorder recorder(path, 25, options);
  try {
    recorder.write(frame(0));
    FAIL() << "wrote below the free-space reserve";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("disk is full"), std::string::npos) << e.what();
  }
}

TEST(Recorder, DestructorFinalizesDuringUnwinding) {
  const std::string path = test::scratch_dir("recorder_unwind") + "/unwind.mp4";
  try {
    Recorder recorder(path, 30);
    for (int i = 0; i < 20; ++i) {
      if (i == 9) throw std::runtime_error("tracking failed");  // e.g. an error, or a Ctrl-C flag
      recorder.write(frame(i));
    }
  } catch (const std::runtime_error&) {
  }
  ReadBack r = read_back(path);
  EXPECT_EQ(r.frames, 9);
  EXPECT_NEAR(r.fps, 30.0, 0.01);
}

TEST(Recorder, WithoutFramesLeavesNoFile) {
  const std::string path = test::scratch_dir("recorder_empty") + "/empty.mp4";
  { Recorder recorder(path, 25); }
  EXPECT_FALSE(fs::exists(path));
}

TEST(WeightsCsv, WritesAHeaderAndOneLinePerFrame) {
  const std::string path = test::scratch_dir("weights_csv") + "/out.csv";
  {
    WeightsCsv csv(path, {"jawOpen", "eyeBlink_L"});
    RenderPose pose;
    pose.yaw = 0.25;
    csv.write(0, 0.0, true, Eigen::Vector2d(0.5, 0.0), pose);
    csv.write(1, 0.04, false, Eigen::Vector2d(0.0, 1.0));
    EXPECT_THROW(csv.write(2, 0.08, true, Eigen::VectorXd::Zero(3)), std::invalid_argument);
  }
  std::ifstream in(path);
  std::string header, first, second, extra;
  std::getline(in, header);
  std::getline(in, first);
  std::getline(in, second);
  EXPECT_FALSE(std::getline(in, extra));
  EXPECT_EQ(header, "frame,time_s,tracked,yaw,pitch,roll,tx,ty,tz,jawOpen,eyeBlink_L");
  EXPECT_EQ(first, "0,0,1,0.25,0,0,0,0,0,0.5,0");
  EXPECT_EQ(second, "1,0.04,0,0,0,0,0,0,0,0,1");
  EXPECT_THROW(WeightsCsv("/nonexistent-folder/w.csv", {"a"}), std::runtime_error);
}
