#pragma once
// Every subcommand of the toonface binary registers itself here: one file per command,
// each adds its CLI11 subcommand and the callback that runs it.
#include <CLI/CLI.hpp>

namespace toonface::cli {

void add_remesh_command(CLI::App& app);

}  // namespace toonface::cli
