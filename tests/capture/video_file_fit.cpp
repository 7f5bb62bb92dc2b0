// VideoFileSource with a fit: MJPEG files (made here with OpenCV's own writer from the committed
// recordings/synthetic_human.mp4 upscaled to 1280x720) go through libavformat + JpegDecoder at the DCT
// scale that fits, other codecs through OpenCV + one INTER_AREA resize; everything the OpenCV path
// promises (count, timestamps, truncation, pacing, interrupt, errors) holds on the MJPEG path too.
#include "capture/fit_size.h"
#include "capture/video_file_source.h"
#include "open_error.h"

#include "mjpeg_clip.h"
#include "test_data.h"

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>

using namespace toonface;

namespace {

constexpr int clip_frames = 40;
constexpr double clip_fps = 25.0;

/// The 1280x720 MJPEG clip, written once per test program.
const std::string& hd_clip() {
  static const std::string path = [] {
    std::string p = test::scratch_dir("video_fit_clip") + "/hd.avi";
    std::vector<cv::Mat> frames = test::synthetic_human_frames(TOONFACE_SOURCE_DIR, clip_frames);
    EXPECT_EQ(frames.size(), static_cast<std::size_t>(clip_frames));
    EXPECT_TRUE(test::write_mjpeg_avi(p, frames, clip_fps)) << p;
    return p;
  }();
  return path;
}

std::vector<Frame> read_all(FrameSource& source) {
  std::vector<Frame> frames;
  while (auto frame = source.next()) frames.push_back(std::move(*frame));
  return frames;
}

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

/// Offsets of the JPEG start-of-image markers (FF D8 FF) in a file: one per MJPEG frame.
std::vector<std::size_t> jpeg_starts(const std::string& bytes) {
  std::vector<std::size_t> starts;
  for (std::size_t at = bytes.find("\xFF\xD8\xFF"); at != std::string::npos;
       at = bytes.find("\xFF\xD8\xFF", at + 3))
    starts.push_back(at);
  return starts;
}

std::string open_error(const std::string& path, cv::Size fit) {
  VideoFileSource source(path, {.fit = fit});
  return test::open_error(source);
}

}  // namespace

TEST(VideoFileSourceFit, MjpegClipMatchesTheOpenCvPathInCountTimesAndPixels) {
  VideoFileSource reference(hd_clip());
  reference.open();
  std::vector<Frame> full = read_all(reference);
  ASSERT_EQ(full.size(), static_cast<std::size_t>(clip_frames));

  VideoFileSource source(hd_clip(), {.fit = {640, 480}});
  source.open();
  SourceInfo info = source.info();
  EXPECT_EQ(info.size, cv::Size(640, 360));
  EXPECT_EQ(info.native_size, cv::Size(1280, 720));
  EXPECT_DOUBLE_EQ(info.fps, reference.info().fps);
  EXPECT_EQ(source.container_frame_count(), reference.container_frame_count());
  std::vector<Frame> fitted = read_all(source);
  ASSERT_EQ(fitted.size(), full.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < full.size(); ++i) {
    EXPECT_EQ(fitted[i].index, static_cast<long>(i));
    EXPECT_NEAR(fitted[i].timestamp_s, full[i].timestamp_s, 1e-9) << "frame " << i;
    ASSERT_EQ(fitted[i].image.size(), cv::Size(640, 360));
    ASSERT_EQ(fitted[i].image.type(), CV_8UC3);
    cv::Mat shrunk;
    cv::resize(full[i].image, shrunk, {640, 360}, 0.0, 0.0, cv::INTER_AREA);
    worst = std::max(worst, test::mean_abs_diff(fitted[i].image, shrunk));
  }
  EXPECT_LT(worst, 3.0) << "DCT-scaled decode vs the full decode shrunk with INTER_AREA";
  RecordProperty("worst_mean_abs_diff", std::to_string(worst));
  EXPECT_EQ(source.end().reason, StreamEnd::finished) << source.end().message;
  EXPECT_EQ(source.info().frame_count, clip_frames);
  EXPECT_EQ(source.dropped_frames(), 0);
  EXPECT_FALSE(source.next().has_value()) << "stays at the end";
}

