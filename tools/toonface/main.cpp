// The toonface binary: one subcommand per file, errors caught here and reported in one line.
#include "commands.h"

#include <opencv2/core/utils/logger.hpp>

#include <cstdio>
#include <exception>

int main(int argc, char** argv) {
  // OpenCV's own warnings (e.g. imread of a missing file) would come before our one-line error.
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);
  CLI::App app{"toonface: a cartoon avatar that copies your face"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "toonface 0.1");
  toonface::cli::add_commands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "toonface: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
