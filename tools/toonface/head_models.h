#pragma once
// The PCA head models the commands use: the paper's sampled model (Eq. 9, heads drawn from a rig's
// identity space) or the exact model of that space, from ICT-FaceKit or the built-in human family.
#include <avatar/pca_model.h>
#include <avatar/rig.h>

#include <cstdint>
#include <string>

namespace toonface::cli {

/// \brief The rig whose identity space a model comes from: "ict" (<data>/meshes/ict-facekit) or
/// "builtin" (the built-in human family). \throw std::runtime_error if ICT is absent (saying what
/// to use instead), std::invalid_argument for another name.
BlendshapeRig identity_rig(const std::string& which, const std::string& data_flag);

/// \brief \p n heads with identity coefficients builtin_identity_coefficients(seed + i) (N(0, 1)),
/// expressions neutral, with a progress bar labelled \p label.
std::vector<Points> sample_heads(const BlendshapeRig& rig, int n, std::uint64_t seed,
                                 const std::string& label);

/// \brief The exact PCA of the rig's identity space with its triangles and 68 landmarks.
PcaModel direct_head_model(const BlendshapeRig& rig, double kept_variance = 1.0);

/// \brief "auto" -> "ict" when the data folder has ICT-FaceKit, else "builtin"; other names unchanged.
std::string resolve_head_model(const std::string& which, const std::string& data_flag);

}  // namespace toonface::cli
