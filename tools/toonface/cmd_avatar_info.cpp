// `toonface avatar-info FILE [--drive-map MAP.json]`: what toonface finds in a user's glTF / VRM avatar and
// how the tracker's outputs would drive it (meshes, morph targets, bones, expressions, materials, what is
// unsupported), with the user's drive map applied when given.
#include "commands.h"
#include "common.h"

#include <avatar/gltf_drive.h>
#include <avatar/gltf_drive_map.h>
#include <avatar/gltf_preview.h>
#include <avatar/gltf_report.h>
#include <avatar/gltf_scene.h>

#include <cstdio>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace toonface::cli {

namespace {

struct AvatarInfoArgs {
  std::string file;
  std::string report;
  std::string preview;
  std::string drive_map;
};

// The preview's faces: rest; jaw open with the left eye shut; a smile with the head turned right and down.
std::vector<PreviewFace> preview_faces() {
  std::vector<PreviewFace> faces(3);
  faces[1].weights[std::size_t(arkit_index("jawOpen"))] = 1.0;
  faces[1].weights[std::size_t(arkit_index("eyeBlinkLeft"))] = 1.0;
  faces[2].weights[std::size_t(arkit_index("mouthSmileLeft"))] = 1.0;
  faces[2].weights[std::size_t(arkit_index("mouthSmileRight"))] = 1.0;
  faces[2].yaw = 0.35, faces[2].pitch = 0.15;
  return faces;
}

void print_summary(const nlohmann::json& r) {
  std::printf(
      "%s: %s%s%s\n", r["file"].get<std::string>().c_str(),
      r["vrm"].get<std::string>().empty() ? "glTF 2.0" : ("VRM " + r["vrm"].get<std::string>()).c_str(),
      r["generator"].get<std::string>().empty() ? "" : ", made by ",
      r["generator"].get<std::string>().c_str());
  for (const auto& m : r["meshes"])
    std::printf("  mesh %-24s %6ld vertices %6ld triangles %3zu morph targets%s\n",
                m["name"].get<std::string>().c_str(), m["vertices"].get<long>(), m["triangles"].get<long>(),
                m["morph_targets"].size(), m["skinned"].get<bool>() ? ", skinned" : "");
  const auto& b = r["bones"];
  std::printf("  bones: head '%s', neck '%s', eyes '%s' '%s' (%s)\n", b["head"].get<std::string>().c_str(),
              b["neck"].get<std::string>().c_str(), b["left_eye"].get<std::string>().c_str(),
              b["right_eye"].get<std::string>().c_str(),
              b["source"].get<std::string>().empty() ? "none found" : b["source"].get<std::string>().c_str());
  std::printf("  materials %zu, images %zu, expressions %zu, look-at '%s'\n", r["materials"].size(),
              r["images"]["count"].get<std::size_t>(), r["expressions"].size(),
              r["look_at"].get<std::string>().c_str());
  const auto& d = r["drive"];
  const std::string mode = d["mode"];
  std::printf("  drive: %s", mode.c_str());
  if (mode == "arkit") std::printf(" (%d of the 52 ARKit shapes)", d["arkit_shapes_found"].get<int>());
  if (mode == "vrm") std::printf(" (presets: %zu)", d["vrm_presets"].size());
  if (mode == "pose")
    std::printf(" (no expressions: the head pose only; `toonface clone` can add the 53 ICT shapes)");
  std::printf("; %zu morph targets nothing drives\n", d["undriven"].size());
  if (!d["drive_map"].get<std::string>().empty())
    std::printf("  drive map %s: %zu overrides\n", d["drive_map"].get<std::string>().c_str(),
                d["overrides"].size());
  for (const auto& o : d["overrides"]) {
    std::string drive;
    if (o["drive"].is_null()) drive = "undriven";
    for (const auto& term : o["drive"].items()) {
      char gain[32];
      std::snprintf(gain, sizeof gain, "%g ", term.value().get<double>());
      drive += (drive.empty() ? "" : " + ") + std::string(gain) + term.key();
    }
    std::string sets;
    for (const auto& n : o["sets"]) sets += (sets.empty() ? "" : ", ") + n.get<std::string>();
    std::printf("    %s = %s (%s)\n", o["key"].get<std::string>().c_str(), drive.c_str(),
                sets.empty() ? "no target left: its meshes' own keys set them" : sets.c_str());
  }
  for (const auto& w : r["warnings"]) std::printf("  warning: %s\n", w.get<std::string>().c_str());
}

}  // namespace

void add_avatar_info_command(CLI::App& app) {
  auto args = std::make_shared<AvatarInfoArgs>();
  auto* cmd =
      app.add_subcommand("avatar-info",
                         "Show what toonface finds in a glTF / VRM avatar (.glb, .gltf, .vrm) and how the "
                         "face drives it");
  cmd->add_option("file", args->file, "the avatar file")->required();
  cmd->add_option("--report", args->report, "JSON report to write (everything found, per mesh and shape)");
  cmd->add_option(
      "--preview", args->preview,
      "PNG to write: the head at rest, with the jaw open and the left eye shut, and smiling turned "
      "right and down (a quick picture without the renderer)");
  cmd->add_option("--drive-map", args->drive_map,
                  "JSON drive map: which ARKit weights move which morph targets and VRM expressions, over "
                  "the automatic map (docs/examples/drive-map.json)");
  cmd->callback([args] {
    const GltfScene scene = load_gltf_scene(args->file);
    GltfDriveMap drive = map_tracker_outputs(scene);
    if (!args->drive_map.empty()) drive = load_drive_map(args->drive_map, scene, std::move(drive));
    const nlohmann::json report = gltf_scene_report(scene, drive);
    print_summary(report);
    if (!args->report.empty()) write_report(report, args->report);
    if (!args->preview.empty()) {
      std::vector<std::string> warnings;
      write_png(preview_gltf_faces(scene, drive, preview_faces(), 240, 300, &warnings), args->preview);
      for (const std::string& w : warnings) std::printf("  warning: %s\n", w.c_str());
      std::printf("  preview: %s\n", args->preview.c_str());
    }
  });
}

}  // namespace toonface::cli
