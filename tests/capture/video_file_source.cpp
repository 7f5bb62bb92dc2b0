// VideoFileSource on a clip the test renders itself, on a real webcam clip, and on bad files.
#include "capture/video_file_source.h"
#include "open_error.h"

#include "test_data.h"

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

using namespace toonface;

namespace {

/// The colour frame i of a rendered clip is filled with (distinct per frame, survives MJPEG).
cv::Scalar clip_colour(int i) { return cv::Scalar((i * 37) % 256, 128, 255 - (i * 37) % 256); }

/// Writes an MJPEG .avi of \p frames frames; returns its path.
std::string render_clip(const std::string& dir, const std::string& name, int frames, double fps,
                        cv::Size size = {64, 48}) {
  std::string path = dir + "/" + name;
  cv::VideoWriter writer(path, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps, size);
  EXPECT_TRUE(writer.isOpened()) << path;
  for (int i = 0; i < frames; ++i) writer.write(cv::Mat(size, CV_8UC3, clip_colour(i)));
  return path;
}

std::vector<Frame> read_all(FrameSource& source) {
  std::vector<Frame> frames;
  while (auto frame = source.next()) frames.push_back(std::move(*frame));
  return frames;
}

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

std::string open_error(const std::string& path) {
  VideoFileSource source(path);
  return test::open_error(source);
}

}  // namespace

TEST(VideoFileSource, RenderedClipGivesEveryFrameInOrderWithTimestamps) {
  std::string dir = test::scratch_dir("video_rendered");
  std::string path = render_clip(dir, "clip.avi", 30, 25.0);
  VideoFileSource source(path);
  source.open();
  SourceInfo info = source.info();
  EXPECT_EQ(info.size, cv::Size(64, 48));
  EXPECT_DOUBLE_EQ(info.fps, 25.0);
  EXPECT_FALSE(info.frame_count.has_value()) << "not known before the end without count_frames";
  std::vector<Frame> frames = read_all(source);
  ASSERT_EQ(frames.size(), 30u);
  for (int i = 0; i < 30; ++i) {
    const Frame& f = frames[i];
    EXPECT_EQ(f.index, i);
    EXPECT_EQ(f.image.type(), CV_8UC3);
    EXPECT_NEAR(f.timestamp_s, i / 25.0, 1e-3);
    cv::Scalar mean = cv::mean(f.image), want = clip_colour(i);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(mean[c], want[c], 6.0) << "frame " << i << " channel " << c;
    if (i > 0) EXPECT_GE(f.arrival, frames[i - 1].arrival);
  }
  EXPECT_EQ(source.end().reason, StreamEnd::finished);
  EXPECT_EQ(source.info().frame_count, 30);
  EXPECT_FALSE(source.next().has_value()) << "stays at the end";
}

TEST(VideoFileSource, CountFramesOptionKnowsTheCountAtOpen) {
  std::string path = render_clip(test::scratch_dir("video_count"), "clip.avi", 12, 25.0);
  VideoFileSource source(path, {.pacing = Pacing::as_fast_as_possible, .count_frames = true});
  source.open();
  EXPECT_EQ(source.info().frame_count, 12);
  EXPECT_EQ(read_all(source).size(), 12u) << "counting must not consume frames";
}

TEST(VideoFileSource, FramesOwnTheirPixels) {
  std::string path = render_clip(test::scratch_dir("video_own"), "clip.avi", 5, 25.0);
  VideoFileSource source(path);
  source.open();
  Frame first = *source.next();
  cv::Mat copy = first.image.clone();
  read_all(source);
  EXPECT_EQ(cv::norm(first.image, copy, cv::NORM_INF), 0.0) << "later decodes must not overwrite a frame";
}

TEST(VideoFileSource, SourceRatePacingSpreadsFramesOverTheClipDuration) {
  // A lower bound only (no upper bound: the machine is shared): 10 frames at 50 fps span >= 180 ms.
  std::string path = render_clip(test::scratch_dir("video_paced"), "clip.avi", 10, 50.0);
  VideoFileSource source(path, {.pacing = Pacing::source_rate});
  source.open();
  std::vector<Frame> frames = read_all(source);
  ASSERT_EQ(frames.size(), 10u);
  EXPECT_GE(ms_between(frames.front().arrival, frames.back().arrival), 180.0 - 2.0);
}

TEST(VideoFileSource, InterruptEndsAPacedStream) {
  std::string path = render_clip(test::scratch_dir("video_interrupt"), "clip.avi", 10, 1.0);  // 1 fps
  VideoFileSource source(path, {.pacing = Pacing::source_rate});
  source.open();
  ASSERT_TRUE(source.next().has_value());
  source.interrupt();
  EXPECT_FALSE(source.next().has_value());
  EXPECT_EQ(source.end().reason, StreamEnd::interrupted);
  source.open();  // open() clears the interrupt
  EXPECT_TRUE(source.next().has_value());
}

