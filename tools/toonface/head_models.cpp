// The PCA head models of build-pca, build-avatar and eval-reconstruct.
#include "head_models.h"

#include "common.h"

#include <avatar/builtin.h>

#include <algorithm>
#include <filesystem>
#include <optional>
#include <stdexcept>

namespace toonface::cli {

namespace {

std::optional<std::string> ict_folder(const std::string& data_flag) {
  std::optional<std::string> data = find_data_dir(data_flag);
  if (!data) return std::nullopt;
  const std::string folder = *data + "/meshes/ict-facekit";
  if (!std::filesystem::exists(folder + "/head_skin_shapes.bin")) return std::nullopt;
  return folder;
}

}  // namespace

BlendshapeRig identity_rig(const std::string& which, const std::string& data_flag) {
  if (which == "builtin") return builtin_human_rig();
  if (which == "ict") {
    std::optional<std::string> folder = ict_folder(data_flag);
    if (!folder)
      throw std::runtime_error(
          "ICT-FaceKit not found (<data>/meshes/ict-facekit; --data or $TOONFACE_DATA); "
          "use the built-in model ('builtin')");
    return load_ict_pack(*folder);
  }
  throw std::invalid_argument("head model must be 'ict' or 'builtin', got '" + which + "'");
}

std::string resolve_head_model(const std::string& which, const std::string& data_flag) {
  if (which != "auto") return which;
  return ict_folder(data_flag) ? "ict" : "builtin";
}

std::vector<Points> sample_heads(const BlendshapeRig& rig, int n, std::uint64_t seed,
                                 const std::string& label) {
  if (rig.identities.size() == 0) throw std::runtime_error("rig '" + rig.name + "' has no identity modes");
  std::vector<Points> heads;
  heads.reserve(static_cast<size_t>(std::max(n, 0)));
  ProgressBar bar(label, n);
  const Eigen::VectorXd none = Eigen::VectorXd::Zero(rig.expressions.size());
  for (int i = 0; i < n; ++i) {
    heads.push_back(rig.evaluate(
        builtin_identity_coefficients(seed + static_cast<std::uint64_t>(i), rig.identities.size()), none));
    bar.update(i + 1);
  }
  bar.finish();
  return heads;
}

PcaModel direct_head_model(const BlendshapeRig& rig, double kept_variance) {
  if (rig.identities.size() == 0) throw std::runtime_error("rig '" + rig.name + "' has no identity modes");
  PcaModel model = pca_from_identity_space(rig.neutral.positions, rig.identities.deltas, kept_variance);
  model.triangles = rig.neutral.triangles;
  model.landmarks = rig.neutral.features;
  return model;
}

}  // namespace toonface::cli
