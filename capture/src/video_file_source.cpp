#include "capture/video_file_source.h"

#include "capture/fit_size.h"
#include "capture/jpeg_decoder.h"
#include "mjpeg_file_reader.h"
#include "pacer.h"

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace toonface {

namespace {

std::string format_seconds(double s) {
  char text[32];
  std::snprintf(text, sizeof text, "%.2f s", s);
  return text;
}

}  // namespace

VideoFileSource::VideoFileSource(std::string path, VideoFileOptions options)
    : path_(std::move(path)), options_(options) {
  info_.name = path_;
}

VideoFileSource::~VideoFileSource() = default;

void VideoFileSource::open() {
  namespace fs = std::filesystem;
  close();
  interrupted_ = false;
  end_ = {};
  delivered_ = 0;
  std::error_code ec;
  if (!fs::exists(path_, ec)) throw std::runtime_error("video file not found: " + path_);
  if (!fs::is_regular_file(path_, ec))
    throw std::runtime_error("not a video file (not a regular file): " + path_);
  if (!std::ifstream(path_, std::ios::binary)) throw std::runtime_error("cannot read video file: " + path_);
  if (fs::file_size(path_, ec) == 0) throw std::runtime_error("video file is empty (0 bytes): " + path_);

  dropped_ = 0;
  if (!is_full_size(options_.fit)) {
    fit_size({1, 1}, options_.fit);  // a negative fit is std::invalid_argument before any work
    mjpeg_ = detail::MjpegFileReader::open_if_mjpeg(path_);
  }
  if (mjpeg_) {
    if (!jpeg_) jpeg_ = std::make_unique<JpegDecoder>();
    container_count_ = mjpeg_->container_frame_count();
    info_.fps = mjpeg_->fps();
  } else {
    capture_ = std::make_unique<cv::VideoCapture>();
    if (!capture_->open(path_, cv::CAP_FFMPEG)) {
      capture_.reset();
      throw std::runtime_error("cannot open video " + path_ +
                               ": not a video or a corrupt/unsupported container");
    }
    container_count_ = std::max(0L, std::lround(capture_->get(cv::CAP_PROP_FRAME_COUNT)));
    info_.fps = capture_->get(cv::CAP_PROP_FPS);
  }
  if (!std::isfinite(info_.fps) || info_.fps <= 0.0 || info_.fps > 1000.0) info_.fps = 0.0;
  info_.frame_count.reset();

  if (options_.count_frames) {
    long count = 0;
    if (mjpeg_) {
      count = count_mjpeg_frames();
    } else {
      while (capture_->grab()) ++count;
    }
    if (count == 0) {
      close();
      throw std::runtime_error("video " + path_ + " has no decodable frames");
    }
    info_.frame_count = count;
    // Rewinding by seeking is unreliable for some containers: reopen instead.
    if (mjpeg_ ? !(mjpeg_ = detail::MjpegFileReader::open_if_mjpeg(path_))
               : !capture_->open(path_, cv::CAP_FFMPEG)) {
      close();
      throw std::runtime_error("cannot reopen video " + path_);
    }
  }

  // Decode the first frame now so a file without frames fails here, with a message, not later.
  if (!read_frame(pending_, pending_timestamp_s_)) {
    close();
    throw std::runtime_error(container_count_ == 0
                                 ? "video " + path_ + " has no frames"
                                 : "video " + path_ + " has no decodable frames (corrupt or truncated?)");
  }
  has_pending_ = true;
  info_.size = pending_.size();
  if (mjpeg_) info_.native_size = mjpeg_->size().area() > 0 ? mjpeg_->size() : info_.size;
}

long VideoFileSource::count_mjpeg_frames() {
  // What next() would deliver, at a fraction of the cost: the smallest DCT scale decodes the same
  // entropy-coded data (so fails on the same packets) and skips most of the IDCT and colour work.
  long count = 0;
  detail::MjpegPacket packet;
  while (mjpeg_->read(packet)) {
    try {
      cv::Size native = jpeg_->read_size(packet.data, packet.size);
      jpeg_->decode(packet.data, packet.size, {(native.width + 7) / 8, (native.height + 7) / 8});
      ++count;
    } catch (const std::runtime_error&) {
    }
  }
  return count;
}

bool VideoFileSource::read_frame(cv::Mat& image, double& timestamp_s) {
  if (!(mjpeg_ ? decode_mjpeg(image, timestamp_s) : decode_opencv(image, timestamp_s))) return false;
  // A container without usable timestamps: fall back to the nominal rate, keep time increasing.
  bool first = delivered_ == 0 && !has_pending_;
  if (!std::isfinite(timestamp_s) || (!first && timestamp_s <= last_timestamp_s_))
    timestamp_s = first ? 0.0 : last_timestamp_s_ + (info_.fps > 0.0 ? 1.0 / info_.fps : 0.04);
  return true;
}

bool VideoFileSource::decode_mjpeg(cv::Mat& image, double& timestamp_s) {
  detail::MjpegPacket packet;
  while (mjpeg_->read(packet)) {
    try {
      image = jpeg_->decode(packet.data, packet.size, options_.fit);
    } catch (const std::runtime_error&) {
      ++dropped_;  // a corrupt or cut packet: the next one is a whole new picture
      continue;
    }
    timestamp_s = packet.timestamp_s;
    return true;
  }
  return false;
}

bool VideoFileSource::decode_opencv(cv::Mat& image, double& timestamp_s) {
  cv::Mat decoded;
  if (!capture_->read(decoded) || decoded.empty()) return false;
  timestamp_s = capture_->get(cv::CAP_PROP_POS_MSEC) / 1000.0;
  if (decoded.type() == CV_8UC3) {
    image = decoded;
  } else if (decoded.type() == CV_8UC1) {
    cv::cvtColor(decoded, image, cv::COLOR_GRAY2BGR);
  } else if (decoded.type() == CV_8UC4) {
    cv::cvtColor(decoded, image, cv::COLOR_BGRA2BGR);
  } else {
    throw std::runtime_error("video " + path_ + ": unexpected decoded pixel type " +
                             cv::typeToString(decoded.type()));
  }
  info_.native_size = image.size();
  if (!is_full_size(options_.fit)) image = shrink_to_fit(image, options_.fit);
  return true;
}

std::optional<Frame> VideoFileSource::next() {
  if (!is_open()) {
    if (end_.reason != StreamEnd::none) return std::nullopt;
    throw std::runtime_error("video source is not open: " + path_);
  }
  if (interrupted_) {
    end_ = {StreamEnd::interrupted, "interrupted: " + path_};
    return std::nullopt;
  }
  Frame frame;
  if (has_pending_) {
    frame.image = std::move(pending_);
    frame.timestamp_s = pending_timestamp_s_;
    has_pending_ = false;
  } else if (!read_frame(frame.image, frame.timestamp_s)) {
    finish();
    return std::nullopt;
  }
  if (options_.pacing == Pacing::source_rate &&
      !detail::pace(frame.timestamp_s, delivered_ == 0, pace_start_, pace_first_s_, interrupted_)) {
    end_ = {StreamEnd::interrupted, "interrupted: " + path_};
    return std::nullopt;
  }
  // OpenCV may hand out its internal buffer: the frame must own its pixels.
  if (frame.image.u && frame.image.u->refcount > 1) frame.image = frame.image.clone();
  frame.index = delivered_++;
  last_timestamp_s_ = frame.timestamp_s;
  frame.arrival = CaptureClock::now();
  return frame;
}

void VideoFileSource::finish() {
  info_.frame_count = delivered_;
  // The header's duration (count / fps) against where decoding stopped: a cut file stops early.
  // cap12_edit.webm's claimed 1337 frames are its duration (53.48 s) times 25 fps; its 1316 real
  // frames have gaps but the last one still sits at 53.44 s, so the end check uses time, not counts.
  double interval = info_.fps > 0.0 ? 1.0 / info_.fps : 0.04;
  double expected_s = info_.fps > 0.0 ? container_count_ / info_.fps : 0.0;
  double reached_s = delivered_ > 0 ? last_timestamp_s_ + interval : 0.0;
  double tolerance_s = std::max(3.0 * interval, 0.01 * expected_s);
  if (expected_s > 0.0 && reached_s + tolerance_s < expected_s) {
    end_ = {StreamEnd::truncated, "video " + path_ + " ends at " + format_seconds(reached_s) + " of " +
                                      format_seconds(expected_s) + " (truncated or damaged) after " +
                                      std::to_string(delivered_) + " frames"};
  } else {
    end_ = {StreamEnd::finished, ""};
  }
  capture_.reset();
  mjpeg_.reset();
}

void VideoFileSource::close() {
  capture_.reset();
  mjpeg_.reset();
  pending_.release();
  has_pending_ = false;
}

bool VideoFileSource::is_open() const { return capture_ != nullptr || mjpeg_ != nullptr; }

SourceInfo VideoFileSource::info() const { return info_; }

EndOfStream VideoFileSource::end() const { return end_; }

void VideoFileSource::interrupt() { interrupted_ = true; }

}  // namespace toonface
