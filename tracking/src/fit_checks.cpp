#include "fit_checks.h"

namespace toonface {

bool plausible_face_shape(const Landmarks& shape) {
  if (!shape.allFinite()) return false;
  Eigen::Vector2f left = shape.row(36).transpose(), right = shape.row(45).transpose();
  float iod = (right - left).norm();
  if (iod < 2.f) return false;
  Eigen::Vector2f e = (right - left) / iod;  // along the eyes, towards the subject's left
  Eigen::Vector2f n(-e.y(), e.x());          // down the face
  Eigen::Vector2f eyes = 0.5f * (left + right);
  Eigen::Vector2f mouth = shape.middleRows(48, 20).colwise().mean().transpose();
  Eigen::Vector2f d = mouth - eyes;
  float down = d.dot(n) / iod, side = d.dot(e) / iod;
  if (down < 0.3f || down > 1.7f || std::abs(side) > 0.6f) return false;
  float nose = (shape.row(30).transpose() - eyes).dot(n) / iod;
  if (nose < -0.2f || nose > 1.3f) return false;  // pitched faces bring the nose tip up to the eyes
  float jaw = (shape.row(16) - shape.row(0)).norm() / iod;
  if (jaw < 0.9f || jaw > 2.6f) return false;
  if ((shape.row(8).transpose() - mouth).dot(n) <= 0.f) return false;
  return true;
}

}  // namespace toonface
