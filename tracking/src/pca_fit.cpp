// Fitting a PCA head model to 68 photo landmarks (paper Eq. 10): a closed-form weak-perspective pose
// start, then rounds of perspective Gauss-Newton pose steps and regularized least-squares steps for
// the coefficients (the eigenvalue prior keeps the 68-point problem well posed).
#include "tracking/pca_fit.h"

#include "pose_fit.h"

#include <Eigen/Cholesky>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace toonface {

namespace {

constexpr int kN = 68;
using Weights68 = Eigen::Matrix<double, kN, 1>;

using detail::cross_matrix;
using detail::exp_so3;
using detail::kFlip;
using detail::orthonormalize;

}  // namespace

PcaFitter::PcaFitter(const PcaModel& model, PcaFitOptions options) : options_(options) {
  if (model.landmarks.size() != kN)
    throw std::invalid_argument("PCA model has " + std::to_string(model.landmarks.size()) +
                                " landmark vertices; fitting needs the 68 iBUG points");
  if (model.mode_count() == 0) throw std::invalid_argument("PCA model has no modes to fit");
  if (options_.modes < 0) throw std::invalid_argument("modes must be >= 0");
  if (!(options_.sigma_px > 0)) throw std::invalid_argument("sigma_px must be > 0");
  const int k = options_.modes == 0 ? model.mode_count() : std::min(options_.modes, model.mode_count());
  options_.modes = k;
  scale_ = model.variances.head(k).cwiseMax(0.0).cwiseSqrt();
  bx_.resize(kN, k);
  by_.resize(kN, k);
  bz_.resize(kN, k);
  for (int j = 0; j < kN; ++j) {
    const int v = model.landmarks[j];
    if (v < 0 || v >= model.vertex_count())
      throw std::invalid_argument("PCA landmark " + std::to_string(j) + " out of range");
    mean_.row(j) = model.mean.segment<3>(3 * v).transpose();
    bx_.row(j) = model.modes.row(3 * v).head(k).cwiseProduct(scale_.transpose());
    by_.row(j) = model.modes.row(3 * v + 1).head(k).cwiseProduct(scale_.transpose());
    bz_.row(j) = model.modes.row(3 * v + 2).head(k).cwiseProduct(scale_.transpose());
  }
}

RigLandmarks PcaFitter::landmarks_3d(const Eigen::VectorXd& c) const {
  if (c.size() != mode_count())
    throw std::invalid_argument("expected " + std::to_string(mode_count()) + " coefficients, got " +
                                std::to_string(c.size()));
  const Eigen::VectorXd a = c.cwiseQuotient(scale_.cwiseMax(1e-300));
  RigLandmarks x = mean_;
  x.col(0) += bx_ * a;
  x.col(1) += by_ * a;
  x.col(2) += bz_ * a;
  return x;
}

PixelLandmarks PcaFitter::project(const PcaFit& fit) const {
  const RigLandmarks x = landmarks_3d(fit.coefficients);
  PixelLandmarks u;
  for (int j = 0; j < kN; ++j)
    u.row(j) = toonface::project(options_.camera, fit.pose, x.row(j).transpose()).transpose();
  return u;
}

Weights68 PcaFitter::landmark_weights(const HeadPose& pose) const {
  Weights68 w = Weights68::Ones();
  w.head(17).setConstant(options_.jaw_weight);
  const double yaw_deg = yaw_pitch_roll(pose.rotation)[0] * 180.0 / 3.14159265358979323846;
  const double span = std::max(options_.jaw_fade_end_deg - options_.jaw_fade_start_deg, 1e-6);
  const double fade = std::clamp(1.0 - (std::abs(yaw_deg) - options_.jaw_fade_start_deg) / span, 0.0, 1.0);
  // Positive yaw turns the subject's left side (points 9-16) away from the camera.
  if (fade < 1.0) w.segment(yaw_deg > 0 ? 9 : 0, 8) *= fade;
  return w;
}

HeadPose PcaFitter::initial_pose(const PixelLandmarks& u, const RigLandmarks& x) const {
  return detail::weak_perspective_pose(u, x, options_.camera);
}

