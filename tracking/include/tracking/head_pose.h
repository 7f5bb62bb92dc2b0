#pragma once
/// \file head_pose.h
/// \brief The pinhole camera and the rigid head pose the weights solver estimates, and the yaw/pitch/roll
/// convention of its output.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace toonface {

/// \brief 68 landmarks in pixels, iBUG order, row k = (x, y) of point k. A tracker's float Landmarks
/// (tracking/landmarks.h) converts with `.cast<double>()`.
using PixelLandmarks = Eigen::Matrix<double, 68, 2, Eigen::RowMajor>;

/// \brief 68 landmark positions in a rig's frame, row k = point k.
using RigLandmarks = Eigen::Matrix<double, 68, 3, Eigen::RowMajor>;

/// \brief A pinhole camera in pixels (no distortion): x right, y down, z forward (OpenCV convention).
struct Camera {
  double focal = 640.0;  ///< focal length in pixels
  double cx = 320.0;     ///< principal point
  double cy = 240.0;
  /// \brief The default webcam: focal length = image width (about 53 degrees horizontal field of view),
  /// principal point at the image centre.
  static Camera webcam(int width, int height) {
    return Camera{static_cast<double>(width), 0.5 * width, 0.5 * height};
  }
};

/// \brief A rigid head pose. A rig point X (rig frame: Y up, +Z out of the face towards the camera) lands
/// at camera point camera_from_rig() * X + translation.
///
/// `rotation` is the head's own rotation in the rig frame (identity = facing the camera upright), so
/// yaw/pitch/roll read directly from it; translation is in rig units (ICT: centimetres), camera frame.
struct HeadPose {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d(0, 0, 50);

  /// The full rotation from rig to camera coordinates: the head rotation followed by the fixed flip
  /// (Y up -> y down, +Z towards camera -> z towards scene).
  Eigen::Matrix3d camera_from_rig() const { return Eigen::Vector3d(1, -1, -1).asDiagonal() * rotation; }
};

/// \brief The head rotation R = Ry(yaw) * Rx(pitch) * Rz(roll), angles in radians about the rig axes.
/// Positive yaw turns the face to the subject's left (image right), positive pitch tips the face down,
/// positive roll rotates +X (the subject's left) towards +Y (up), i.e. tilts the head onto the right
/// shoulder.
inline Eigen::Matrix3d head_rotation(double yaw, double pitch, double roll) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()))
      .toRotationMatrix();
}

/// \brief (yaw, pitch, roll) in radians of a rotation, the inverse of head_rotation() for |pitch| < 90°.
inline Eigen::Vector3d yaw_pitch_roll(const Eigen::Matrix3d& r) {
  const double pitch = std::asin(std::clamp(-r(1, 2), -1.0, 1.0));
  return {std::atan2(r(0, 2), r(2, 2)), pitch, std::atan2(r(1, 0), r(1, 1))};
}

/// \brief The angle in degrees of the rotation taking \p a to \p b (0 when equal).
inline double rotation_difference_deg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const double c = std::clamp(0.5 * ((a.transpose() * b).trace() - 1.0), -1.0, 1.0);
  return std::acos(c) * 180.0 / 3.14159265358979323846;
}

/// \brief The pixel position of rig point \p x seen by \p camera under \p pose.
/// \pre the point is in front of the camera (camera z > 0).
inline Eigen::Vector2d project(const Camera& camera, const HeadPose& pose, const Eigen::Vector3d& x) {
  const Eigen::Vector3d p = pose.camera_from_rig() * x + pose.translation;
  return {camera.focal * p.x() / p.z() + camera.cx, camera.focal * p.y() / p.z() + camera.cy};
}

}  // namespace toonface
