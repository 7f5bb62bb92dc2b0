#pragma once
// Still images as a FrameSource: one image, a folder of images, or a glob pattern.
#include "capture/frame_source.h"
#include "capture/video_file_source.h"  // Pacing

#include <atomic>
#include <string>
#include <vector>

namespace toonface {

/// Options of ImageSource.
struct ImageSourceOptions {
  double fps = 25.0;  ///< the rate the sequence stands for (timestamps are index / fps)
  Pacing pacing = Pacing::as_fast_as_possible;
};

/// \brief Frames read from image files.
///
/// Represents: a single image file (one frame), every image in a folder (.png .jpg .jpeg .bmp .tif
/// .tiff .webp .ppm .pgm), or the files matching a glob such as "shots/frame_*.png"; files are taken
/// in natural order (frame_2 before frame_10).
/// Requires: every image readable and of the same size as the first.
/// Ensures: info().frame_count is the number of files; timestamp_s = index / fps.
class ImageSource : public FrameSource {
 public:
  explicit ImageSource(std::string pattern, ImageSourceOptions options = {});

  /// \throw std::runtime_error if nothing matches, the folder holds no images, or the first image
  /// cannot be read; std::invalid_argument if fps <= 0.
  void open() override;
  /// \throw std::runtime_error naming the file if an image cannot be read or its size differs.
  std::optional<Frame> next() override;
  void close() override;
  bool is_open() const override;
  SourceInfo info() const override;
  EndOfStream end() const override;
  void interrupt() override;

  /// The files in the order they are delivered (after open()).
  const std::vector<std::string>& files() const { return files_; }

 private:
  cv::Mat read_image(size_t i) const;

  std::string pattern_;
  ImageSourceOptions options_;
  std::vector<std::string> files_;
  SourceInfo info_;
  EndOfStream end_;
  bool open_ = false;
  size_t next_ = 0;
  cv::Mat first_;
  CaptureClock::time_point pace_start_{};
  double pace_first_s_ = 0.0;
  std::atomic<bool> interrupted_{false};
};

/// \brief True if \p a comes before \p b in natural order (digit runs compared as numbers).
bool natural_less(const std::string& a, const std::string& b);

}  // namespace toonface
