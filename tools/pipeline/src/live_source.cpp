// The live commands' frame source (see live_source.h).
#include "pipeline/live_source.h"

#include <capture/v4l2_camera_source.h>
#include <capture/video_file_source.h>

#include <filesystem>
#include <stdexcept>

namespace toonface {

std::unique_ptr<FrameSource> open_live_source(const std::string& video, const std::string& device,
                                              std::string& name, const LiveSourceOptions& live) {
  namespace fs = std::filesystem;
  std::unique_ptr<FrameSource> source;
  if (!video.empty()) {
    if (!fs::exists(video)) throw std::runtime_error("video '" + video + "' does not exist");
    VideoFileOptions options;
    options.pacing = Pacing::source_rate;
    options.fit = live.fit;
    source = std::make_unique<VideoFileSource>(video, options);
    name = video;
  } else {
    if (!device.empty() && !fs::exists(device))
      throw std::runtime_error("no camera at " + device + ": no such device");
    std::shared_ptr<V4l2Device> v4l2 = make_system_v4l2_device();
    const CameraInfo camera = find_camera(*v4l2, device);
    CameraRequest request;
    request.width = live.camera.width, request.height = live.camera.height;
    request.fit = live.fit;
    source = std::make_unique<V4l2CameraSource>(v4l2, camera.path, request);
    name = camera.path + " (" + camera.name + ")";
  }
  source->open();  // busy, unplugged, not a video: thrown here, before the slow setup
  return source;
}

}  // namespace toonface
