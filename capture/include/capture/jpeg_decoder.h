#pragma once
// Decoding one JPEG (an MJPEG camera buffer or video packet) straight to a bounded size with
// libjpeg-turbo's DCT scaling, so that no full-size image is made when a smaller one is all we need.
#include <opencv2/core.hpp>

#include <cstddef>
#include <cstdint>
#include <string>

namespace toonface {

/// A DCT scaling factor num/denom of libjpeg-turbo (1/1, 7/8, 3/4, 5/8, 1/2, 3/8, 1/4, 1/8).
struct JpegScale {
  int num = 1;
  int denom = 1;
};

/// \brief A TurboJPEG decompressor.
///
/// Represents: one turbojpeg handle (reused for every frame; creating one costs an allocation and
/// tables), decoding JPEG images to BGR8.
/// Requires: one thread at a time per decoder (the handle keeps per-decode state).
/// Ensures: decode() returns an owned CV_8UC3 image that fits the requested bound, or throws
/// std::runtime_error with a one-line reason; recoverable corruption (libjpeg "warnings": a few bad
/// bytes in the entropy-coded data) still gives an image and is counted in warnings(); data without
/// an end-of-image marker (a cut frame, whose lower part libjpeg would fill with grey) is an error.
class JpegDecoder {
 public:
  /// Images with more pixels than this are refused before any allocation (a 16k x 16k image; a
  /// camera's 4K frame is 8.3 M): a corrupt header must not ask for gigabytes.
  static constexpr long long max_pixels = 1LL << 28;

  /// \throw std::runtime_error if turbojpeg cannot create a decompressor.
  JpegDecoder();
  ~JpegDecoder();
  JpegDecoder(JpegDecoder&& other) noexcept;
  JpegDecoder& operator=(JpegDecoder&& other) noexcept;
  JpegDecoder(const JpegDecoder&) = delete;
  JpegDecoder& operator=(const JpegDecoder&) = delete;

  /// \brief The image size a JPEG's header gives, without decoding it.
  /// \throw std::runtime_error if the header cannot be read.
  cv::Size read_size(const std::uint8_t* data, std::size_t size);

  /// \brief Decodes \p size bytes at \p data to BGR8 fitting inside \p fit (0x0: full size).
  ///
  /// Uses the largest DCT scale <= 1 whose result fits (see dct_scale); when even 1/8 is too large,
  /// the 1/8 image is shrunk with cv::INTER_AREA to fit_size(native size, fit).
  /// Ensures: result is CV_8UC3, owns its pixels, and has size decoded_size(read_size(...), fit).
  /// \throw std::runtime_error for data that is empty, not a JPEG, corrupt beyond recovery, truncated
  /// (no end-of-image marker), too large (max_pixels) or in a colour space turbojpeg cannot turn into
  /// BGR (CMYK); std::invalid_argument for a negative \p fit.
  cv::Mat decode(const std::uint8_t* data, std::size_t size, cv::Size fit = {});

  /// \brief Decodes that succeeded despite recoverable corruption, since construction.
  long warnings() const { return warnings_; }
  /// \brief turbojpeg's text for the most recent such warning ("" if none yet).
  const std::string& last_warning() const { return last_warning_; }

  /// \brief The largest scale <= 1 turbojpeg offers whose result (each side rounded up, as libjpeg
  /// does) fits inside \p fit; 1/8 when none does; 1/1 for fit 0x0.
  static JpegScale dct_scale(cv::Size native, cv::Size fit);
  /// \brief The size decode() returns for an image of \p native size.
  static cv::Size decoded_size(cv::Size native, cv::Size fit);

 private:
  void* handle_ = nullptr;  // tjhandle
  long warnings_ = 0;
  std::string last_warning_;
};

}  // namespace toonface
