#include "capture/image_source.h"

#include "pacer.h"

#include <opencv2/imgcodecs.hpp>

#include <glob.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <stdexcept>

namespace toonface {

namespace {

bool is_image_file(const std::filesystem::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  for (const char* known : {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp", ".ppm", ".pgm"})
    if (ext == known) return true;
  return false;
}

std::vector<std::string> glob_files(const std::string& pattern) {
  glob_t result{};
  std::vector<std::string> files;
  if (::glob(pattern.c_str(), 0, nullptr, &result) == 0) {
    for (size_t i = 0; i < result.gl_pathc; ++i)
      if (std::filesystem::is_regular_file(result.gl_pathv[i])) files.emplace_back(result.gl_pathv[i]);
  }
  ::globfree(&result);
  return files;
}

}  // namespace

bool natural_less(const std::string& a, const std::string& b) {
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j]))) {
      size_t i_end = i, j_end = j;
      while (i_end < a.size() && std::isdigit(static_cast<unsigned char>(a[i_end]))) ++i_end;
      while (j_end < b.size() && std::isdigit(static_cast<unsigned char>(b[j_end]))) ++j_end;
      // Compare digit runs by value: strip leading zeros, then longer is larger, then lexically.
      size_t i_nz = a.find_first_not_of('0', i), j_nz = b.find_first_not_of('0', j);
      i_nz = std::min(i_nz, i_end);
      j_nz = std::min(j_nz, j_end);
      std::string_view da(a.data() + i_nz, i_end - i_nz), db(b.data() + j_nz, j_end - j_nz);
      if (da.size() != db.size()) return da.size() < db.size();
      if (da != db) return da < db;
      if (i_end - i != j_end - j) return i_end - i < j_end - j;
      i = i_end;
      j = j_end;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

ImageSource::ImageSource(std::string pattern, ImageSourceOptions options)
    : pattern_(std::move(pattern)), options_(options) {
  info_.name = pattern_;
}

void ImageSource::open() {
  namespace fs = std::filesystem;
  if (!(options_.fps > 0.0)) throw std::invalid_argument("image sequence fps must be > 0");
  close();
  interrupted_ = false;
  end_ = {};
  next_ = 0;
  files_.clear();
  std::error_code ec;
  if (fs::is_directory(pattern_, ec)) {
    for (const auto& entry : fs::directory_iterator(pattern_, ec))
      if (entry.is_regular_file() && is_image_file(entry.path())) files_.push_back(entry.path().string());
    if (files_.empty()) throw std::runtime_error("no images (.png, .jpg, ...) in folder " + pattern_);
  } else if (fs::is_regular_file(pattern_, ec)) {
    files_.push_back(pattern_);
  } else if (pattern_.find_first_of("*?[") != std::string::npos) {
    files_ = glob_files(pattern_);
    if (files_.empty()) throw std::runtime_error("no files match " + pattern_);
  } else {
    throw std::runtime_error("image file or folder not found: " + pattern_);
  }
  std::sort(files_.begin(), files_.end(), natural_less);
  first_ = read_image(0);
  info_.size = first_.size();
  info_.native_size = info_.size;
  info_.fps = options_.fps;
  info_.frame_count = static_cast<long>(files_.size());
  open_ = true;
}

cv::Mat ImageSource::read_image(size_t i) const {
  cv::Mat image = cv::imread(files_[i], cv::IMREAD_COLOR);
  if (image.empty())
    throw std::runtime_error("cannot read image " + files_[i] + " (missing, not an image, or corrupt)");
  return image;
}

std::optional<Frame> ImageSource::next() {
  if (!open_) {
    if (end_.reason != StreamEnd::none) return std::nullopt;
    throw std::runtime_error("image source is not open: " + pattern_);
  }
  if (next_ >= files_.size()) {
    end_ = {StreamEnd::finished, ""};
    open_ = false;
    return std::nullopt;
  }
  Frame frame;
  frame.image = next_ == 0 ? std::move(first_) : read_image(next_);
  if (frame.image.size() != info_.size) {
    throw std::runtime_error("image " + files_[next_] + " is " + std::to_string(frame.image.cols) + "x" +
                             std::to_string(frame.image.rows) + " but the sequence is " +
                             std::to_string(info_.size.width) + "x" + std::to_string(info_.size.height));
  }
  frame.index = static_cast<long>(next_);
  frame.timestamp_s = static_cast<double>(next_) / options_.fps;
  if (interrupted_ ||
      (options_.pacing == Pacing::source_rate &&
       !detail::pace(frame.timestamp_s, next_ == 0, pace_start_, pace_first_s_, interrupted_))) {
    end_ = {StreamEnd::interrupted, "interrupted: " + pattern_};
    open_ = false;
    return std::nullopt;
  }
  ++next_;
  frame.arrival = CaptureClock::now();
  return frame;
}

void ImageSource::close() {
  open_ = false;
  first_.release();
}

bool ImageSource::is_open() const { return open_; }

SourceInfo ImageSource::info() const { return info_; }

EndOfStream ImageSource::end() const { return end_; }

void ImageSource::interrupt() { interrupted_ = true; }

}  // namespace toonface