TEST(VideoFileSourceFit, FullSizeAndTinyFitsOnTheMjpegPath) {
  VideoFileSource reference(hd_clip());
  reference.open();
  Frame first = *reference.next();
  // A fit as large as the stream: the MJPEG path at scale 1, the same picture as FFmpeg's decoder.
  VideoFileSource whole(hd_clip(), {.fit = {1280, 720}});
  whole.open();
  Frame frame = *whole.next();
  ASSERT_EQ(frame.image.size(), cv::Size(1280, 720));
  EXPECT_LT(test::mean_abs_diff(frame.image, first.image), 2.0);
  // Below 1/8 (160x90): 1/8, then INTER_AREA to fit_size.
  VideoFileSource tiny(hd_clip(), {.fit = {100, 100}});
  tiny.open();
  EXPECT_EQ(tiny.info().size, fit_size({1280, 720}, {100, 100}));
  EXPECT_EQ(tiny.next()->image.size(), fit_size({1280, 720}, {100, 100}));
  // One free side.
  VideoFileSource wide(hd_clip(), {.fit = {0, 360}});
  wide.open();
  EXPECT_EQ(wide.next()->image.size(), cv::Size(640, 360));
}

TEST(VideoFileSourceFit, CountFramesKnowsTheCountAtOpenWithoutConsumingFrames) {
  VideoFileSource source(hd_clip(), {.count_frames = true, .fit = {640, 480}});
  source.open();
  EXPECT_EQ(source.info().frame_count, clip_frames);
  EXPECT_EQ(read_all(source).size(), static_cast<std::size_t>(clip_frames));
  EXPECT_EQ(source.end().reason, StreamEnd::finished);
}

TEST(VideoFileSourceFit, TruncatedMjpegFileEndsTruncatedAfterTheDecodableFrames) {
  std::string dir = test::scratch_dir("video_fit_truncated");
  std::string bytes = read_bytes(hd_clip());
  write_bytes(dir + "/cut.avi", bytes.substr(0, bytes.size() / 2));
  VideoFileSource opencv(dir + "/cut.avi");
  opencv.open();
  long opencv_frames = static_cast<long>(read_all(opencv).size());

  VideoFileSource source(dir + "/cut.avi", {.fit = {640, 480}});
  source.open();
  std::vector<Frame> frames = read_all(source);
  long count = static_cast<long>(frames.size());
  EXPECT_GT(count, 10);
  EXPECT_LT(count, clip_frames);
  EXPECT_NEAR(count, opencv_frames, 1) << "at most the cut frame differs (OpenCV shows its top part)";
  EXPECT_EQ(source.end().reason, StreamEnd::truncated) << source.end().message;
  EXPECT_NE(source.end().message.find("of 1.60 s (truncated or damaged) after " + std::to_string(count) +
                                      " frames"),
            std::string::npos)
      << source.end().message;
  EXPECT_EQ(source.info().frame_count, count);
  EXPECT_LE(source.dropped_frames(), 1) << "only the cut frame";
  for (const Frame& f : frames) EXPECT_EQ(f.image.size(), cv::Size(640, 360));
}

TEST(VideoFileSourceFit, CorruptPacketIsSkippedAndCounted) {
  std::string dir = test::scratch_dir("video_fit_corrupt");
  std::string bytes = read_bytes(hd_clip());
  std::vector<std::size_t> starts = jpeg_starts(bytes);
  ASSERT_EQ(starts.size(), static_cast<std::size_t>(clip_frames));
  // Frame 10 loses its start-of-image marker (the AVI chunk stays intact): not a JPEG any more.
  bytes[starts[10]] = bytes[starts[10] + 1] = 0;
  // Frame 20 is cut short inside its chunk: from its middle to its end-of-image marker zeroed (the
  // zeros stand for a transfer that stopped), so the JPEG has no end any more.
  std::size_t eoi = bytes.rfind("\xFF\xD9", starts[21]);
  ASSERT_GT(eoi, starts[20]);
  std::fill(bytes.begin() + starts[20] + (eoi - starts[20]) / 2, bytes.begin() + eoi + 2, '\0');
  write_bytes(dir + "/corrupt.avi", bytes);

  VideoFileSource source(dir + "/corrupt.avi", {.fit = {640, 480}});
  source.open();
  std::vector<Frame> frames = read_all(source);
  ASSERT_EQ(frames.size(), static_cast<std::size_t>(clip_frames - 2));
  EXPECT_EQ(source.dropped_frames(), 2);
  EXPECT_EQ(source.end().reason, StreamEnd::finished) << source.end().message;
  // The frames keep their own times: the gaps show where the bad ones were.
  EXPECT_NEAR(frames[9].timestamp_s, 9 / clip_fps, 1e-6);
  EXPECT_NEAR(frames[10].timestamp_s, 11 / clip_fps, 1e-6);
  EXPECT_NEAR(frames[19].timestamp_s, 21 / clip_fps, 1e-6);
  for (std::size_t i = 0; i < frames.size(); ++i) EXPECT_EQ(frames[i].index, static_cast<long>(i));

  VideoFileSource counted(dir + "/corrupt.avi", {.count_frames = true, .fit = {640, 480}});
  counted.open();
  EXPECT_EQ(counted.info().frame_count, clip_frames - 2) << "count_frames counts what next() delivers";
}

