// Video recording through OpenCV's FFmpeg writer, finalized on every way out (see recorder.h).
#include <render/recorder.h>

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace fs = std::filesystem;

namespace toonface {

namespace {

class FfmpegVideoSink : public VideoSink {
 public:
  FfmpegVideoSink(std::string path, RecorderOptions options)
      : path_(std::move(path)), options_(std::move(options)) {
    fs::path parent = fs::path(path_).parent_path();
    folder_ = parent.empty() ? fs::path(".") : parent;
  }
  ~FfmpegVideoSink() override { close(); }

  void open(cv::Size size, double fps) override {
    std::vector<std::string> codecs;
    if (options_.codec == "auto")
      codecs = {"avc1", "mp4v"};
    else
      codecs = {options_.codec};
    for (const auto& codec : codecs) {
      const int fourcc = cv::VideoWriter::fourcc(codec[0], codec[1], codec[2], codec[3]);
      if (writer_.open(path_, cv::CAP_FFMPEG, fourcc, fps, size) && writer_.isOpened()) {
        codec_ = codec;
        return;
      }
    }
    throw std::runtime_error("cannot record to '" + path_ +
                             "': OpenCV's FFmpeg writer opens none of the codecs (" + options_.codec +
                             ") at " + std::to_string(size.width) + "x" + std::to_string(size.height));
  }

  void write(const cv::Mat& bgr) override {
    std::error_code error;
    const fs::space_info space = fs::space(folder_, error);
    if (!error && space.available < options_.min_free_bytes)
      throw std::runtime_error("the disk is full (" + std::to_string(space.available >> 20) +
                               " MB free, below the " + std::to_string(options_.min_free_bytes >> 20) +
                               " MB reserve)");
    writer_.write(bgr);
  }

  void close() noexcept override {
    try {
      if (writer_.isOpened()) writer_.release();
    } catch (...) {
    }
  }

  std::string codec() const override { return codec_; }

