// `toonface devices`: the V4L2 cameras on this machine with their formats, sizes and rates.
#include "commands.h"

#include "capture/v4l2_camera_source.h"

#include <nlohmann/json.hpp>

#include <cstdio>

namespace toonface::cli {

namespace {

nlohmann::json to_json(const CameraInfo& camera) {
  nlohmann::json formats = nlohmann::json::array();
  for (const CameraPixelFormat& format : camera.formats) {
    nlohmann::json sizes = nlohmann::json::array();
    for (const CameraFrameSize& size : format.sizes)
      sizes.push_back(
          {{"width", size.width}, {"height", size.height}, {"fps", size.fps}, {"fps_range", size.fps_range}});
    formats.push_back({{"fourcc", fourcc_to_string(format.fourcc)},
                       {"description", format.description},
                       {"emulated", format.emulated},
                       {"usable", is_decodable_format(format.fourcc)},
                       {"stepwise", format.stepwise},
                       {"sizes", sizes}});
  }
  return {{"path", camera.path},
          {"name", camera.name},
          {"driver", camera.driver},
          {"bus", camera.bus},
          {"formats", formats}};
}

}  // namespace

void add_devices_command(CLI::App& app) {
  auto* cmd =
      app.add_subcommand("devices", "List the cameras (V4L2 video capture devices) and their formats");
  auto json = std::make_shared<bool>(false);
  cmd->add_flag("--json", *json, "Print the list as JSON");
  cmd->callback([json] {
    auto device = make_system_v4l2_device();
    std::vector<CameraInfo> cameras = list_cameras(*device);
    if (*json) {
      nlohmann::json list = nlohmann::json::array();
      for (const CameraInfo& camera : cameras) list.push_back(to_json(camera));
      std::printf("%s\n", list.dump(2).c_str());
      return;
    }
    // No camera is an answer, not an error: `live` is the command that needs one.
    if (cameras.empty()) {
      std::printf("no cameras found (no V4L2 video capture device in /dev/video*)\n");
      return;
    }
    for (const CameraInfo& camera : cameras) std::printf("%s", describe_camera(camera).c_str());
  });
}

}  // namespace toonface::cli
