// The list of the toonface binary's subcommands, in the order `toonface --help` shows them.
#include "commands.h"

namespace toonface::cli {

void add_commands(CLI::App& app) {
  add_remesh_command(app);
  add_assets_command(app);
  add_build_pca_command(app);
  add_train_asm_command(app);
  add_eyes_commands(app);
  add_train_asm_ranker_command(app);
  add_eval_landmarks_command(app);
  add_eval_video_command(app);
  add_annotate_command(app);
  add_devices_command(app);
  add_eval_weights_command(app);
  add_replay_command(app);
  add_play_command(app);
  add_live_command(app);
  add_eval_reconstruct_command(app);
  add_build_avatar_command(app);
  add_clone_command(app);
  add_eval_clone_command(app);
  add_render_clip_command(app);
  add_avatar_info_command(app);
  add_compare_images_command(app);
  add_compare_threejs_command(app);
}

}  // namespace toonface::cli