 private:
  std::string path_;
  RecorderOptions options_;
  fs::path folder_;
  cv::VideoWriter writer_;
  std::string codec_;
};

// Fails at construction rather than at the first frame when the output cannot be written.
void check_writable(const std::string& path, bool* created) {
  const fs::path file(path);
  const fs::path folder = file.parent_path().empty() ? fs::path(".") : file.parent_path();
  if (path.empty()) throw std::runtime_error("cannot record: the output path is empty");
  if (!fs::is_directory(folder))
    throw std::runtime_error("cannot record to '" + path + "': folder '" + folder.string() +
                             "' does not exist");
  if (fs::is_directory(file)) throw std::runtime_error("cannot record to '" + path + "': it is a folder");
  const bool existed = fs::exists(file);
  std::ofstream probe(file, std::ios::binary | std::ios::app);
  if (!probe)
    throw std::runtime_error("cannot record to '" + path + "': not writable (" + std::strerror(errno) + ")");
  *created = !existed;
}

}  // namespace

std::unique_ptr<VideoSink> make_ffmpeg_sink(const std::string& path, const RecorderOptions& options) {
  if (options.codec != "auto" && options.codec != "avc1" && options.codec != "mp4v")
    throw std::invalid_argument("unknown recording codec '" + options.codec + "' (auto, avc1 or mp4v)");
  return std::make_unique<FfmpegVideoSink>(path, options);
}

Recorder::Recorder(const std::string& path, double fps, const RecorderOptions& options)
    : path_(path), fps_(fps) {
  if (!(fps > 0 && std::isfinite(fps)))
    throw std::invalid_argument("cannot record to '" + path + "': frame rate " + std::to_string(fps) +
                                " is not > 0");
  sink_ = make_ffmpeg_sink(path, options);
  check_writable(path, &remove_if_empty_);
}

Recorder::Recorder(std::unique_ptr<VideoSink> sink, const std::string& path, double fps)
    : sink_(std::move(sink)), path_(path), fps_(fps) {
  if (!sink_) throw std::invalid_argument("Recorder needs a sink");
  if (!(fps > 0 && std::isfinite(fps)))
    throw std::invalid_argument("cannot record to '" + path + "': frame rate " + std::to_string(fps) +
                                " is not > 0");
}

Recorder::~Recorder() { close(); }

void Recorder::write(const cv::Mat& bgr) {
  if (!failure_.empty()) throw std::runtime_error(failure_);
  if (closed_) throw std::runtime_error("recording '" + path_ + "' is closed");
  if (bgr.empty() || bgr.type() != CV_8UC3)
    throw std::invalid_argument("recording '" + path_ + "': frames must be non-empty 8-bit BGR images");
  if (frames_ > 0 && bgr.size() != size_)
    throw std::invalid_argument("recording '" + path_ + "': frame " + std::to_string(frames_) + " is " +
                                std::to_string(bgr.cols) + "x" + std::to_string(bgr.rows) +
                                ", the first was " + std::to_string(size_.width) + "x" +
                                std::to_string(size_.height));
  try {
    const cv::Size even(bgr.cols + bgr.cols % 2, bgr.rows + bgr.rows % 2);
    if (frames_ == 0) {
      size_ = bgr.size();
      sink_->open(even, fps_);
    }
    if (even != bgr.size()) {
      cv::Mat padded;
      cv::copyMakeBorder(bgr, padded, 0, even.height - bgr.rows, 0, even.width - bgr.cols,
                         cv::BORDER_REPLICATE);
      sink_->write(padded);
    } else {
      sink_->write(bgr);
    }
  } catch (const std::exception& e) {
    close();
    failure_ = "recording '" + path_ + "' stopped after " + std::to_string(frames_) + " frames: " + e.what() +
               (frames_ > 0 ? "; the file is finalized and playable" : "");
    throw std::runtime_error(failure_);
  }
  ++frames_;
}

void Recorder::close() noexcept {
  if (closed_) return;
  closed_ = true;
  if (sink_) sink_->close();
  if (frames_ == 0 && remove_if_empty_) {
    std::error_code ignored;
    fs::remove(path_, ignored);
  }
}

WeightsCsv::WeightsCsv(const std::string& path, const std::vector<std::string>& names)
    : path_(path), count_(names.size()) {
  const fs::path file(path);
  const fs::path folder = file.parent_path().empty() ? fs::path(".") : file.parent_path();
  if (!fs::is_directory(folder))
    throw std::runtime_error("cannot write weights to '" + path + "': folder '" + folder.string() +
                             "' does not exist");
  out_.open(path);
  if (!out_) throw std::runtime_error("cannot write weights to '" + path + "': " + std::strerror(errno));
  out_ << "frame,time_s,tracked,yaw,pitch,roll,tx,ty,tz";
  for (const auto& name : names) out_ << ',' << name;
  out_ << '\n' << std::flush;
  if (!out_) throw std::runtime_error("cannot write weights to '" + path + "': write failed");
}

void WeightsCsv::write(long frame, double time_s, bool tracked, const Eigen::VectorXd& weights,
                       const RenderPose& pose) {
  if (static_cast<size_t>(weights.size()) != count_)
    throw std::invalid_argument("weights CSV '" + path_ + "' has " + std::to_string(count_) +
                                " columns, got " + std::to_string(weights.size()) + " weights");
  char buffer[64];
  auto put = [&](double value) {
    std::snprintf(buffer, sizeof buffer, ",%.6g", value);
    out_ << buffer;
  };
  out_ << frame;
  put(time_s);
  out_ << ',' << (tracked ? 1 : 0);
  for (double v :
       {pose.yaw, pose.pitch, pose.roll, pose.translation.x(), pose.translation.y(), pose.translation.z()})
    put(v);
  for (Eigen::Index i = 0; i < weights.size(); ++i) put(weights[i]);
  out_ << '\n' << std::flush;
  if (!out_) throw std::runtime_error("writing weights to '" + path_ + "' failed (disk full?)");
}

void WeightsCsv::close() {
  if (out_.is_open()) out_.close();
}

}  // namespace toonface
