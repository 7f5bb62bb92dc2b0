#pragma once
// Private to tracking/: the head-pose fit shared by the weights solver and the PCA face fit (rotation
// helpers, a weak-perspective start, perspective Gauss-Newton pose steps on fixed 3D landmarks).
#include "tracking/head_pose.h"

#include <Eigen/Geometry>

namespace toonface::detail {

/// [v]x, the matrix of the cross product with v.
Eigen::Matrix3d cross_matrix(const Eigen::Vector3d& v);
/// exp([w]x) by Rodrigues.
Eigen::Matrix3d exp_so3(const Eigen::Vector3d& w);
/// The nearest rotation (re-orthonormalise after many small updates).
Eigen::Matrix3d orthonormalize(const Eigen::Matrix3d& r);
/// Camera from rig is kFlip * rotation (the camera looks along +z with y down); kFlip is its own inverse.
inline const Eigen::Matrix3d kFlip = Eigen::Vector3d(1, -1, -1).asDiagonal();

/// The weak-perspective pose that best maps \p x onto \p u (u - mean(u) ~ s P C (x - mean(x)), nearest
/// scaled orthonormal rows), placed at the depth its scale implies.
HeadPose weak_perspective_pose(const PixelLandmarks& u, const RigLandmarks& x, const Camera& camera);

/// \p steps perspective Gauss-Newton steps on the pose alone, points weighted by \p w (0 = unused).
void gauss_newton_pose_steps(const PixelLandmarks& u, const RigLandmarks& x,
                             const Eigen::Matrix<double, 68, 1>& w, const Camera& camera, HeadPose& pose,
                             int steps);

}  // namespace toonface::detail
