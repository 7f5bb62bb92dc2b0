// JPEG decoding through TurboJPEG 2.1 with DCT scaling (tjDecompress2 picks the IDCT size from the
// requested output size).
#include "capture/jpeg_decoder.h"

#include "capture/fit_size.h"

#include <turbojpeg.h>
#include <opencv2/imgproc.hpp>

#include <stdexcept>
#include <utility>

namespace toonface {

namespace {

// Accurate integer IDCT (turbojpeg's default), not TJFLAG_FASTDCT; but TJFLAG_FASTUPSAMPLE. Measured
// with bench_capture's BM_TurboJpeg720pFlags on a 1280x720 frame of recordings/synthetic_human.mp4
// (taskset -c 0): FASTDCT moves pixels by a mean of 1.09 of 255 at full size (0.92 at 1/2) for 9% less
// time at full size and none at 1/2 -- a visible precision loss for little, and the live path decodes
// scaled. FASTUPSAMPLE (nearest chroma upsampling instead of the triangle filter) moves them by 0.06 for
// 21% less time at full size and changes nothing at 1/2 (4:2:0 chroma is already at 1/2 there).
// TJFLAG_LIMITSCANS: a progressive JPEG with an absurd number of scans is an error, not minutes of work.
constexpr int decode_flags = TJFLAG_FASTUPSAMPLE | TJFLAG_LIMITSCANS;

int ceil_scaled(int length, JpegScale scale) { return (length * scale.num + scale.denom - 1) / scale.denom; }

cv::Size scaled(cv::Size native, JpegScale scale) {
  return {ceil_scaled(native.width, scale), ceil_scaled(native.height, scale)};
}

bool fits(cv::Size size, cv::Size fit) {
  return (fit.width == 0 || size.width <= fit.width) && (fit.height == 0 || size.height <= fit.height);
}

// A complete JPEG ends with the end-of-image marker FF D9, possibly followed by padding (cameras fill
// their buffers with zeros). The entropy-coded data never holds FF D9 (an FF there is stuffed as FF 00),
// so a cut frame does not end with one. libjpeg only warns about a missing end ("Premature end of JPEG
// file") and fills the rest grey: that is a damaged frame, not a picture to track.
bool ends_with_eoi(const std::uint8_t* data, std::size_t size) {
  std::size_t end = size;
  while (end > 0 && (data[end - 1] == 0x00 || data[end - 1] == 0xFF)) --end;
  return end >= 2 && data[end - 1] == 0xD9 && data[end - 2] == 0xFF;
}

}  // namespace

JpegDecoder::JpegDecoder() : handle_(tjInitDecompress()) {
  if (!handle_)
    throw std::runtime_error(std::string("cannot create a JPEG decoder: ") + tjGetErrorStr2(nullptr));
}

JpegDecoder::~JpegDecoder() {
  if (handle_) tjDestroy(handle_);
}

JpegDecoder::JpegDecoder(JpegDecoder&& other) noexcept
    : handle_(std::exchange(other.handle_, nullptr)),
      warnings_(other.warnings_),
      last_warning_(std::move(other.last_warning_)) {}

JpegDecoder& JpegDecoder::operator=(JpegDecoder&& other) noexcept {
  if (this != &other) {
    if (handle_) tjDestroy(handle_);
    handle_ = std::exchange(other.handle_, nullptr);
    warnings_ = other.warnings_;
    last_warning_ = std::move(other.last_warning_);
  }
  return *this;
}

JpegScale JpegDecoder::dct_scale(cv::Size native, cv::Size fit) {
  if (fit.width < 0 || fit.height < 0) throw std::invalid_argument("JPEG fit size must not be negative");
  int count = 0;
  const tjscalingfactor* factors = tjGetScalingFactors(&count);
  JpegScale best{1, 8};
  bool found = false;
  for (int i = 0; factors && i < count; ++i) {
    JpegScale s{factors[i].num, factors[i].denom};
    if (s.num > s.denom || !fits(scaled(native, s), fit)) continue;
    if (!found || static_cast<long>(s.num) * best.denom > static_cast<long>(best.num) * s.denom) best = s;
    found = true;
  }
  return best;
}

cv::Size JpegDecoder::decoded_size(cv::Size native, cv::Size fit) {
  cv::Size size = scaled(native, dct_scale(native, fit));
  return fits(size, fit) ? size : fit_size(native, fit);
}

cv::Size JpegDecoder::read_size(const std::uint8_t* data, std::size_t size) {
  if (!data || size == 0) throw std::runtime_error("not a JPEG: no data");
  int width = 0, height = 0, subsampling = 0, colourspace = 0;
  if (tjDecompressHeader3(handle_, data, static_cast<unsigned long>(size), &width, &height, &subsampling,
                          &colourspace) != 0)
    throw std::runtime_error(std::string("not a readable JPEG: ") + tjGetErrorStr2(handle_));
  if (width <= 0 || height <= 0) throw std::runtime_error("not a readable JPEG: empty image");
  return {width, height};
}

cv::Mat JpegDecoder::decode(const std::uint8_t* data, std::size_t size, cv::Size fit) {
  cv::Size native = read_size(data, size);
  if (static_cast<long long>(native.width) * native.height > max_pixels)
    throw std::runtime_error("JPEG too large: " + std::to_string(native.width) + "x" +
                             std::to_string(native.height));
  if (!ends_with_eoi(data, size)) throw std::runtime_error("truncated JPEG: no end-of-image marker");
  cv::Size out_size = scaled(native, dct_scale(native, fit));
  cv::Mat image(out_size, CV_8UC3);
  if (tjDecompress2(handle_, data, static_cast<unsigned long>(size), image.data, out_size.width,
                    static_cast<int>(image.step), out_size.height, TJPF_BGR, decode_flags) != 0) {
    if (tjGetErrorCode(handle_) != TJERR_WARNING)
      throw std::runtime_error(std::string("corrupt JPEG: ") + tjGetErrorStr2(handle_));
    ++warnings_;
    last_warning_ = tjGetErrorStr2(handle_);
  }
  if (fits(out_size, fit)) return image;
  cv::Mat shrunk;  // even 1/8 is too large: the rest with INTER_AREA, to the size kept from the native one
  cv::resize(image, shrunk, fit_size(native, fit), 0.0, 0.0, cv::INTER_AREA);
  return shrunk;
}

}  // namespace toonface
