// `toonface clone`: a source rig's expressions cloned onto a target face (paper Section 3B), written
// as an avatar folder (avatar.glb + avatar.json) the app plays. A user's glTF / VRM head keeps its file:
// the expressions become morph targets of its face mesh in a copy (avatar/gltf_edit.h).
#include <avatar/arkit.h>
#include <avatar/avatar_format.h>
#include <avatar/clone.h>

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "commands.h"
#include "common.h"
#include "rig_loading.h"

namespace toonface::cli {

namespace {

struct CloneArgs {
  std::string source_rig, target, output, method = "grbf", target_landmarks, data, report, source_output;
  std::string target_mesh, target_picture;
  bool write_obj = false, all_shapes = false, no_optimize = false;
};

void run_clone(const CloneArgs& args) {
  const auto start = std::chrono::steady_clock::now();
  const CloneMethod method = parse_clone_method(args.method);
  const std::optional<std::string> data = find_data_dir(args.data);
  BlendshapeRig source = load_rig_argument(args.source_rig, data);
  source.identities = {};  // identity modes are not expressions: not cloned
  if (!args.all_shapes) {
    // Keep the shapes the app can drive (ARKit counterparts) when the rig has any: ICT's 53 of 57.
    ShapeSet kept;
    for (int i = 0; i < source.expressions.size(); ++i)
      if (!arkit_from_ict(source.expressions.names[i]).empty()) {
        kept.names.push_back(source.expressions.names[i]);
        kept.deltas.push_back(source.expressions.deltas[i]);
      }
    if (kept.size() > 0 && kept.size() < source.expressions.size()) {
      std::printf("clone: %d of %d shapes have an ARKit counterpart; cloning those (--all-shapes for all)\n",
                  kept.size(), source.expressions.size());
      source.expressions = std::move(kept);
    }
  }
  const CloneTarget target =
      load_clone_target(args.target, data, args.target_landmarks, args.target_mesh, args.target_picture);
  if (target.gltf && args.write_obj)
    throw std::invalid_argument("--write-obj: not for a glTF target (the shapes go into its file)");
  if (!target.landmarks_from.empty())
    std::printf("clone: target landmarks %s\n", target.landmarks_from.c_str());
  std::printf("clone: %s (%d vertices, %d expressions) -> %s (%d vertices), method %s\n", source.name.c_str(),
              source.vertex_count(), source.expressions.size(), target.path.c_str(),
              target.mesh.vertex_count(), to_string(method).c_str());

  CloneOptions options;
  options.method = method;
  options.remesh.optimize = !args.no_optimize;
  ProgressBar progress("clone", source.expressions.size());
  ClonedRig cloned =
      clone_rig(source, target.mesh, target.texture, options, [&](int done, int) { progress.update(done); });
  progress.finish();
  cloned.on_target.name = source.name + "->" + target.name;

  AvatarInfo info;
  info.name = cloned.on_target.name;
  info.source = "toonface clone --source-rig " + args.source_rig + " --target " + args.target + " --method " +
                args.method;
  info.parameters = {
      {"method", to_string(method)},
      {"source_rig", source.name},
      {"target", target.path},
      {"optimize", options.remesh.optimize ? "true" : "false"},
      {"part_match_tolerance", std::to_string(options.part_match_tolerance)},
      {"rbf_kernel",
       options.remesh.rbf.kernel == RbfKernel::multiquadric ? "multiquadric" : "inverse_multiquadric"}};
  AvatarSaveOptions save;
  save.write_obj = args.write_obj;
  std::string written = args.output + "/avatar.glb";
  int targets = cloned.on_target.expressions.size();
  if (target.gltf) {
    const GltfEditResult edit =
        save_gltf_avatar(cloned.on_target, *target.gltf, target.face, target.gltf_file, args.output, info);
    written = gltf_avatar_file(args.output);
    targets = edit.added + edit.replaced;
    std::printf("clone: %d morph targets added to mesh '%s' (%d replaced)", edit.added,
                target.face.name.c_str(), edit.replaced);
    if (edit.kept_binary) std::printf("; the file's %zu binary bytes kept unchanged", edit.kept_binary);
    std::printf("\n");
    for (const std::string& note : edit.notes) std::printf("clone: %s\n", note.c_str());
  } else {
    save_avatar(cloned.on_target, args.output, info, save);
  }
  if (!args.source_output.empty()) {
    AvatarInfo src_info = info;
    src_info.name = source.name + "@" + target.name + " (source connectivity)";
    save_avatar(cloned.on_source, args.source_output, src_info, save);
  }
  const double total = seconds_since(start);
  if (!args.report.empty()) {
    nlohmann::json report = {{"source_rig", source.name},
                             {"target", target.path},
                             {"method", to_string(method)},
                             {"expressions", source.expressions.size()},
                             {"source_vertices", source.vertex_count()},
                             {"target_vertices", target.mesh.vertex_count()},
                             {"seconds_remesh", cloned.seconds_remesh},
                             {"seconds_setup", cloned.seconds_setup},
                             {"seconds_clone", cloned.seconds_clone},
                             {"seconds_total", cloned.seconds_total},
                             {"seconds_command", total},
                             {"output", args.output},
                             {"file", written}};
    if (target.gltf) report["face_mesh"] = target.face.name, report["morph_targets"] = targets;
    write_report(report, args.report);
  }
  std::printf(
      "clone: wrote %s and avatar.json (%d morph targets); cloning %.2f s (remesh %.2f s), command %.2f s\n",
      written.c_str(), targets, cloned.seconds_total, cloned.seconds_remesh, total);
}

}  // namespace

void add_clone_command(CLI::App& app) {
  auto args = std::make_shared<CloneArgs>();
  CLI::App* cmd =
      app.add_subcommand("clone", "Clone a rig's expressions onto a target face (an avatar folder)");
  cmd->add_option("--source-rig", args->source_rig,
                  "ict, builtin-human, a jeeliz name, or a folder (avatar, ICT pack, jeeliz set)")
      ->required();
  cmd->add_option(
         "--target", args->target,
         "target mesh (OBJ/PLY), glTF / VRM head (.glb, .gltf, .vrm), jeeliz name or folder, or avatar "
         "folder")
      ->required();
  cmd->add_option("--target-mesh", args->target_mesh,
                  "the face mesh of a glTF target by name (or 'mesh N'; default: the one on the head bone)");
  cmd->add_option("--target-picture", args->target_picture,
                  "write a glTF target's front view with the landmarks found on it (PNG)");
  cmd->add_option("--method", args->method, "grbf (the paper, default), deformation-transfer or naive")
      ->check(CLI::IsMember({"grbf", "deformation-transfer", "deformation_transfer", "naive"}));
  cmd->add_option("-o,--output", args->output,
                  "avatar folder to write (avatar.glb or, for a VRM target, avatar.vrm + avatar.json)")
      ->required();
  cmd->add_option(
      "--target-landmarks", args->target_landmarks,
      "target landmark file (vertex index per line; glTF: of the face mesh, its primitives in turn)");
  cmd->add_flag("--all-shapes", args->all_shapes,
                "clone every expression (default: only those with an ARKit name, when the rig has any)");
  cmd->add_flag("--no-optimize", args->no_optimize,
                "correspond through the G-RBF stage only (M0' without the mesh optimization)");
  cmd->add_flag("--write-obj", args->write_obj, "also write obj/neutral.obj and one OBJ per blendshape");
  cmd->add_option("--write-source-rig", args->source_output,
                  "also write the rig on the source's connectivity (Eq. 15) as an avatar folder");
  cmd->add_option("--data", args->data, "data folder (default: $TOONFACE_DATA or ../shared/data)");
  cmd->add_option("--report", args->report, "JSON report to write");
  cmd->callback([args] { run_clone(*args); });
}

}  // namespace toonface::cli
