#include "outputs/vmc_blendshapes.h"

#include <algorithm>
#include <stdexcept>

namespace toonface {

VmcNames parse_vmc_names(std::string_view text) {
  if (text == "arkit") return VmcNames::arkit;
  if (text == "vrm") return VmcNames::vrm;
  if (text == "both") return VmcNames::both;
  throw std::invalid_argument("VMC names '" + std::string(text) + "' is not one of arkit, vrm, both");
}

std::string_view to_string(VmcNames names) {
  switch (names) {
    case VmcNames::arkit:
      return "arkit";
    case VmcNames::vrm:
      return "vrm";
    case VmcNames::both:
      return "both";
  }
  return "arkit";
}

const std::array<std::string, kArkitCount>& perfect_sync_names() {
  static const std::array<std::string, kArkitCount> names = [] {
    std::array<std::string, kArkitCount> n;
    for (int i = 0; i < kArkitCount; ++i) n[static_cast<std::size_t>(i)] = live_link_column(i);
    return n;
  }();
  return names;
}

}  // namespace toonface