void PcaFitter::pose_steps(const PixelLandmarks& u, const RigLandmarks& x, const Weights68& w,
                           HeadPose& pose) const {
  detail::gauss_newton_pose_steps(u, x, w, options_.camera, pose, options_.pose_steps);
}

PcaFit PcaFitter::fit(const PixelLandmarks& u) const {
  for (int j = 0; j < kN; ++j)
    if (!std::isfinite(u(j, 0)) || !std::isfinite(u(j, 1)))
      throw std::invalid_argument("landmark " + std::to_string(j) + " is not finite (NaN or inf)");
  const int k = mode_count();
  const Camera& cam = options_.camera;
  const double inv_var = 1.0 / (options_.sigma_px * options_.sigma_px);
  Eigen::VectorXd a = Eigen::VectorXd::Zero(k);  // N(0, 1) coefficients
  auto shape = [&](const Eigen::VectorXd& n) {
    RigLandmarks x = mean_;
    x.col(0) += bx_ * n;
    x.col(1) += by_ * n;
    x.col(2) += bz_ * n;
    return x;
  };
  RigLandmarks x = mean_;
  PcaFit result;
  result.pose = initial_pose(u, x);
  Eigen::MatrixXd jtj(k, k);
  Eigen::VectorXd jtr(k);
  Eigen::Matrix<double, 2, Eigen::Dynamic> jac(2, k);
  for (int round = 0; round < options_.rounds; ++round) {
    Weights68 w = landmark_weights(result.pose);
    pose_steps(u, x, w, result.pose);
    w = landmark_weights(result.pose);
    // Coefficients for the fixed pose: min sum w |proj(C x(a) + t) - u|^2 / sigma^2 + |a|^2, the
    // projection linearized at the current a (Gauss-Newton; the problem is nearly linear).
    const Eigen::Matrix3d c = result.pose.camera_from_rig();
    for (int step = 0; step < options_.coefficient_steps; ++step) {
      jtj.setIdentity();
      jtr = a;
      for (int j = 0; j < kN; ++j) {
        if (w[j] <= 0) continue;
        const Eigen::Vector3d p = c * x.row(j).transpose() + result.pose.translation;
        const double iz = 1.0 / p.z();
        const Eigen::Vector2d r(cam.focal * p.x() * iz + cam.cx - u(j, 0),
                                cam.focal * p.y() * iz + cam.cy - u(j, 1));
        Eigen::Matrix<double, 2, 3> d;  // d(pixel)/d(rig point)
        d << cam.focal * iz, 0, -cam.focal * p.x() * iz * iz, 0, cam.focal * iz, -cam.focal * p.y() * iz * iz;
        d = d * c;
        jac = d.col(0) * bx_.row(j) + d.col(1) * by_.row(j) + d.col(2) * bz_.row(j);
        jtj.noalias() += (w[j] * inv_var) * jac.transpose() * jac;
        jtr.noalias() += (w[j] * inv_var) * jac.transpose() * r;
      }
      const Eigen::VectorXd delta = -jtj.llt().solve(jtr);
      if (!delta.allFinite()) break;
      a += delta;
      x = shape(a);
    }
  }
  // Joint Levenberg-Marquardt steps on pose and coefficients (same objective): alternation alone
  // converges slowly where head size and distance (or jaw shape and pitch) trade off.
  auto cost = [&](const HeadPose& pose, const Eigen::VectorXd& n, const RigLandmarks& pts) {
    const Weights68 w = landmark_weights(pose);
    double sum = n.squaredNorm();
    for (int j = 0; j < kN; ++j)
      sum += w[j] * inv_var *
             (toonface::project(cam, pose, pts.row(j).transpose()) - u.row(j).transpose()).squaredNorm();
    return sum;
  };
  Eigen::MatrixXd h(6 + k, 6 + k);
  Eigen::VectorXd g(6 + k);
  Eigen::Matrix<double, 2, Eigen::Dynamic> jj(2, 6 + k);
  double current = cost(result.pose, a, x);
  double lambda = 1e-6;
  for (int step = 0; step < options_.joint_steps; ++step) {
    const Weights68 w = landmark_weights(result.pose);
    const Eigen::Matrix3d c = result.pose.camera_from_rig();
    h.setZero();
    h.bottomRightCorner(k, k).setIdentity();
    g.setZero();
    g.tail(k) = a;
    for (int j = 0; j < kN; ++j) {
      if (w[j] <= 0) continue;
      const Eigen::Vector3d q = c * x.row(j).transpose();
      const Eigen::Vector3d p = q + result.pose.translation;
      const double iz = 1.0 / p.z();
      const Eigen::Vector2d r(cam.focal * p.x() * iz + cam.cx - u(j, 0),
                              cam.focal * p.y() * iz + cam.cy - u(j, 1));
      Eigen::Matrix<double, 2, 3> d;
      d << cam.focal * iz, 0, -cam.focal * p.x() * iz * iz, 0, cam.focal * iz, -cam.focal * p.y() * iz * iz;
      jj.leftCols<3>() = -d * cross_matrix(q);
      jj.middleCols<3>(3) = d;
      const Eigen::Matrix<double, 2, 3> dc = d * c;
      jj.rightCols(k) = dc.col(0) * bx_.row(j) + dc.col(1) * by_.row(j) + dc.col(2) * bz_.row(j);
      h.noalias() += (w[j] * inv_var) * jj.transpose() * jj;
      g.noalias() += (w[j] * inv_var) * jj.transpose() * r;
    }
    bool accepted = false;
    for (int attempt = 0; attempt < 8 && !accepted; ++attempt) {
      Eigen::MatrixXd damped = h;
      damped.diagonal() += lambda * h.diagonal().cwiseMax(1e-12);
      const Eigen::VectorXd delta = -damped.ldlt().solve(g);
      if (!delta.allFinite()) break;
      HeadPose pose = result.pose;
      pose.rotation = orthonormalize(exp_so3(kFlip * delta.head<3>()) * pose.rotation);
      pose.translation += delta.segment<3>(3);
      const Eigen::VectorXd next = a + delta.tail(k);
      const RigLandmarks pts = shape(next);
      const double value = pose.translation.z() > 1e-6 ? cost(pose, next, pts) : 1e300;
      if (value <= current) {
        result.pose = pose;
        a = next;
        x = pts;
        accepted = true;
        lambda = std::max(lambda * 0.1, 1e-9);
        const bool converged = current - value <= 1e-12 * current;
        current = value;
        if (converged) step = options_.joint_steps;
      } else {
        lambda *= 10.0;
      }
    }
    if (!accepted) break;
  }
  result.coefficients = a.cwiseProduct(scale_);
  const PixelLandmarks back = project(result);
  result.rms_px = std::sqrt((back - u).rowwise().squaredNorm().mean());
  return result;
}

