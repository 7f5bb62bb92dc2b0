// libFuzzer target: the toonface command line. Each input line is one argument after "toonface"; the
// binary's own CLI11 app (every subcommand, option, validator) parses it and stops just before a command
// would run: the top-level parse-complete callback, which CLI11 calls after every option, validator and
// requirement and before any subcommand's callback, throws. (Removing the subcommands' callbacks
// instead would free the argument structs they own while the options still point into them.)
// A parse error is the expected outcome for bad arguments.
#include <commands.h>

#include "fuzz_input.h"

#include <cstdint>
#include <string>
#include <vector>

namespace {

struct ParsedWithoutRunning {};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<std::string> args{"toonface"};
  std::string current;
  for (std::size_t i = 0; i < size && args.size() < 64; ++i) {
    if (data[i] == '\n') {
      args.push_back(current);
      current.clear();
    } else {
      current.push_back(static_cast<char>(data[i]));
    }
  }
  if (!current.empty()) args.push_back(current);

  CLI::App app{"toonface"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "toonface");
  toonface::cli::add_commands(app);
  app.parse_complete_callback([] { throw ParsedWithoutRunning{}; });
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  toonface::fuzz::expect_clean([&] {
    try {
      app.parse(static_cast<int>(argv.size()), argv.data());
    } catch (const CLI::Error&) {  // ParseError and its kinds (CallForHelp, RequiredError, ...)
    } catch (const ParsedWithoutRunning&) {
    }
  });
  return 0;
}
