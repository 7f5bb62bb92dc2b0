// `toonface compare-images A.png B.png`: two renders of one view compared (evaluation/image_comparison.h),
// e.g. toonface's frame against three.js's (tools/check-glb --render): silhouette IoU and the colour
// difference where both show the avatar.
#include "commands.h"
#include "common.h"

#include <evaluation/image_comparison.h>
#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>

namespace toonface::cli {
namespace {

/// "R,G,B" with each in 0..255, as OpenCV's B, G, R.
cv::Vec3b parse_rgb(const std::string& text) {
  std::istringstream in(text);
  int rgb[3];
  char comma1 = 0, comma2 = 0;
  if (!(in >> rgb[0] >> comma1 >> rgb[1] >> comma2 >> rgb[2]) || comma1 != ',' || comma2 != ',' ||
      !(in >> std::ws).eof())
    throw std::invalid_argument("--background '" + text + "': expected R,G,B, e.g. 255,255,255");
  for (int c : rgb)
    if (c < 0 || c > 255)
      throw std::invalid_argument("--background '" + text + "': each value must be 0..255");
  return {static_cast<unsigned char>(rgb[2]), static_cast<unsigned char>(rgb[1]),
          static_cast<unsigned char>(rgb[0])};
}

cv::Mat read_image(const std::string& path) {
  const cv::Mat image = cv::imread(path, cv::IMREAD_COLOR);
  if (image.empty()) throw std::runtime_error("cannot read the image '" + path + "'");
  return image;
}

}  // namespace

void add_compare_images_command(CLI::App& app) {
  struct Args {
    std::string a, b, background = "255,255,255", report;
    int tolerance = ImageComparisonOptions{}.tolerance;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "compare-images", "Compare two renders of one view: silhouette IoU and colour difference inside both");
  cmd->add_option("a", args->a, "first image (PNG, JPEG, ...)")->required();
  cmd->add_option("b", args->b, "second image, of the same size")->required();
  cmd->add_option("--background", args->background,
                  "the views' background colour R,G,B (default 255,255,255)");
  cmd->add_option("--tolerance", args->tolerance,
                  "per-channel difference from the background still counted "
                  "as background")
      ->check(CLI::Range(0, 254));
  cmd->add_option("--report", args->report, "JSON report to write");
  cmd->callback([args] {
    ImageComparisonOptions options;
    options.background_bgr = parse_rgb(args->background);
    options.tolerance = args->tolerance;
    const cv::Mat a = read_image(args->a), b = read_image(args->b);
    ImageComparison r;
    try {
      r = compare_images(a, b, options);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("'" + args->a + "' and '" + args->b + "': " + e.what());
    }
    if (!args->report.empty()) {
      const cv::Rect& box = r.changed_box;
      write_report(
          {{"a", args->a},
           {"b", args->b},
           {"width", a.cols},
           {"height", a.rows},
           {"background", {options.background_bgr[2], options.background_bgr[1], options.background_bgr[0]}},
           {"tolerance", options.tolerance},
           {"iou", r.iou},
           {"colour_difference", r.colour_difference},
           {"pixels_a", r.pixels_a},
           {"pixels_b", r.pixels_b},
           {"pixels_both", r.pixels_both},
           {"pixels_either", r.pixels_either},
           {"pixels_changed", r.pixels_changed},
           {"changed_box", {box.x, box.y, box.width, box.height}}},
          args->report);
    }
    std::printf("iou %.3f colour_diff %.1f\n", r.iou, r.colour_difference);
  });
}

}  // namespace toonface::cli
