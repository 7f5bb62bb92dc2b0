// `toonface compare-threejs AVATAR.glb`: toonface's render of a glTF / VRM avatar against three.js's
// (tools/check-glb) on the same camera, weights and head yaw, case by case (evaluation/threejs_comparison.h).
#include "commands.h"
#include "common.h"

#include <evaluation/threejs_comparison.h>
#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

namespace toonface::cli {

void add_compare_threejs_command(CLI::App& app) {
  struct Args {
    std::string avatar, size = "400x400", report, picture, backend = "cpu", check_glb, keep;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "compare-threejs",
      "Compare toonface's render of a glTF / VRM avatar with three.js's (tools/check-glb, headless "
      "Chromium): "
      "neutral, jawOpen, eyeBlinkLeft, mouthSmileLeft, head yaw 20; silhouette IoU and colour difference");
  cmd->add_option("avatar", args->avatar, "the avatar (.glb, .gltf, .vrm)")->required();
  cmd->add_option("--size", args->size, "the renders' size WIDTHxHEIGHT (default 400x400)");
  cmd->add_option("--report", args->report, "JSON report to write");
  cmd->add_option("--picture", args->picture,
                  "side-by-side picture to write: a row per case, toonface | three.js | 4x difference");
  cmd->add_option("--backend", args->backend, "toonface's back end: cpu (default) or gl")
      ->check(CLI::IsMember({"cpu", "gl"}));
  cmd->add_option("--check-glb", args->check_glb, "the check-glb script (default: the source tree's)");
  cmd->add_option("--keep", args->keep, "folder to keep VIEW.json and three.js's PNGs in");
  cmd->callback([args] {
    const auto [width, height] = parse_size(args->size, 4096, 4096);
    const cv::Size size(width, height);
    ThreejsComparisonOptions options;
    options.check_glb = args->check_glb.empty() ? project_root() + "/tools/check-glb" : args->check_glb;
    options.width = size.width;
    options.height = size.height;
    options.backend = args->backend == "gl" ? RenderBackend::gl : RenderBackend::cpu;
    options.work_dir = args->keep;
    const ThreejsComparison result = compare_with_threejs(args->avatar, options);
    for (const ThreejsCaseResult& r : result.cases)
      std::printf("%s iou %.3f colour_diff %.1f\n", r.which.name.c_str(), r.comparison.iou,
                  r.comparison.colour_difference);
    std::printf("min_iou %.3f\n", result.min_iou);
    if (!args->picture.empty() && !cv::imwrite(args->picture, threejs_comparison_picture(result)))
      throw std::runtime_error("cannot write the picture '" + args->picture + "'");
    if (!args->report.empty()) {
      nlohmann::json report = threejs_comparison_report(result);
      report["backend"] = args->backend;
      write_report(report, args->report);
    }
  });
}

}  // namespace toonface::cli
