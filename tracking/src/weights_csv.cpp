#include "tracking/weights_csv.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <optional>
#include <stdexcept>
#include <string_view>

namespace toonface {

std::string live_link_timecode(long frame_index, double fps) {
  const double seconds = static_cast<double>(frame_index) / fps;
  const long whole = static_cast<long>(std::floor(seconds));
  const double frames_in_second = (seconds - static_cast<double>(whole)) * fps;
  long frame = static_cast<long>(std::floor(frames_in_second + 1e-9));
  long sub = std::lround((frames_in_second - static_cast<double>(frame)) * 1000.0);
  if (sub >= 1000) {
    sub = 0;
    ++frame;
  }
  char buf[64];
  std::snprintf(buf, sizeof buf, "%02ld:%02ld:%02ld:%02ld.%03ld", whole / 3600, (whole / 60) % 60, whole % 60,
                frame, sub);
  return buf;
}

LiveLinkCsvWriter::LiveLinkCsvWriter(const std::string& path, double fps, bool eye_rotations)
    : path_(path), fps_(fps), eye_rotations_(eye_rotations) {
  if (!(fps > 0)) throw std::invalid_argument("CSV writer: fps must be positive, got " + std::to_string(fps));
  file_ = std::fopen(path.c_str(), "w");
  if (!file_) throw std::runtime_error("cannot write CSV '" + path + "': " + std::strerror(errno));
  std::string header = "Timecode,BlendShapeCount";
  for (int k = 0; k < kArkitCount; ++k) {
    header += ',';
    header += live_link_column(k);
  }
  header += ",HeadYaw,HeadPitch,HeadRoll";
  if (eye_rotations_) header += ",LeftEyeYaw,LeftEyePitch,LeftEyeRoll,RightEyeYaw,RightEyePitch,RightEyeRoll";
  header += "\n";
  if (std::fputs(header.c_str(), file_) < 0 || std::fflush(file_) != 0) {
    const std::string why = std::strerror(errno);
    std::fclose(file_);
    file_ = nullptr;
    throw std::runtime_error("cannot write CSV '" + path + "': " + why);
  }
}

LiveLinkCsvWriter::~LiveLinkCsvWriter() {
  if (file_) std::fclose(file_);
}

void LiveLinkCsvWriter::write(long frame_index, const ArkitWeights& weights, double yaw, double pitch,
                              double roll) {
  auto finite = [](double v) { return std::isfinite(v) ? v : 0.0; };
  std::string row = live_link_timecode(frame_index, fps_) + "," + std::to_string(value_columns());
  char buf[32];
  for (double w : weights) {
    std::snprintf(buf, sizeof buf, ",%.6f", std::clamp(finite(w), 0.0, 1.0));
    row += buf;
  }
  for (double a : {yaw, pitch, roll}) {
    std::snprintf(buf, sizeof buf, ",%.6f", finite(a));
    row += buf;
  }
  if (eye_rotations_) row += ",0,0,0,0,0,0";
  row += "\n";
  if (std::fputs(row.c_str(), file_) < 0 || std::fflush(file_) != 0)
    throw std::runtime_error("cannot write CSV '" + path_ + "': " + std::strerror(errno));
}

namespace {

std::string lowercase(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> fields;
  size_t begin = 0;
  for (;;) {
    const size_t comma = line.find(',', begin);
    std::string_view f =
        line.substr(begin, comma == std::string_view::npos ? std::string_view::npos : comma - begin);
    while (!f.empty() && (f.front() == ' ' || f.front() == '\t')) f.remove_prefix(1);
    while (!f.empty() && (f.back() == ' ' || f.back() == '\t')) f.remove_suffix(1);
    fields.push_back(f);
    if (comma == std::string_view::npos) return fields;
    begin = comma + 1;
  }
}

/// A finite number filling the whole field, or nothing.
std::optional<double> parse_number(std::string_view field) {
  if (field.empty() || field.size() > 64) return std::nullopt;
  const std::string text(field);
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size() || errno == ERANGE || !std::isfinite(v)) return std::nullopt;
  return v;
}

/// The frame field FF of "HH:MM:SS:FF[.mmm]", or -1.
long timecode_frame(std::string_view timecode) {
  const size_t colon = timecode.rfind(':');
  if (colon == std::string_view::npos || colon + 1 >= timecode.size()) return -1;
  long frame = 0;
  size_t i = colon + 1;
  for (; i < timecode.size() && std::isdigit(static_cast<unsigned char>(timecode[i])) && i < colon + 6; ++i)
    frame = frame * 10 + (timecode[i] - '0');
  return i > colon + 1 ? frame : -1;
}

}  // namespace

