#include "tracking/landmarks.h"

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace toonface {

const std::array<int, kNumLandmarks>& mirror_index() {
  static const std::array<int, kNumLandmarks> index = [] {
    std::array<int, kNumLandmarks> m{};
    for (int k = 0; k < kNumLandmarks; ++k) m[k] = k;
    auto pair = [&m](int a, int b) {
      m[a] = b;
      m[b] = a;
    };
    for (int k = 0; k <= 7; ++k) pair(k, 16 - k);      // jaw
    for (int k = 0; k < 5; ++k) pair(17 + k, 26 - k);  // brows
    pair(31, 35);                                      // nostrils
    pair(32, 34);
    pair(36, 45);  // eyes: outer corner, upper lid, inner corner, lower lid
    pair(37, 44);
    pair(38, 43);
    pair(39, 42);
    pair(40, 47);
    pair(41, 46);
    pair(48, 54);  // outer lips
    pair(49, 53);
    pair(50, 52);
    pair(55, 59);
    pair(56, 58);
    pair(60, 64);  // inner lips
    pair(61, 63);
    pair(65, 67);
    return m;
  }();
  return index;
}

Landmarks read_pts(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read landmarks file '" + path + "'");
  std::string line;
  int declared = -1;
  bool open = false;
  std::vector<std::array<float, 2>> points;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    if (!open) {
      if (line.rfind("version", 0) == 0) continue;
      if (line.rfind("n_points", 0) == 0) {
        auto colon = line.find(':');
        if (colon == std::string::npos || !(std::istringstream(line.substr(colon + 1)) >> declared))
          throw std::runtime_error("'" + path + "': malformed n_points line");
        continue;
      }
      if (line.find('{') != std::string::npos) {
        open = true;
        continue;
      }
      throw std::runtime_error("'" + path + "' line " + std::to_string(line_no) + ": not a .pts header");
    }
    if (line.find('}') != std::string::npos) {
      open = false;
      break;
    }
    std::istringstream ss(line);
    float x, y;
    if (!(ss >> x >> y) || !std::isfinite(x) || !std::isfinite(y))
      throw std::runtime_error("'" + path + "' line " + std::to_string(line_no) + ": expected 'x y'");
    points.push_back({x, y});
  }
  if (open || points.empty()) throw std::runtime_error("'" + path + "': missing '{ ... }' point block");
  if (declared >= 0 && declared != static_cast<int>(points.size()))
    throw std::runtime_error("'" + path + "': n_points says " + std::to_string(declared) + " but " +
                             std::to_string(points.size()) + " points follow");
  if (static_cast<int>(points.size()) != kNumLandmarks)
    throw std::runtime_error("'" + path + "' has " + std::to_string(points.size()) +
                             " points, expected 68 (iBUG layout)");
  Landmarks lm;
  for (int k = 0; k < kNumLandmarks; ++k) lm.row(k) << points[k][0], points[k][1];
  return lm;
}

void write_pts(const std::string& path, const Landmarks& landmarks) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write landmarks file '" + path + "'");
  out << "version: 1\nn_points: 68\n{\n";
  for (int k = 0; k < kNumLandmarks; ++k) out << landmarks(k, 0) << " " << landmarks(k, 1) << "\n";
  out << "}\n";
  if (!out) throw std::runtime_error("failed writing landmarks file '" + path + "'");
}

float interocular_distance(const Landmarks& landmarks) {
  return (landmarks.row(36) - landmarks.row(45)).norm();
}

float nme(const Landmarks& estimate, const Landmarks& truth) {
  float iod = interocular_distance(truth);
  return (estimate - truth).rowwise().norm().mean() / iod;
}

Landmarks mirror_landmarks(const Landmarks& landmarks, int image_width) {
  const auto& m = mirror_index();
  Landmarks out;
  for (int k = 0; k < kNumLandmarks; ++k) {
    out(m[k], 0) = static_cast<float>(image_width - 1) - landmarks(k, 0);
    out(m[k], 1) = landmarks(k, 1);
  }
  return out;
}

cv::Rect2f landmark_box(const Landmarks& landmarks) {
  Eigen::Vector2f lo = landmarks.colwise().minCoeff(), hi = landmarks.colwise().maxCoeff();
  return {lo.x(), lo.y(), hi.x() - lo.x(), hi.y() - lo.y()};
}

cv::Rect2f detector_like_box(const Landmarks& landmarks) {
  cv::Rect2f b = landmark_box(landmarks);
  float s = std::sqrt(std::max(b.width * b.height, 0.f));
  float side = 1.02f * s;
  float cx = b.x + 0.5f * b.width, cy = b.y + 0.5f * b.height - 0.1f * s;
  return {cx - 0.5f * side, cy - 0.5f * side, side, side};
}

float box_iou(const cv::Rect2f& a, const cv::Rect2f& b) {
  float inter = (a & b).area();
  float uni = a.area() + b.area() - inter;
  return uni > 0 ? inter / uni : 0.f;
}

bool all_finite(const Landmarks& landmarks) { return landmarks.allFinite(); }

}  // namespace toonface