TEST(VideoFileSource, RealClipDecodesItsTrueFrameCount) {
  TOONFACE_REQUIRE_DATA("video/cap13_edit2.webm");
  VideoFileSource source(test::data_file("video/cap13_edit2.webm"));
  source.open();
  EXPECT_EQ(source.info().size, cv::Size(400, 300));
  EXPECT_DOUBLE_EQ(source.info().fps, 25.0);
  EXPECT_EQ(source.container_frame_count(), 765) << "the container's (wrong) claim";
  long count = 0, gaps = 0;
  double last = -1.0;
  while (auto frame = source.next()) {
    EXPECT_EQ(frame->index, count);
    EXPECT_GT(frame->timestamp_s, last);
    if (last >= 0.0 && frame->timestamp_s - last > 0.06) ++gaps;
    last = frame->timestamp_s;
    ++count;
  }
  EXPECT_EQ(count, 752);
  EXPECT_EQ(source.info().frame_count, 752);
  EXPECT_GT(gaps, 0) << "the recording dropped frames; timestamps keep the gaps";
  EXPECT_EQ(source.end().reason, StreamEnd::finished) << source.end().message;
}

TEST(VideoFileSource, MissingFileIsAClearError) {
  std::string error = open_error("/nonexistent/clip.webm");
  EXPECT_NE(error.find("video file not found: /nonexistent/clip.webm"), std::string::npos) << error;
}

TEST(VideoFileSource, FolderIsNotAVideo) {
  std::string dir = test::scratch_dir("video_folder");
  EXPECT_NE(open_error(dir).find("not a regular file"), std::string::npos);
}

TEST(VideoFileSource, EmptyAndCorruptFilesAreClearErrors) {
  std::string dir = test::scratch_dir("video_corrupt");
  write_bytes(dir + "/empty.webm", "");
  EXPECT_NE(open_error(dir + "/empty.webm").find("empty"), std::string::npos);
  write_bytes(dir + "/text.mp4", "this is not a video\n");
  EXPECT_NE(open_error(dir + "/text.mp4").find("cannot open video"), std::string::npos);
  std::string noise(50000, '\0');
  cv::randu(cv::Mat(1, 50000, CV_8U, noise.data()), 0, 256);
  write_bytes(dir + "/noise.webm", noise);
  EXPECT_NE(open_error(dir + "/noise.webm").find("cannot open video"), std::string::npos);
}

TEST(VideoFileSource, ZeroFrameVideoIsAClearError) {
  std::string path = render_clip(test::scratch_dir("video_zero"), "zero.avi", 0, 25.0);
  std::string error = open_error(path);
  EXPECT_NE(error.find("has no frames"), std::string::npos) << error;
}

TEST(VideoFileSource, TruncatedRenderedClipEndsCleanlyWithAMessage) {
  std::string dir = test::scratch_dir("video_truncated");
  std::string path = render_clip(dir, "full.avi", 60, 25.0);
  std::string bytes = read_bytes(path);
  write_bytes(dir + "/cut.avi", bytes.substr(0, bytes.size() / 2));
  VideoFileSource source(dir + "/cut.avi");
  source.open();
  long frames = static_cast<long>(read_all(source).size());
  EXPECT_GT(frames, 10);
  EXPECT_LT(frames, 60);
  EXPECT_EQ(source.end().reason, StreamEnd::truncated);
  EXPECT_NE(source.end().message.find("truncated"), std::string::npos) << source.end().message;
  EXPECT_EQ(source.info().frame_count, frames);
}

TEST(VideoFileSource, TruncatedRealClipEndsCleanlyWithAMessage) {
  TOONFACE_REQUIRE_DATA("video/cap13_edit2.webm");
  std::string dir = test::scratch_dir("video_truncated_real");
  std::string bytes = read_bytes(test::data_file("video/cap13_edit2.webm"));
  write_bytes(dir + "/cut.webm", bytes.substr(0, bytes.size() / 3));
  VideoFileSource source(dir + "/cut.webm");
  source.open();
  long frames = static_cast<long>(read_all(source).size());
  EXPECT_GT(frames, 100);
  EXPECT_LT(frames, 752);
  EXPECT_EQ(source.end().reason, StreamEnd::truncated) << source.end().message;
  EXPECT_NE(source.end().message.find("of 30.60 s"), std::string::npos) << source.end().message;
}

TEST(VideoFileSource, NextBeforeOpenThrows) {
  VideoFileSource source("whatever.webm");
  EXPECT_THROW(source.next(), std::runtime_error);
}
