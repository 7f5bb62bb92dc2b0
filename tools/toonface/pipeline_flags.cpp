// The shared flags of replay, live and play (see pipeline_flags.h).
#include "pipeline_flags.h"

#include "blink_flags.h"
#include "common.h"
#include "face_flags.h"

#include <pipeline/avatar_loading.h>
#include <pipeline/vmc_io.h>

#include <CLI/CLI.hpp>

#include <cstdint>
#include <cstdio>
#include <functional>
#include <stdexcept>

namespace toonface::cli {

namespace {

cv::Size parse_view_size(const std::string& text, const std::string& flag = "--size") {
  const auto [w, h] = parse_size(text, 7680, 4320, flag);
  return {w, h};
}

cv::Vec3b parse_background(const std::string& text) {
  int r = 0, g = 0, b = 0;
  char extra = 0;
  if (std::sscanf(text.c_str(), "%d,%d,%d%c", &r, &g, &b, &extra) != 3 || r < 0 || g < 0 || b < 0 ||
      r > 255 || g > 255 || b > 255)
    throw std::invalid_argument("background '" + text + "': use R,G,B from 0 to 255, e.g. 0,255,0");
  return {std::uint8_t(b), std::uint8_t(g), std::uint8_t(r)};
}

// A CLI11 check that runs \p parse: its exception's message, or "" when the value parses.
template <typename Parse>
std::function<std::string(const std::string&)> checked_by(Parse parse) {
  return [parse](const std::string& s) {
    try {
      parse(s);
      return std::string();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
  };
}

}  // namespace

void add_pipeline_flags(CLI::App& cmd, PipelineFlags& flags, FlagSet set) {
  cmd.add_option("--avatar", flags.avatar, avatar_choices_help());
  cmd.add_option("--framing", flags.framing,
                 "glTF / VRM avatars: head, bust (default: head and shoulders) or full")
      ->check(CLI::IsMember({"head", "bust", "full"}));
  cmd.add_option("--background", flags.background, "background colour R,G,B (e.g. 0,255,0 for chroma key)")
      ->check(checked_by(parse_background));
  cmd.add_option("--drive-map", flags.drive_map,
                 "glTF / VRM avatars: a JSON file saying which ARKit weights move which morph targets or VRM "
                 "expressions (see `avatar-info --drive-map`)");
  cmd.add_flag("--toon", flags.toon, "glTF / VRM avatars: our toon shading and ink outline");
  cmd.add_option("--record", flags.record, "mp4 to write (the shown frames at the source's rate)");
  cmd.add_option("--weights", flags.weights, "weights CSV to write (Live Link Face layout)");
  cmd.add_option("--size", flags.size, "the avatar's image size, WIDTHxHEIGHT (default 400x300)")
      ->check(checked_by([](const std::string& v) { return parse_view_size(v); }));
  cmd.add_option("--raw-video", flags.raw_video,
                 "raw frames to a file, or - for stdout (size and rate printed on stderr), e.g. "
                 "`--raw-video - | ffmpeg -f rawvideo -pix_fmt bgr24 -s WxH -r FPS -i - out.mp4`");
  cmd.add_option("--raw-video-format", flags.raw_video_format, "bgr24 (default) or yuv420p")
      ->check(CLI::IsMember({"bgr24", "yuv420p"}));
  flags.vmc_option =
      cmd.add_option("--vmc", flags.vmc,
                     "send the face over the VMC protocol (VSeeFace, VNyan, Warudo, ...) to [HOST:]PORT; "
                     "alone: 127.0.0.1:39539")
          ->expected(0, 1);
  cmd.add_option("--vmc-names", flags.vmc_names,
                 "arkit (default: the 52 ARKit names, perfect sync), vrm (the VRM presets) or both")
      ->check(CLI::IsMember({"arkit", "vrm", "both"}));
  cmd.add_option(
      "--virtual-camera", flags.virtual_camera,
      "a v4l2loopback device (/dev/videoN) that other programs then see as a webcam showing the avatar");
  cmd.add_option("--virtual-camera-format", flags.virtual_camera_format, "yuyv (default), yu12 or rgb24")
      ->check(CLI::IsMember({"yuyv", "yu12", "rgb24"}));
  cmd.add_option("--virtual-camera-size", flags.virtual_camera_size, "640x480 (default) or 1280x720")
      ->check(CLI::IsMember({"640x480", "1280x720"}));
  cmd.add_option("--virtual-camera-view", flags.virtual_camera_view,
                 "avatar (default: the avatar alone) or shown (the shown frame, side by side when it is)")
      ->check(CLI::IsMember({"avatar", "shown"}));
  if (set == FlagSet::play) return;
  cmd.add_option("--input-size", flags.input_size,
                 "camera and video frames are decoded shrunk to fit WIDTHxHEIGHT for tracking and showing "
                 "(default 640x480; MJPEG at a reduced scale, so 1280x720 costs little more than 640x480), "
                 "or native for their own size")
      ->check([](const std::string& s) {
        return s == "native"
                   ? std::string()
                   : checked_by([](const std::string& v) { return parse_view_size(v, "--input-size"); })(s);
      });
  cmd.add_option("--tracker", flags.tracker, "landmark tracker: asm or dlib")
      ->check(CLI::IsMember({"asm", "dlib"}));
  add_blink_flags(cmd, flags.blink);
  add_face_flag(cmd, flags.tracking);
  if (set == FlagSet::live) {
    flags.side_by_side = true;
    return;
  }
  cmd.add_flag("--side-by-side", flags.side_by_side,
               "show and record the camera frame (with landmarks) left of the avatar");
}

Avatar load_flagged_avatar(const PipelineFlags& flags, const std::optional<std::string>& data) {
  Avatar avatar = load_named_avatar(flags.avatar, data);
  if (!flags.drive_map.empty()) apply_drive_map(avatar, flags.drive_map);
  return avatar;
}

cv::Size input_fit(const PipelineFlags& flags) {
  return flags.input_size == "native" ? cv::Size() : parse_view_size(flags.input_size, "--input-size");
}

PipelineConfig pipeline_config(const PipelineFlags& flags) {
  PipelineConfig c;
  c.puppeteer.tracker = flags.tracker;
  c.puppeteer.blink = flags.blink;
  c.puppeteer.tracking = flags.tracking;
  c.view.size = parse_view_size(flags.size);
  c.view.side_by_side = flags.side_by_side;
  c.view.framing = parse_framing(flags.framing);
  c.view.toon = flags.toon;
  if (!flags.background.empty()) c.view.background = parse_background(flags.background);
  c.outputs.record = flags.record;
  c.outputs.weights = flags.weights;
  c.outputs.raw_video = flags.raw_video;
  c.outputs.raw_video_options.format = parse_video_pixel_format(flags.raw_video_format);
  c.outputs.virtual_camera = flags.virtual_camera;
  c.outputs.virtual_camera_options.format = parse_video_pixel_format(flags.virtual_camera_format);
  const cv::Size camera = parse_view_size(flags.virtual_camera_size);
  c.outputs.virtual_camera_options.width = camera.width;
  c.outputs.virtual_camera_options.height = camera.height;
  c.outputs.virtual_camera_shown_frame = flags.virtual_camera_view == "shown";
  if ((flags.vmc_option && flags.vmc_option->count() > 0) || !flags.vmc.empty())
    c.outputs.vmc = parse_vmc_address(flags.vmc);
  c.outputs.vmc_names = parse_vmc_names(flags.vmc_names);
  return c;
}

}  // namespace toonface::cli
