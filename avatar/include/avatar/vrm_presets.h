#pragma once
/// \file vrm_presets.h
/// \brief The 16 VRM 0 expression presets (Blink, A, Joy, ...) from the tracker's ARKit weights and,
/// where it is unambiguous, back: what the VMC sender sends and what drives a VRM avatar's presets.

#include <avatar/arkit.h>

#include <array>
#include <string>

namespace toonface {

/// Number of VRM 0 presets.
inline constexpr int kVrmPresetCount = 16;

/// \brief One value per VRM 0 preset, indexed like vrm_preset_names().
using VrmWeights = std::array<double, kVrmPresetCount>;

/// \brief The VRM 0 preset names as VMC and VRM 0 files spell them (case sensitive on receivers): Blink,
/// Blink_L, Blink_R, A, I, U, E, O, Joy, Angry, Sorrow, Fun, LookUp, LookDown, LookLeft, LookRight.
const std::array<std::string, kVrmPresetCount>& vrm_preset_names();

/// \brief The VRM 0 presets from ARKit weights (each in [0, 1]; inputs are clamped to [0, 1] first).
/// L and R are the person's own sides in both vocabularies.
/// - Blink = min(eyeBlinkLeft, eyeBlinkRight), Blink_L = eyeBlinkLeft - Blink, Blink_R likewise, so
///   that Blink + Blink_L = eyeBlinkLeft (receivers add the presets).
/// - LookUp, LookDown = the mean of the two eyes' eyeLookUp, eyeLookDown; LookLeft (towards the
///   person's own left) = mean(eyeLookOutLeft, eyeLookInRight); LookRight = mean(eyeLookInLeft,
///   eyeLookOutRight).
/// - Vowels, a heuristic: U = mouthPucker, O = mouthFunnel, wide = mean(mouthStretchLeft/Right),
///   E = min(jawOpen, wide), I = wide - E, A = max(0, jawOpen - E - O) (O's clip opens the jaw itself);
///   scaled down together when their sum exceeds 1 (one mouth, one vowel at a time).
/// - Emotions: smile = mean(mouthSmileLeft/Right), squint = mean(cheekSquintLeft/Right); Joy =
///   min(smile, squint) (a smile that reaches the eyes: VRM's Joy usually closes them), Fun = smile - Joy;
///   Angry = mean(browDownLeft/Right); Sorrow = mean(mouthFrownLeft/Right).
VrmWeights vrm_from_arkit(const ArkitWeights& arkit);

/// \brief Whether ARKit shape \p index is recovered from the VRM presets by arkit_from_vrm(): the
/// blinks and the eight eyeLook shapes. The vowels and emotions are not (many ARKit weights give one
/// preset).
bool vrm_determines(int index);

/// \brief The ARKit shapes the VRM presets determine (vrm_determines()), the inverse of
/// vrm_from_arkit() for them: eyeBlinkLeft = min(1, Blink + Blink_L) (likewise right), each eye's
/// eyeLook shapes = the Look preset of that direction (exact when both eyes look the same way). Other
/// shapes are 0. Inputs are clamped to [0, 1].
ArkitWeights arkit_from_vrm(const VrmWeights& vrm);

/// \brief The VRM 1.0 name of preset \p index of vrm_preset_names() ("Blink_L" -> "blinkLeft", "A" -> "aa",
/// "Joy" -> "happy", "Sorrow" -> "sad", "Fun" -> "relaxed", "LookUp" -> "lookUp").
const std::string& vrm1_preset_name(int index);

}  // namespace toonface
