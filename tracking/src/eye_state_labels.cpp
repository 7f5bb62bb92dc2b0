#include "tracking/eye_state_labels.h"

#include <charconv>
#include <fstream>
#include <stdexcept>

namespace toonface {

const char* eye_state_name(EyeState state) {
  switch (state) {
    case EyeState::closed:
      return "closed";
    case EyeState::narrow:
      return "narrow";
    case EyeState::open:
      return "open";
  }
  return "?";
}

EyeStateLabels read_eye_state_labels(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read eye labels '" + path + "'");
  auto fail = [&path](int line, const std::string& what) {
    throw std::runtime_error("eye labels '" + path + "' line " + std::to_string(line) + ": " + what);
  };
  EyeStateLabels labels;
  bool header = false;
  std::string text;
  for (int line = 1; std::getline(in, text); ++line) {
    if (!text.empty() && text.back() == '\r') text.pop_back();
    if (text.empty() || text[0] == '#') continue;
    if (labels.clip.empty()) {
      if (text.rfind("clip: ", 0) != 0 || text.size() <= 6) fail(line, "expected 'clip: PATH'");
      labels.clip = text.substr(6);
      continue;
    }
    if (!header) {
      if (text != "frame,state") fail(line, "expected the header 'frame,state'");
      header = true;
      continue;
    }
    const auto comma = text.find(',');
    if (comma == std::string::npos) fail(line, "expected 'FRAME,STATE'");
    int frame = -1;
    const char* first = text.data();
    const auto [end, error] = std::from_chars(first, first + comma, frame);
    if (error != std::errc() || end != first + comma || frame < 0) fail(line, "bad frame number");
    const std::string state = text.substr(comma + 1);
    EyeStateLabel label{frame, EyeState::open};
    if (state == "closed")
      label.state = EyeState::closed;
    else if (state == "narrow")
      label.state = EyeState::narrow;
    else if (state != "open")
      fail(line, "state '" + state + "' is not closed, narrow or open");
    if (!labels.frames.empty() && frame <= labels.frames.back().frame) fail(line, "frames must increase");
    labels.frames.push_back(label);
  }
  if (labels.clip.empty()) throw std::runtime_error("eye labels '" + path + "': no 'clip:' line");
  if (!header) throw std::runtime_error("eye labels '" + path + "': no 'frame,state' header");
  return labels;
}

}  // namespace toonface
