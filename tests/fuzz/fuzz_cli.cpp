// libFuzzer target: the toonface command line. Each input line is one argument after "toonface"; the
// binary's own CLI11 app (every subcommand, option, validator) parses it, with the commands' callbacks
// removed so that only parsing runs. A parse error is the expected outcome for bad arguments.
#include <commands.h>

#include "fuzz_input.h"

#include <cstdint>
#include <string>
#include <vector>

namespace {

void remove_callbacks(CLI::App& app) {
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
    sub->callback(std::function<void()>());
    remove_callbacks(*sub);
  }
}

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
  remove_callbacks(app);
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  toonface::fuzz::expect_clean([&] {
    try {
      app.parse(static_cast<int>(argv.size()), argv.data());
    } catch (const CLI::Error&) {  // ParseError and its kinds (CallForHelp, RequiredError, ...)
    }
  });
  return 0;
}
