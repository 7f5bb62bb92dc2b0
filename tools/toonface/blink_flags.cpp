#include "blink_flags.h"

#include <CLI/CLI.hpp>

namespace toonface {

void add_blink_flags(CLI::App& cmd, BlinkOptions& options) {
  cmd.add_option("--blink-symmetric-band", options.symmetric_band,
                 "left/right blink differences below this are averaged (0: eyes independent)")
      ->check(CLI::Range(0.0, 1.0));
  cmd.add_option("--blink-blend-band", options.blend_band, "width of the blend above the symmetric band")
      ->check(CLI::Range(0.0, 1.0));
  cmd.add_option("--blink-open-fraction", options.open_image_fraction,
                 "image eye openness, as a fraction of the calibrated open value, that still reads open")
      ->check(CLI::Range(0.05, 1.0));
  cmd.add_option("--blink-closed-fraction", options.closed_image_fraction,
                 "image eye openness, as a fraction of the calibrated open value, that reads closed")
      ->check(CLI::Range(0.0, 0.95));
}

nlohmann::json blink_flags_json(const BlinkOptions& options) {
  return {{"symmetric_band", options.symmetric_band},
          {"blend_band", options.blend_band},
          {"open_fraction", options.open_image_fraction},
          {"closed_fraction", options.closed_image_fraction}};
}

}  // namespace toonface
