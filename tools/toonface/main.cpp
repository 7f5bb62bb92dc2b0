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
  toonface::cli::add_remesh_command(app);
  toonface::cli::add_assets_command(app);
  toonface::cli::add_build_pca_command(app);
  toonface::cli::add_train_asm_command(app);
  toonface::cli::add_eval_landmarks_command(app);
  toonface::cli::add_eval_video_command(app);
  toonface::cli::add_annotate_command(app);
  toonface::cli::add_devices_command(app);
  toonface::cli::add_eval_weights_command(app);
  toonface::cli::add_replay_command(app);
  toonface::cli::add_live_command(app);
  toonface::cli::add_eval_reconstruct_command(app);
  toonface::cli::add_build_avatar_command(app);
  toonface::cli::add_clone_command(app);
  toonface::cli::add_eval_clone_command(app);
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
