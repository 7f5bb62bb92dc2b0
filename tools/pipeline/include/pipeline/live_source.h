#pragma once
/// \file live_source.h
/// \brief The live commands' frame source: a V4L2 camera, or a video file played at its own rate as if it
/// were one (tests, latency measurements).
#include <capture/frame_source.h>

#include <memory>
#include <string>

namespace toonface {

/// \brief What the live source is asked for.
struct LiveSourceOptions {
  cv::Size camera{640, 480};  ///< the capture size asked of a camera (the driver picks the nearest)
  cv::Size fit{640, 480};     ///< frames handed out fit inside it (0x0: their own size)
};

/// \brief Opens \p video (paced at its own rate) when given, else the camera \p device (empty: the first
/// one found), and sets \p name to what to show the user.
/// \throw std::runtime_error with a one-line reason (no such file, no camera, busy, not a video device).
std::unique_ptr<FrameSource> open_live_source(const std::string& video, const std::string& device,
                                              std::string& name, const LiveSourceOptions& options = {});

}  // namespace toonface
