#include "pose_fit.h"

#include <Eigen/Cholesky>
#include <Eigen/SVD>

#include <algorithm>

namespace toonface::detail {

Eigen::Matrix3d cross_matrix(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

Eigen::Matrix3d exp_so3(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle < 1e-12) return Eigen::Matrix3d::Identity() + cross_matrix(w);
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

Eigen::Matrix3d orthonormalize(const Eigen::Matrix3d& r) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d u = svd.matrixU();
  if ((u * svd.matrixV().transpose()).determinant() < 0) u.col(2) *= -1;
  return u * svd.matrixV().transpose();
}

HeadPose weak_perspective_pose(const PixelLandmarks& u, const RigLandmarks& x, const Camera& camera) {
  // Weak perspective: u - mean(u) ~ s * P * C * (x - mean(x)); solve the 2x3 affine map M = s P C in
  // least squares and take its nearest scaled orthonormal rows.
  const Eigen::RowVector3d xm = x.colwise().mean();
  const Eigen::RowVector2d um = u.colwise().mean();
  const Eigen::Matrix<double, 68, 3> xc = x.rowwise() - xm;
  const Eigen::Matrix<double, 68, 2> uc = u.rowwise() - um;
  const Eigen::Matrix3d xtx = xc.transpose() * xc;
  const Eigen::Matrix<double, 2, 3> m = (xtx.ldlt().solve(xc.transpose() * uc)).transpose();
  Eigen::JacobiSVD<Eigen::Matrix<double, 2, 3>> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const double s = 0.5 * (svd.singularValues()[0] + svd.singularValues()[1]);
  const Eigen::Matrix<double, 2, 3> rows = svd.matrixU() * svd.matrixV().leftCols<2>().transpose();
  Eigen::Matrix3d c;
  c.row(0) = rows.row(0);
  c.row(1) = rows.row(1);
  c.row(2) = rows.row(0).cross(rows.row(1));
  HeadPose pose;
  pose.rotation = kFlip * c;  // kFlip is its own inverse
  const double f = camera.focal;
  const double z = f / std::max(s, 1e-9);
  const Eigen::Vector3d q = c * xm.transpose();
  pose.translation = {(um[0] - camera.cx) * z / f - q.x(), (um[1] - camera.cy) * z / f - q.y(), z - q.z()};
  return pose;
}

void gauss_newton_pose_steps(const PixelLandmarks& u, const RigLandmarks& x,
                             const Eigen::Matrix<double, 68, 1>& w, const Camera& camera, HeadPose& pose,
                             int steps) {
  const double f = camera.focal;
  for (int step = 0; step < steps; ++step) {
    const Eigen::Matrix3d c = pose.camera_from_rig();
    Eigen::Matrix<double, 6, 6> jtj = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> jtr = Eigen::Matrix<double, 6, 1>::Zero();
    for (int j = 0; j < 68; ++j) {
      if (w[j] <= 0) continue;
      const Eigen::Vector3d q = c * x.row(j).transpose();
      const Eigen::Vector3d p = q + pose.translation;
      const double iz = 1.0 / p.z();
      const Eigen::Vector2d r(f * p.x() * iz + camera.cx - u(j, 0), f * p.y() * iz + camera.cy - u(j, 1));
      Eigen::Matrix<double, 2, 3> a;
      a << f * iz, 0, -f * p.x() * iz * iz, 0, f * iz, -f * p.y() * iz * iz;
      Eigen::Matrix<double, 2, 6> jac;
      jac.leftCols<3>() = -a * cross_matrix(q);
      jac.rightCols<3>() = a;
      jtj.noalias() += w[j] * jac.transpose() * jac;
      jtr.noalias() += w[j] * jac.transpose() * r;
    }
    jtj.diagonal() *= 1.0 + 1e-6;
    const Eigen::Matrix<double, 6, 1> delta = -jtj.ldlt().solve(jtr);
    if (!delta.allFinite()) return;
    // C <- exp([d]) C  <=>  R <- exp([F d]) R, since C = F R with the flip F a proper rotation.
    pose.rotation = exp_so3(kFlip * delta.head<3>()) * pose.rotation;
    pose.translation += delta.tail<3>();
    if (pose.translation.z() <= 1e-6) pose.translation.z() = 1e-6;
  }
  pose.rotation = orthonormalize(pose.rotation);
}

}  // namespace toonface::detail
