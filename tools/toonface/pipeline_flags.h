#pragma once
/// \file pipeline_flags.h
/// \brief The flags replay, live and play share (avatar, tracker, blinks, outputs), the same spelling in
/// each, turned into the pipeline library's configuration.
#include <pipeline/pipeline_run.h>

#include <optional>
#include <string>

namespace CLI {
class App;
class Option;
}  // namespace CLI

namespace toonface::cli {

/// \brief Which command's flags: replay and live track (live always shows the camera beside the avatar);
/// play does not track.
enum class FlagSet { replay, live, play };

/// \brief The parsed values of the shared flags.
struct PipelineFlags {
  std::string avatar, record, weights, tracker = "asm", size = "400x300";
  std::string framing = "bust", background, drive_map;  ///< glTF / VRM framing; R,G,B; map file
  bool side_by_side = false, toon = false;
  BlinkOptions blink;
  TrackerOptions tracking;  ///< --face
  std::string virtual_camera, virtual_camera_format = "yuyv", virtual_camera_size = "640x480",
                              virtual_camera_view = "avatar";
  std::string raw_video, raw_video_format = "bgr24";
  std::string input_size = "640x480";  ///< camera and video frames fit inside it (or "native")
  std::string vmc, vmc_names = "arkit";
  const CLI::Option* vmc_option = nullptr;  ///< to tell --vmc alone (the default address) from no --vmc
};

/// \brief True when the raw video goes to stdout: the command's messages then go to stderr.
inline bool stdout_taken(const PipelineFlags& flags) { return flags.raw_video == "-"; }

/// \brief Adds --avatar, --record, --weights, --size, --raw-video, --vmc, --virtual-camera (and for replay
/// and live (and for replay and live --tracker and the blink flags; --side-by-side for replay) to \p cmd,
/// writing into \p flags (which must outlive the parse).
void add_pipeline_flags(CLI::App& cmd, PipelineFlags& flags, FlagSet set);

/// \brief The avatar --avatar names, with --drive-map applied. \throw as load_named_avatar(),
/// apply_drive_map().
Avatar load_flagged_avatar(const PipelineFlags& flags, const std::optional<std::string>& data);

/// \brief The size camera and video frames are shrunk to fit (--input-size; 0x0 for "native").
/// \throw std::invalid_argument for a bad value.
cv::Size input_fit(const PipelineFlags& flags);

/// \brief The pipeline configuration the flags ask for. \throw std::invalid_argument for a bad --size or
/// --background.
PipelineConfig pipeline_config(const PipelineFlags& flags);

}  // namespace toonface::cli