LiveLinkTake read_live_link_csv(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read weights CSV '" + path + "': " + std::strerror(errno));
  auto fail = [&](long line, const std::string& why) {
    throw std::runtime_error("weights CSV '" + path + "'" +
                             (line > 0 ? " line " + std::to_string(line) : "") + ": " + why);
  };
  std::string line;
  long line_number = 0;
  auto next_line = [&]() {
    if (!std::getline(in, line)) return false;
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return true;
  };
  if (!next_line()) fail(0, "empty file");
  if (line_number == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);  // a UTF-8 byte-order mark

  // Header: which column holds what. -1: ignored.
  constexpr int kTimecode = -2, kIgnored = -1, kHeadYaw = kArkitCount, kHeadPitch = kArkitCount + 1,
                kHeadRoll = kArkitCount + 2;
  // Copied: the header's fields are named in the rows' error messages, after `line` was reused.
  const std::vector<std::string_view> header_fields = split_fields(line);
  const std::vector<std::string> header(header_fields.begin(), header_fields.end());
  std::vector<int> role(header.size(), kIgnored);
  std::vector<bool> seen(kArkitCount + 3, false);
  bool timecode_seen = false;
  LiveLinkTake take;
  for (size_t c = 0; c < header.size(); ++c) {
    const std::string name = lowercase(header[c]);
    int r = kIgnored;
    if (name == "timecode") {
      if (timecode_seen) fail(1, "column 'Timecode' appears twice");
      timecode_seen = true;
      role[c] = kTimecode;
      continue;
    }
    if (name == "headyaw") r = kHeadYaw;
    if (name == "headpitch") r = kHeadPitch;
    if (name == "headroll") r = kHeadRoll;
    for (int k = 0; k < kArkitCount && r == kIgnored; ++k)
      if (name == lowercase(arkit_names()[static_cast<size_t>(k)])) r = k;
    if (r == kIgnored) continue;
    if (seen[static_cast<size_t>(r)]) fail(1, "column '" + std::string(header[c]) + "' appears twice");
    seen[static_cast<size_t>(r)] = true;
    role[c] = r;
  }
  if (!timecode_seen) fail(1, "no Timecode column: not a Live Link Face CSV");
  take.arkit_columns = static_cast<int>(std::count(seen.begin(), seen.begin() + kArkitCount, true));
  if (take.arkit_columns == 0) fail(1, "no ARKit blendshape column (EyeBlinkLeft, JawOpen, ...)");
  take.has_head = seen[kHeadYaw] && seen[kHeadPitch] && seen[kHeadRoll];

  long max_frame = -1;
  std::string first_second;
  bool crossed_a_second = false;
  while (next_line()) {
    if (line.find_first_not_of(" \t") == std::string::npos) continue;  // blank lines (a final newline)
    const std::vector<std::string_view> fields = split_fields(line);
    if (fields.size() != header.size())
      fail(line_number,
           std::to_string(fields.size()) + " fields, the header has " + std::to_string(header.size()));
    ArkitWeights w{};
    Eigen::Vector3d head = Eigen::Vector3d::Zero();
    for (size_t c = 0; c < fields.size(); ++c) {
      const int r = role[c];
      if (r == kIgnored) continue;
      if (r == kTimecode) {
        take.timecodes.emplace_back(fields[c]);
        const std::string_view tc = fields[c];
        const size_t colon = tc.rfind(':');
        const std::string second(tc.substr(0, colon == std::string_view::npos ? tc.size() : colon));
        if (take.timecodes.size() == 1) first_second = second;
        if (second != first_second) crossed_a_second = true;
        max_frame = std::max(max_frame, timecode_frame(tc));
        continue;
      }
      const std::optional<double> v = parse_number(fields[c]);
      if (!v)
        fail(line_number, "'" + std::string(header[c]) + "' is not a finite number: '" +
                              std::string(fields[c].substr(0, 32)) + "'");
      if (r < kArkitCount) {
        w[static_cast<size_t>(r)] = std::clamp(*v, 0.0, 1.0);
      } else {
        head[r - kArkitCount] = *v;
      }
    }
    take.weights.push_back(w);
    take.head.push_back(head);
  }
  if (in.bad()) fail(0, "read error");
  if (take.weights.empty()) fail(0, "no frames after the header");
  if (crossed_a_second && max_frame >= 0 && max_frame < 1000) take.fps = static_cast<double>(max_frame + 1);
  return take;
}

}  // namespace toonface
