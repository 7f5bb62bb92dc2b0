// JpegDecoder (DCT-scaled decode to a bound, errors, warnings) and fit_size, on frames of the committed
// recordings/synthetic_human.mp4 upscaled to 1280x720 and on synthetic images.
#include "capture/jpeg_decoder.h"
#include "capture/fit_size.h"

#include "mjpeg_clip.h"
#include "test_data.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <gtest/gtest.h>
#include <turbojpeg.h>

using namespace toonface;

namespace {

std::vector<std::uint8_t> encode(const cv::Mat& image,
                                 std::vector<int> params = {cv::IMWRITE_JPEG_QUALITY, 90}) {
  std::vector<std::uint8_t> jpeg;
  EXPECT_TRUE(cv::imencode(".jpg", image, jpeg, params));
  return jpeg;
}

/// \p image compressed by turbojpeg with chroma subsampling \p subsampling (TJSAMP_*): OpenCV 4.6's
/// writer always uses 4:2:0.
std::vector<std::uint8_t> encode_subsampled(const cv::Mat& image, int subsampling) {
  tjhandle handle = tjInitCompress();
  unsigned char* buffer = nullptr;
  unsigned long size = 0;
  int result = tjCompress2(handle, image.data, image.cols, static_cast<int>(image.step), image.rows, TJPF_BGR,
                           &buffer, &size, subsampling, 90, 0);
  EXPECT_EQ(result, 0) << tjGetErrorStr2(handle);
  std::vector<std::uint8_t> jpeg(buffer, buffer + (result == 0 ? size : 0));
  tjFree(buffer);
  tjDestroy(handle);
  return jpeg;
}

cv::Mat frame_720p() {
  std::vector<cv::Mat> frames = test::synthetic_human_frames(TOONFACE_SOURCE_DIR, 1);
  EXPECT_EQ(frames.size(), 1u) << "recordings/synthetic_human.mp4 unreadable";
  return frames.empty() ? cv::Mat(720, 1280, CV_8UC3, cv::Scalar(90, 120, 160)) : frames[0];
}

std::string error_of(JpegDecoder& decoder, const std::vector<std::uint8_t>& data, cv::Size fit = {}) {
  try {
    decoder.decode(data.data(), data.size(), fit);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(FitSize, KeepsAspectFitsAndNeverEnlarges) {
  EXPECT_EQ(fit_size({1280, 720}, {640, 480}), cv::Size(640, 360));
  EXPECT_EQ(fit_size({640, 480}, {1280, 720}), cv::Size(640, 480)) << "already fits: unchanged";
  EXPECT_EQ(fit_size({1280, 720}, {0, 0}), cv::Size(1280, 720)) << "0x0 is full size";
  EXPECT_EQ(fit_size({1280, 720}, {0, 360}), cv::Size(640, 360)) << "a 0 side is free";
  EXPECT_EQ(fit_size({1280, 720}, {320, 0}), cv::Size(320, 180));
  EXPECT_EQ(fit_size({10000, 10}, {100, 100}), cv::Size(100, 1)) << "never below one pixel";
  for (cv::Size source : {cv::Size(1001, 667), cv::Size(333, 1000), cv::Size(1920, 1080)})
    for (cv::Size fit : {cv::Size(640, 480), cv::Size(100, 100), cv::Size(17, 5)}) {
      cv::Size out = fit_size(source, fit);
      EXPECT_LE(out.width, fit.width);
      EXPECT_LE(out.height, fit.height);
      EXPECT_TRUE(out.width == fit.width || out.height == fit.height) << "the bound is reached on one side";
      double scale = std::min(double(fit.width) / source.width, double(fit.height) / source.height);
      EXPECT_LE(std::abs(out.width - source.width * scale), 1.0) << source << " in " << fit;
      EXPECT_LE(std::abs(out.height - source.height * scale), 1.0) << source << " in " << fit;
    }
  EXPECT_THROW(fit_size({640, 480}, {-1, 10}), std::invalid_argument);
  EXPECT_THROW(fit_size({0, 480}, {10, 10}), std::invalid_argument);
}

TEST(JpegDecoder, ChoosesTheLargestDctScaleThatFits) {
  const cv::Size hd(1280, 720);
  struct Case {
    cv::Size fit;
    JpegScale want;
  };
  // 640x480: 5/8 gives 800x450 (too wide), 1/2 gives 640x360. 1000x1000: 7/8 = 1120 wide is too wide,
  // 3/4 = 960x540 fits. 500x500: 1/2 = 640 too wide, 3/8 = 480x270 fits.
  for (Case c : {Case{{0, 0}, {1, 1}}, Case{{1280, 720}, {1, 1}}, Case{{640, 480}, {1, 2}},
                 Case{{1000, 1000}, {3, 4}}, Case{{500, 500}, {3, 8}}, Case{{320, 240}, {1, 4}},
                 Case{{160, 90}, {1, 8}}, Case{{100, 100}, {1, 8}}}) {
    JpegScale s = JpegDecoder::dct_scale(hd, c.fit);
    EXPECT_EQ(s.num * c.want.denom, c.want.num * s.denom)
        << "fit " << c.fit << ": " << s.num << "/" << s.denom;
  }
  EXPECT_EQ(JpegDecoder::decoded_size(hd, {640, 480}), cv::Size(640, 360));
  EXPECT_EQ(JpegDecoder::decoded_size(hd, {100, 100}), fit_size(hd, {100, 100}))
      << "below 1/8 the rest is a resize to fit_size";
}

TEST(JpegDecoder, DecodesToTheSizeItAnnounces) {
  JpegDecoder decoder;
  for (cv::Size size : {cv::Size(1280, 720), cv::Size(1001, 667), cv::Size(31, 17)}) {
    cv::Mat image(size, CV_8UC3);
    cv::randu(image, 0, 255);
    std::vector<std::uint8_t> jpeg = encode(image);
    EXPECT_EQ(decoder.read_size(jpeg.data(), jpeg.size()), size);
    for (cv::Size fit :
         {cv::Size(0, 0), cv::Size(640, 480), cv::Size(500, 500), cv::Size(100, 100), cv::Size(3, 3)}) {
      cv::Mat out = decoder.decode(jpeg.data(), jpeg.size(), fit);
      EXPECT_EQ(out.type(), CV_8UC3);
      EXPECT_TRUE(out.isContinuous());
      EXPECT_EQ(out.size(), JpegDecoder::decoded_size(size, fit)) << size << " in " << fit;
      if (fit.width > 0) {
        EXPECT_LE(out.cols, fit.width);
        EXPECT_LE(out.rows, fit.height);
      }
    }
  }
  EXPECT_EQ(decoder.warnings(), 0);
}

TEST(JpegDecoder, FittedDecodeIsCloseToTheFullDecodeShrunkWithInterArea) {
  cv::Mat frame = frame_720p();
  std::vector<std::uint8_t> jpeg = encode(frame);
  JpegDecoder decoder;
  cv::Mat full = decoder.decode(jpeg.data(), jpeg.size());
  ASSERT_EQ(full.size(), cv::Size(1280, 720));
  for (cv::Size fit : {cv::Size(640, 480), cv::Size(500, 500), cv::Size(320, 240), cv::Size(100, 100)}) {
    cv::Mat fitted = decoder.decode(jpeg.data(), jpeg.size(), fit);
    cv::Mat reference;
    cv::resize(full, reference, fitted.size(), 0.0, 0.0, cv::INTER_AREA);
    double diff = test::mean_abs_diff(fitted, reference);
    EXPECT_LT(diff, 3.0) << "fit " << fit << " gives " << fitted.size();
    RecordProperty("mean_abs_diff_" + std::to_string(fit.width), std::to_string(diff));
  }
  EXPECT_EQ(JpegDecoder::dct_scale(full.size(), {640, 480}).denom, 2) << "640x360 is a plain 1/2 DCT";
}

TEST(JpegDecoder, GreyscaleAndSubsamplingsDecodeToBgr) {
  cv::Mat frame = frame_720p(), grey;
  cv::cvtColor(frame, grey, cv::COLOR_BGR2GRAY);
  JpegDecoder decoder;
  std::vector<std::uint8_t> jpeg = encode(grey);
  cv::Mat out = decoder.decode(jpeg.data(), jpeg.size(), {640, 480});
  EXPECT_EQ(out.type(), CV_8UC3);
  EXPECT_EQ(out.size(), cv::Size(640, 360));
  cv::Mat reference;
  cv::resize(grey, reference, out.size(), 0.0, 0.0, cv::INTER_AREA);
  cv::cvtColor(reference, reference, cv::COLOR_GRAY2BGR);
  EXPECT_LT(test::mean_abs_diff(out, reference), 3.0);
  for (int sampling : {TJSAMP_444, TJSAMP_422, TJSAMP_420, TJSAMP_440, TJSAMP_411}) {
    jpeg = encode_subsampled(frame, sampling);
    cv::Mat fitted = decoder.decode(jpeg.data(), jpeg.size(), {640, 480});
    cv::resize(frame, reference, fitted.size(), 0.0, 0.0, cv::INTER_AREA);
    EXPECT_LT(test::mean_abs_diff(fitted, reference), 4.0) << "TJSAMP " << sampling;
  }
  jpeg = encode(frame, {cv::IMWRITE_JPEG_QUALITY, 90, cv::IMWRITE_JPEG_PROGRESSIVE, 1});
  EXPECT_EQ(decoder.decode(jpeg.data(), jpeg.size(), {640, 480}).size(), cv::Size(640, 360)) << "progressive";
}

TEST(JpegDecoder, BadDataIsAOneLineRuntimeError) {
  std::vector<std::uint8_t> jpeg = encode(frame_720p());
  JpegDecoder decoder;
  std::vector<std::uint8_t> half(jpeg.begin(), jpeg.begin() + jpeg.size() / 2);
  std::vector<std::uint8_t> garbage(500, 0xAB);
  std::vector<std::uint8_t> header_only(jpeg.begin(), jpeg.begin() + 600);
  std::vector<std::uint8_t> no_soi = jpeg;
  no_soi[0] = 0;
  for (const auto& [name, data] :
       {std::pair{"half", half}, std::pair{"garbage", garbage}, std::pair{"header only", header_only},
        std::pair{"no SOI", no_soi}, std::pair{"empty", std::vector<std::uint8_t>{}}}) {
    for (cv::Size fit : {cv::Size(0, 0), cv::Size(640, 480)}) {
      std::string error = error_of(decoder, data, fit);
      EXPECT_FALSE(error.empty()) << name;
      EXPECT_EQ(error.find('\n'), std::string::npos) << name << ": " << error;
    }
  }
  EXPECT_NE(error_of(decoder, half).find("truncated"), std::string::npos) << error_of(decoder, half);
  EXPECT_NE(error_of(decoder, garbage).find("JPEG"), std::string::npos) << error_of(decoder, garbage);
  EXPECT_THROW(decoder.decode(nullptr, 0), std::runtime_error);
  EXPECT_THROW(decoder.decode(jpeg.data(), jpeg.size(), {-1, 5}), std::invalid_argument);
  EXPECT_EQ(decoder.decode(jpeg.data(), jpeg.size(), {640, 480}).size(), cv::Size(640, 360))
      << "the decoder still works after errors";
}

TEST(JpegDecoder, AFewCorruptBytesAreAWarningNotAnError) {
  cv::Mat frame = frame_720p();
  std::vector<std::uint8_t> jpeg = encode(frame);
  JpegDecoder decoder;
  cv::Mat clean = decoder.decode(jpeg.data(), jpeg.size(), {640, 480});
  // Entropy-coded bytes in the middle of the picture, away from the markers: the Huffman decoder
  // loses its way for a few blocks and resynchronises at the next restart or gives up with a warning.
  std::vector<std::uint8_t> damaged = jpeg;
  for (std::size_t i = jpeg.size() / 2; i < jpeg.size() / 2 + 8; ++i)
    if (damaged[i] != 0xFF && damaged[i - 1] != 0xFF) damaged[i] = 0x00;
  cv::Mat out = decoder.decode(damaged.data(), damaged.size(), {640, 480});
  EXPECT_EQ(out.size(), clean.size());
  EXPECT_EQ(decoder.warnings(), 1) << "counted";
  EXPECT_FALSE(decoder.last_warning().empty());
  // Camera buffers often carry padding after the end-of-image marker: not a warning.
  std::vector<std::uint8_t> padded = jpeg;
  padded.resize(jpeg.size() + 4096, 0);
  EXPECT_EQ(cv::norm(decoder.decode(padded.data(), padded.size(), {640, 480}), clean, cv::NORM_INF), 0.0);
  EXPECT_EQ(decoder.warnings(), 1);
}

TEST(JpegDecoder, HugeDeclaredSizeIsRefusedBeforeAllocating) {
  cv::Mat tiny(8, 8, CV_8UC3, cv::Scalar(1, 2, 3));
  std::vector<std::uint8_t> jpeg = encode(tiny);
  // SOF0: FF C0, length (2 bytes), precision (1), height (2), width (2).
  std::size_t sof = 0;
  for (std::size_t i = 0; i + 1 < jpeg.size(); ++i)
    if (jpeg[i] == 0xFF && (jpeg[i + 1] == 0xC0 || jpeg[i + 1] == 0xC2)) {
      sof = i;
      break;
    }
  ASSERT_GT(sof, 0u);
  jpeg[sof + 5] = jpeg[sof + 7] = 0xFF;  // 65500 x 65500, libjpeg's largest
  jpeg[sof + 6] = jpeg[sof + 8] = 0xDC;
  JpegDecoder decoder;
  EXPECT_EQ(decoder.read_size(jpeg.data(), jpeg.size()), cv::Size(65500, 65500));
  std::string error = error_of(decoder, jpeg);
  EXPECT_NE(error.find("too large"), std::string::npos) << error;
}

TEST(JpegDecoder, MovesKeepTheHandle) {
  std::vector<std::uint8_t> jpeg = encode(cv::Mat(48, 64, CV_8UC3, cv::Scalar(10, 20, 30)));
  JpegDecoder a;
  JpegDecoder b(std::move(a));
  EXPECT_EQ(b.decode(jpeg.data(), jpeg.size()).size(), cv::Size(64, 48));
  JpegDecoder c;
  c = std::move(b);
  EXPECT_EQ(c.decode(jpeg.data(), jpeg.size(), {32, 32}).size(), cv::Size(32, 24));
}

TEST(JpegDecoder, UvcFramesWithoutHuffmanTablesUseTheStandardOnes) {
  // UVC cameras' MJPEG leaves out the DHT segments (FF C4); every decoder falls back to the tables of
  // the JPEG standard's annex K, which libjpeg's encoder (OpenCV's imencode) uses too.
  cv::Mat frame = frame_720p();
  std::vector<std::uint8_t> jpeg = encode(frame), stripped;
  for (std::size_t i = 0; i < jpeg.size();) {
    if (jpeg[i] == 0xFF && jpeg[i + 1] == 0xC4) {
      i += 2 + (jpeg[i + 2] << 8 | jpeg[i + 3]);
      continue;
    }
    if (jpeg[i] == 0xFF && jpeg[i + 1] == 0xDA) {
      stripped.insert(stripped.end(), jpeg.begin() + static_cast<std::ptrdiff_t>(i), jpeg.end());
      break;
    }
    stripped.push_back(jpeg[i++]);
  }
  ASSERT_LT(stripped.size(), jpeg.size());
  JpegDecoder decoder;
  cv::Mat with = decoder.decode(jpeg.data(), jpeg.size(), {640, 480});
  cv::Mat without = decoder.decode(stripped.data(), stripped.size(), {640, 480});
  EXPECT_EQ(cv::norm(with, without, cv::NORM_INF), 0.0);
  EXPECT_EQ(decoder.warnings(), 0);
}
