#pragma once
/// \file arkit.h
/// \brief The 52 ARKit blendshapes (Apple ARFaceAnchor.BlendShapeLocation) in the order Live Link Face
/// writes them, and the mapping from ICT-FaceKit style names (eyeBlink_L) to ARKit names (eyeBlinkLeft).

#include <Eigen/Core>

#include <array>
#include <string>
#include <string_view>
#include <vector>

namespace toonface {

/// Number of ARKit blendshapes.
inline constexpr int kArkitCount = 52;

/// \brief One value per ARKit blendshape, indexed like arkit_names().
using ArkitWeights = std::array<double, kArkitCount>;

/// \brief The 52 ARKit names ("eyeBlinkLeft", ..., "tongueOut") in Live Link Face / Unreal
/// EARFaceBlendShape order (left eye, right eye, jaw, mouth, brows, cheeks, nose, tongue).
const std::array<std::string, kArkitCount>& arkit_names();

/// \brief The Live Link Face CSV column of ARKit shape \p index: the name with its first letter
/// capitalised ("EyeBlinkLeft"). \throw std::out_of_range unless 0 <= index < 52.
std::string live_link_column(int index);

/// \brief Index of an ARKit name ("jawOpen") in arkit_names(), or -1.
int arkit_index(std::string_view arkit_name);

/// \brief Index of an ARKit shape written in any common spelling, or -1: the ARKit name in any letter
/// case ("jawOpen", "JawOpen" as perfect sync writes it), with _L / _R for Left / Right
/// ("eyeBlink_L"), underscores or dashes anywhere, and a prefix up to the last '.' or ':'
/// ("Blendshape.eyeBlinkLeft", "blendShape1.jawOpen", "ARKit:mouthSmileLeft") ignored.
int arkit_index_any_spelling(std::string_view name);

/// \brief The ARKit name of an ICT-style expression name: "eyeBlink_L" -> "eyeBlinkLeft",
/// "browInnerUp_L" and "browInnerUp_R" -> "browInnerUp", "cheekPuff_L/R" -> "cheekPuff", "jawOpen" ->
/// "jawOpen". A name that already is an ARKit name maps to itself. Returns "" for names with no ARKit
/// counterpart (ICT's cheekRaiser_L/R, PupilDilate_L/R).
std::string arkit_from_ict(std::string_view name);

/// \brief Converts per-expression weights named ICT- or ARKit-style into the 52 ARKit values. Several
/// sources of one ARKit shape (browInnerUp_L and _R) are averaged; unmapped names are ignored; ARKit
/// shapes with no source are 0.
/// \pre weights.size() == names.size().
/// \throw std::invalid_argument if the sizes differ.
ArkitWeights to_arkit(const std::vector<std::string>& names, const Eigen::VectorXd& weights);

}  // namespace toonface
