#pragma once
// Private: describing an already opened V4L2 node (shared by listing and the camera source).
#include "capture/v4l2_camera_source.h"

#include <optional>

namespace toonface::detail {

/// \brief The camera behind \p fd, or std::nullopt if it is not a streaming video capture device.
std::optional<CameraInfo> describe_camera(V4l2Device& device, int fd, const std::string& path);

}  // namespace toonface::detail
