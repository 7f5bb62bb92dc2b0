// libFuzzer target: JpegDecoder::decode on MJPEG camera buffers and video packets, at full size and at
// the fits the live path uses (a DCT scale; below 1/8 a resize).
#include <capture/jpeg_decoder.h>

#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace toonface;
  JpegDecoder decoder;
  for (cv::Size fit : {cv::Size(0, 0), cv::Size(640, 480), cv::Size(7, 5)}) {
    fuzz::expect_clean([&] {
      // Full size only for headers of modest size: the fuzzer would otherwise spend its time filling
      // 16k x 16k images from a few bytes (the limit itself is checked by every fit).
      if (fit.width == 0) {
        const cv::Size native = decoder.read_size(data, size);
        if (static_cast<long long>(native.width) * native.height > (1LL << 22)) return;
      }
      const cv::Mat image = decoder.decode(data, size, fit);
      if (image.type() != CV_8UC3 || image.empty()) __builtin_trap();
      if (fit.width > 0 && (image.cols > fit.width || image.rows > fit.height)) __builtin_trap();
    });
  }
  return 0;
}
