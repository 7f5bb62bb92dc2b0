#pragma once
// Every subcommand of the toonface binary registers itself here: one file per command,
// each adds its CLI11 subcommand and the callback that runs it.
#include <CLI/CLI.hpp>

namespace toonface::cli {

/// \brief Adds every subcommand below to \p app (the toonface binary and the command-line fuzzer).
void add_commands(CLI::App& app);

void add_remesh_command(CLI::App& app);
void add_assets_command(CLI::App& app);
void add_build_pca_command(CLI::App& app);
void add_train_asm_command(CLI::App& app);
void add_eyes_commands(CLI::App& app);  ///< train-eyes, eval-eyes
void add_train_asm_ranker_command(CLI::App& app);
void add_eval_landmarks_command(CLI::App& app);
void add_eval_video_command(CLI::App& app);
void add_annotate_command(CLI::App& app);
void add_devices_command(CLI::App& app);
void add_eval_weights_command(CLI::App& app);
void add_replay_command(CLI::App& app);
void add_live_command(CLI::App& app);
void add_eval_reconstruct_command(CLI::App& app);
void add_build_avatar_command(CLI::App& app);
void add_clone_command(CLI::App& app);
void add_eval_clone_command(CLI::App& app);
void add_play_command(CLI::App& app);
void add_render_clip_command(CLI::App& app);
void add_avatar_info_command(CLI::App& app);
void add_compare_images_command(CLI::App& app);
void add_compare_threejs_command(CLI::App& app);

}  // namespace toonface::cli