TEST(VideoFileSourceFit, OtherCodecsAreDecodedByOpenCvAndShrunkOnce) {
  std::string path = test::source_file("recordings/synthetic_human.mp4");  // H.264 640x480
  VideoFileSource reference(path);
  reference.open();
  VideoFileSource source(path, {.fit = {320, 320}});
  source.open();
  EXPECT_EQ(source.info().size, cv::Size(320, 240));
  EXPECT_EQ(source.info().native_size, cv::Size(640, 480));
  for (int i = 0; i < 5; ++i) {
    Frame want = *reference.next(), got = *source.next();
    cv::Mat shrunk;
    cv::resize(want.image, shrunk, {320, 240}, 0.0, 0.0, cv::INTER_AREA);
    EXPECT_EQ(cv::norm(got.image, shrunk, cv::NORM_INF), 0.0) << "frame " << i;
    EXPECT_DOUBLE_EQ(got.timestamp_s, want.timestamp_s);
  }
  VideoFileSource small(path, {.fit = {1280, 720}});
  small.open();
  EXPECT_EQ(small.info().size, cv::Size(640, 480)) << "a fit never enlarges";
}

TEST(VideoFileSourceFit, FramesOwnTheirPixels) {
  VideoFileSource source(hd_clip(), {.fit = {640, 480}});
  source.open();
  Frame first = *source.next();
  cv::Mat copy = first.image.clone();
  read_all(source);
  EXPECT_EQ(cv::norm(first.image, copy, cv::NORM_INF), 0.0);
}

TEST(VideoFileSourceFit, PacingAndInterruptOnTheMjpegPath) {
  std::string dir = test::scratch_dir("video_fit_paced");
  std::vector<cv::Mat> frames = test::synthetic_human_frames(TOONFACE_SOURCE_DIR, 10, {320, 240});
  ASSERT_TRUE(test::write_mjpeg_avi(dir + "/fast.avi", frames, 50.0));
  ASSERT_TRUE(test::write_mjpeg_avi(dir + "/slow.avi", frames, 1.0));
  VideoFileSource paced(dir + "/fast.avi", {.pacing = Pacing::source_rate, .fit = {160, 160}});
  paced.open();
  std::vector<Frame> got = read_all(paced);
  ASSERT_EQ(got.size(), 10u);
  EXPECT_EQ(got[0].image.size(), cv::Size(160, 120));
  EXPECT_GE(ms_between(got.front().arrival, got.back().arrival), 180.0 - 2.0);

  VideoFileSource slow(dir + "/slow.avi", {.pacing = Pacing::source_rate, .fit = {160, 160}});
  slow.open();
  ASSERT_TRUE(slow.next().has_value());
  slow.interrupt();
  EXPECT_FALSE(slow.next().has_value());
  EXPECT_EQ(slow.end().reason, StreamEnd::interrupted);
  slow.open();
  EXPECT_TRUE(slow.next().has_value()) << "open() clears the interrupt";
}

TEST(VideoFileSourceFit, BadFilesGiveTheSameErrorsWithAFit) {
  std::string dir = test::scratch_dir("video_fit_errors");
  const cv::Size fit(640, 480);
  EXPECT_NE(open_error("/nonexistent/clip.avi", fit).find("video file not found"), std::string::npos);
  EXPECT_NE(open_error(dir, fit).find("not a regular file"), std::string::npos);
  write_bytes(dir + "/empty.avi", "");
  EXPECT_NE(open_error(dir + "/empty.avi", fit).find("empty"), std::string::npos);
  write_bytes(dir + "/text.avi", "this is not a video\n");
  EXPECT_NE(open_error(dir + "/text.avi", fit).find("cannot open video"), std::string::npos);
  {
    cv::VideoWriter writer(dir + "/zero.avi", cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'),
                           25.0, {64, 48});
  }
  EXPECT_NE(open_error(dir + "/zero.avi", fit).find("has no frames"), std::string::npos)
      << open_error(dir + "/zero.avi", fit);
  // Every packet corrupt: no decodable frame.
  std::string bytes = read_bytes(hd_clip());
  for (std::size_t at : jpeg_starts(bytes)) bytes[at] = 0;
  write_bytes(dir + "/all_bad.avi", bytes);
  EXPECT_NE(open_error(dir + "/all_bad.avi", fit).find("has no decodable frames"), std::string::npos)
      << open_error(dir + "/all_bad.avi", fit);
  VideoFileSource negative(hd_clip(), {.fit = {-1, 480}});
  EXPECT_THROW(negative.open(), std::invalid_argument);
}
