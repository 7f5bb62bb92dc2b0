#pragma once
// Picking the right FrameSource for a recording given on the command line.
#include "capture/frame_source.h"
#include "capture/video_file_source.h"

#include <memory>
#include <string>

namespace toonface {

/// \brief The source for \p path: an ImageSource for a folder, a glob pattern or an image file
/// (.png .jpg .jpeg .bmp .tif .tiff .webp .ppm .pgm), else a VideoFileSource. Not opened yet.
/// \p image_fps is the rate given to image sequences (videos keep their own); video frames fit inside
/// \p fit (VideoFileOptions::fit; 0x0: their own size).
std::unique_ptr<FrameSource> make_recorded_source(const std::string& path,
                                                  Pacing pacing = Pacing::as_fast_as_possible,
                                                  double image_fps = 25.0, cv::Size fit = {});

}  // namespace toonface
