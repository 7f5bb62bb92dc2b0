#include "tracking/weights_csv.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>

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

}  // namespace toonface
