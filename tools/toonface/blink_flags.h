#pragma once
/// \file blink_flags.h
/// \brief The blink options as command-line flags, the same in every command that turns eyes into
/// blinks (replay, live, eval-weights-yale).

#include <tracking/blink.h>

#include <nlohmann/json.hpp>

namespace CLI {
class App;
}

namespace toonface {

/// \brief Adds --blink-symmetric-band, --blink-blend-band, --blink-open-fraction and
/// --blink-closed-fraction to \p cmd, writing into \p options (which must outlive the parse).
void add_blink_flags(CLI::App& cmd, BlinkOptions& options);

/// \brief The options add_blink_flags() sets, for a report.
nlohmann::json blink_flags_json(const BlinkOptions& options);

}  // namespace toonface
