#include "capture/recorded_source.h"

#include "capture/image_source.h"

#include <algorithm>
#include <cctype>
#include <filesystem>

namespace toonface {

std::unique_ptr<FrameSource> make_recorded_source(const std::string& path, Pacing pacing, double image_fps,
                                                  cv::Size fit) {
  namespace fs = std::filesystem;
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  bool image = false;
  for (const char* known : {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp", ".ppm", ".pgm"})
    image = image || ext == known;
  std::error_code ec;
  if (fs::is_directory(path, ec) || path.find_first_of("*?[") != std::string::npos || image)
    return std::make_unique<ImageSource>(path, ImageSourceOptions{.fps = image_fps, .pacing = pacing});
  return std::make_unique<VideoFileSource>(path, VideoFileOptions{.pacing = pacing, .fit = fit});
}

}  // namespace toonface
