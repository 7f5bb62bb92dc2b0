#include "avatar/arkit.h"

#include <cctype>

#include <stdexcept>

namespace toonface {

const std::array<std::string, kArkitCount>& arkit_names() {
  // Live Link Face's CSV order (Unreal's EARFaceBlendShape).
  static const std::array<std::string, kArkitCount> names = {
      "eyeBlinkLeft",      "eyeLookDownLeft",    "eyeLookInLeft",
      "eyeLookOutLeft",    "eyeLookUpLeft",      "eyeSquintLeft",
      "eyeWideLeft",       "eyeBlinkRight",      "eyeLookDownRight",
      "eyeLookInRight",    "eyeLookOutRight",    "eyeLookUpRight",
      "eyeSquintRight",    "eyeWideRight",       "jawForward",
      "jawLeft",           "jawRight",           "jawOpen",
      "mouthClose",        "mouthFunnel",        "mouthPucker",
      "mouthLeft",         "mouthRight",         "mouthSmileLeft",
      "mouthSmileRight",   "mouthFrownLeft",     "mouthFrownRight",
      "mouthDimpleLeft",   "mouthDimpleRight",   "mouthStretchLeft",
      "mouthStretchRight", "mouthRollLower",     "mouthRollUpper",
      "mouthShrugLower",   "mouthShrugUpper",    "mouthPressLeft",
      "mouthPressRight",   "mouthLowerDownLeft", "mouthLowerDownRight",
      "mouthUpperUpLeft",  "mouthUpperUpRight",  "browDownLeft",
      "browDownRight",     "browInnerUp",        "browOuterUpLeft",
      "browOuterUpRight",  "cheekPuff",          "cheekSquintLeft",
      "cheekSquintRight",  "noseSneerLeft",      "noseSneerRight",
      "tongueOut"};
  return names;
}

std::string live_link_column(int index) {
  if (index < 0 || index >= kArkitCount)
    throw std::out_of_range("ARKit index " + std::to_string(index) + " is not in [0, 52)");
  std::string name = arkit_names()[static_cast<std::size_t>(index)];
  name[0] = static_cast<char>(name[0] - 'a' + 'A');
  return name;
}

int arkit_index(std::string_view arkit_name) {
  const auto& names = arkit_names();
  for (int i = 0; i < kArkitCount; ++i)
    if (names[static_cast<std::size_t>(i)] == arkit_name) return i;
  return -1;
}

int arkit_index_any_spelling(std::string_view name) {
  if (const size_t cut = name.find_last_of(".:"); cut != std::string_view::npos) name.remove_prefix(cut + 1);
  const auto folded = [](std::string_view s) {  // lower case, without _ and -, _L / _R as left / right
    std::string out;
    for (size_t i = 0; i < s.size(); ++i) {
      const char c = static_cast<char>(std::tolower(static_cast<unsigned char>(s[i])));
      const bool last_side = i + 2 == s.size() && (c == '_' || c == '-');
      if (last_side) {
        const char side = static_cast<char>(std::tolower(static_cast<unsigned char>(s[i + 1])));
        if (side == 'l' || side == 'r') {
          out += side == 'l' ? "left" : "right";
          break;
        }
      }
      if (c != '_' && c != '-') out += c;
    }
    return out;
  };
  const std::string key = folded(name);
  if (key.empty()) return -1;
  const auto& names = arkit_names();
  for (int i = 0; i < kArkitCount; ++i)
    if (folded(names[static_cast<std::size_t>(i)]) == key) return i;
  return -1;
}

std::string arkit_from_ict(std::string_view name) {
  if (arkit_index(name) >= 0) return std::string(name);
  std::string base(name);
  std::string side;
  if (name.size() > 2 && (name.ends_with("_L") || name.ends_with("_R"))) {
    base = std::string(name.substr(0, name.size() - 2));
    side = name.back() == 'L' ? "Left" : "Right";
  }
  // ARKit has one symmetric shape where ICT splits left and right.
  if (base == "browInnerUp" || base == "cheekPuff") return base;
  const std::string candidate = base + side;
  return arkit_index(candidate) >= 0 ? candidate : std::string();
}

ArkitWeights to_arkit(const std::vector<std::string>& names, const Eigen::VectorXd& weights) {
  if (static_cast<Eigen::Index>(names.size()) != weights.size())
    throw std::invalid_argument("to_arkit: " + std::to_string(names.size()) + " names but " +
                                std::to_string(weights.size()) + " weights");
  ArkitWeights sum{};
  std::array<int, kArkitCount> count{};
  for (std::size_t i = 0; i < names.size(); ++i) {
    const int k = arkit_index(arkit_from_ict(names[i]));
    if (k < 0) continue;
    sum[static_cast<std::size_t>(k)] += weights[static_cast<Eigen::Index>(i)];
    ++count[static_cast<std::size_t>(k)];
  }
  for (int k = 0; k < kArkitCount; ++k)
    if (count[static_cast<std::size_t>(k)] > 1)
      sum[static_cast<std::size_t>(k)] /= count[static_cast<std::size_t>(k)];
  return sum;
}

}  // namespace toonface
