#pragma once
/// \file vmc_blendshapes.h
/// \brief The blendshape names toonface sends over VMC: the 52 ARKit shapes in VSeeFace's perfect-sync
/// spelling ("EyeBlinkLeft") and/or the 16 VRM 0 expression presets ("Blink", "A", "Joy", ...), with
/// the mapping from ARKit weights to the presets and, where it is unambiguous, back.

#include <avatar/arkit.h>
#include <avatar/vrm_presets.h>

#include <array>
#include <string>
#include <string_view>

namespace toonface {

/// \brief Which names VmcSender sends. arkit: the 52 perfect-sync names (models made for perfect sync);
/// vrm: the 16 VRM 0 presets (every VRM 0 model has them); both: all 68, for a model of unknown kind
/// (a perfect-sync model that also defines the presets then shows both, e.g. blinks twice as deep).
enum class VmcNames { arkit, vrm, both };

/// \brief "arkit", "vrm" or "both". \throw std::invalid_argument for any other text (naming it).
VmcNames parse_vmc_names(std::string_view text);
/// \brief The text parse_vmc_names() reads back.
std::string_view to_string(VmcNames names);

/// \brief The 52 ARKit names with the first letter upper case ("EyeBlinkLeft", "JawOpen"), VSeeFace's
/// perfect-sync blendshape clip names, indexed like arkit_names().
const std::array<std::string, kArkitCount>& perfect_sync_names();

}  // namespace toonface