RigLandmarks PcaFitter::exact_targets(const PcaFit& fit, const PixelLandmarks& u) const {
  const RigLandmarks x = landmarks_3d(fit.coefficients);
  const Eigen::Matrix3d c = fit.pose.camera_from_rig();
  const Camera& cam = options_.camera;
  RigLandmarks out;
  for (int j = 0; j < kN; ++j) {
    Eigen::Vector3d p = c * x.row(j).transpose() + fit.pose.translation;
    // Same depth, on the ray through the image point.
    p.x() = (u(j, 0) - cam.cx) * p.z() / cam.focal;
    p.y() = (u(j, 1) - cam.cy) * p.z() / cam.focal;
    out.row(j) = (c.transpose() * (p - fit.pose.translation)).transpose();
  }
  return out;
}

Mesh aligned_head(const PcaModel& model, const PcaFitter& fitter, const PcaFit& fit,
                  const PixelLandmarks& landmarks, const RbfOptions& rbf) {
  if (model.triangles.rows() == 0) throw std::invalid_argument("PCA model has no triangles");
  Mesh head;
  head.positions = reconstruct(model, fit.coefficients);
  head.triangles = model.triangles;
  head.features = model.landmarks;
  const RigLandmarks targets = fitter.exact_targets(fit, landmarks);
  RbfDeformation deformation(head.positions, head.triangles, head.features, rbf);
  head.positions = deformation.deform(Points(targets));
  return head;
}

}  // namespace toonface
