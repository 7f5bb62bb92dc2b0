#include <avatar/vrm_presets.h>

#include <algorithm>
#include <stdexcept>

namespace toonface {

namespace {

enum Vrm {
  kBlink,
  kBlinkL,
  kBlinkR,
  kA,
  kI,
  kU,
  kE,
  kO,
  kJoy,
  kAngry,
  kSorrow,
  kFun,
  kUp,
  kDown,
  kLeft,
  kRight
};

// The ARKit indices the mapping reads, looked up by name once (not hard-coded positions).
struct Shapes {
  int blink_l, blink_r, up_l, up_r, down_l, down_r, in_l, in_r, out_l, out_r;
  int jaw_open, funnel, pucker, stretch_l, stretch_r, smile_l, smile_r, squint_l, squint_r;
  int brow_down_l, brow_down_r, frown_l, frown_r;
};

int must(std::string_view name) {
  const int i = arkit_index(name);
  if (i < 0) throw std::logic_error("vrm presets: no ARKit shape " + std::string(name));
  return i;
}

const Shapes& shapes() {
  static const Shapes s{
      must("eyeBlinkLeft"),    must("eyeBlinkRight"),    must("eyeLookUpLeft"),     must("eyeLookUpRight"),
      must("eyeLookDownLeft"), must("eyeLookDownRight"), must("eyeLookInLeft"),     must("eyeLookInRight"),
      must("eyeLookOutLeft"),  must("eyeLookOutRight"),  must("jawOpen"),           must("mouthFunnel"),
      must("mouthPucker"),     must("mouthStretchLeft"), must("mouthStretchRight"), must("mouthSmileLeft"),
      must("mouthSmileRight"), must("cheekSquintLeft"),  must("cheekSquintRight"),  must("browDownLeft"),
      must("browDownRight"),   must("mouthFrownLeft"),   must("mouthFrownRight")};
  return s;
}

double unit(double v) { return v >= 0.0 ? std::min(v, 1.0) : 0.0; }  // NaN -> 0

}  // namespace

const std::array<std::string, kVrmPresetCount>& vrm_preset_names() {
  static const std::array<std::string, kVrmPresetCount> names = {
      "Blink", "Blink_L", "Blink_R", "A",   "I",      "U",        "E",        "O",
      "Joy",   "Angry",   "Sorrow",  "Fun", "LookUp", "LookDown", "LookLeft", "LookRight"};
  return names;
}

VrmWeights vrm_from_arkit(const ArkitWeights& arkit) {
  const Shapes& s = shapes();
  auto w = [&](int i) { return unit(arkit[static_cast<std::size_t>(i)]); };
  auto mean = [&](int a, int b) { return 0.5 * (w(a) + w(b)); };
  VrmWeights v{};
  v[kBlink] = std::min(w(s.blink_l), w(s.blink_r));
  v[kBlinkL] = w(s.blink_l) - v[kBlink];
  v[kBlinkR] = w(s.blink_r) - v[kBlink];
  v[kUp] = mean(s.up_l, s.up_r);
  v[kDown] = mean(s.down_l, s.down_r);
  v[kLeft] = mean(s.out_l, s.in_r);
  v[kRight] = mean(s.in_l, s.out_r);

  const double wide = mean(s.stretch_l, s.stretch_r);
  v[kU] = w(s.pucker);
  v[kO] = w(s.funnel);
  v[kE] = std::min(w(s.jaw_open), wide);
  v[kI] = wide - v[kE];
  v[kA] = std::max(0.0, w(s.jaw_open) - v[kE] - v[kO]);
  const double vowels = v[kA] + v[kI] + v[kU] + v[kE] + v[kO];
  if (vowels > 1.0)
    for (int k : {kA, kI, kU, kE, kO}) v[static_cast<std::size_t>(k)] /= vowels;

  const double smile = mean(s.smile_l, s.smile_r);
  v[kJoy] = std::min(smile, mean(s.squint_l, s.squint_r));
  v[kFun] = smile - v[kJoy];
  v[kAngry] = mean(s.brow_down_l, s.brow_down_r);
  v[kSorrow] = mean(s.frown_l, s.frown_r);
  for (double& x : v) x = unit(x);
  return v;
}

bool vrm_determines(int index) {
  const Shapes& s = shapes();
  for (int i : {s.blink_l, s.blink_r, s.up_l, s.up_r, s.down_l, s.down_r, s.in_l, s.in_r, s.out_l, s.out_r})
    if (i == index) return true;
  return false;
}

ArkitWeights arkit_from_vrm(const VrmWeights& vrm) {
  const Shapes& s = shapes();
  auto v = [&](int k) { return unit(vrm[static_cast<std::size_t>(k)]); };
  ArkitWeights a{};
  auto set = [&](int i, double x) { a[static_cast<std::size_t>(i)] = unit(x); };
  set(s.blink_l, v(kBlink) + v(kBlinkL));
  set(s.blink_r, v(kBlink) + v(kBlinkR));
  set(s.up_l, v(kUp));
  set(s.up_r, v(kUp));
  set(s.down_l, v(kDown));
  set(s.down_r, v(kDown));
  set(s.out_l, v(kLeft));
  set(s.in_r, v(kLeft));
  set(s.in_l, v(kRight));
  set(s.out_r, v(kRight));
  return a;
}

const std::string& vrm1_preset_name(int index) {
  static const std::array<std::string, kVrmPresetCount> names = {
      "blink", "blinkLeft", "blinkRight", "aa",      "ih",     "ou",       "ee",       "oh",
      "happy", "angry",     "sad",        "relaxed", "lookUp", "lookDown", "lookLeft", "lookRight"};
  return names.at(static_cast<std::size_t>(index));
}

}  // namespace toonface
