#include "tracking/weights_solver.h"

#include "box_qp.h"
#include "pose_fit.h"

#include <avatar/arkit.h>

#include <Eigen/Cholesky>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace toonface {

namespace {

constexpr int kN = 68;
using Weights68 = Eigen::Matrix<double, kN, 1>;

void require_finite(const PixelLandmarks& u) {
  for (int j = 0; j < kN; ++j)
    if (!std::isfinite(u(j, 0)) || !std::isfinite(u(j, 1)))
      throw std::invalid_argument("landmark " + std::to_string(j) +
                                  " is not finite (NaN or inf): the tracker " + "gave no position for it");
}

using detail::cross_matrix;
using detail::exp_so3;
using detail::kFlip;
using detail::orthonormalize;

double face_size(const PixelLandmarks& u) {
  const Eigen::Vector2d extent = u.colwise().maxCoeff() - u.colwise().minCoeff();
  return std::max(extent.maxCoeff(), 1.0);
}

}  // namespace

WeightsSolver::WeightsSolver(const BlendshapeRig& rig, WeightsSolverOptions options)
    : options_(std::move(options)) {
  const auto& features = rig.neutral.features;
  if (features.size() != kN)
    throw std::invalid_argument("rig '" + rig.name + "' has " + std::to_string(features.size()) +
                                " landmark vertices; the weights solver needs the 68 iBUG landmarks " +
                                "(neutral.features)");
  for (int f : features)
    if (f < 0 || f >= rig.vertex_count())
      throw std::invalid_argument("rig '" + rig.name + "': landmark vertex " + std::to_string(f) +
                                  " out of range");
  if (options_.expressions.empty()) {
    for (int k = 0; k < rig.expressions.size(); ++k)
      if (!arkit_from_ict(rig.expressions.names[static_cast<std::size_t>(k)]).empty())
        rig_indices_.push_back(k);
  } else {
    for (const auto& name : options_.expressions) {
      const int k = rig.expressions.find(name);
      if (k < 0) throw std::invalid_argument("rig '" + rig.name + "' has no expression '" + name + "'");
      rig_indices_.push_back(k);
    }
  }
  if (rig_indices_.empty())
    throw std::invalid_argument("rig '" + rig.name +
                                "' has no expression to solve for (none with an ARKit name)");
  if (options_.camera.focal <= 0) throw std::invalid_argument("camera focal length must be positive");

  const int k_count = static_cast<int>(rig_indices_.size());
  for (int j = 0; j < kN; ++j)
    rig_neutral_.row(j) = rig.neutral.positions.row(features[static_cast<std::size_t>(j)]);
  neutral_ = rig_neutral_;
  bx_.resize(kN, k_count);
  by_.resize(kN, k_count);
  bz_.resize(kN, k_count);
  for (int k = 0; k < k_count; ++k) {
    const int e = rig_indices_[static_cast<std::size_t>(k)];
    names_.push_back(rig.expressions.names[static_cast<std::size_t>(e)]);
    const Points& d = rig.expressions.deltas[static_cast<std::size_t>(e)];
    if (d.rows() != rig.vertex_count())
      throw std::invalid_argument("rig '" + rig.name + "': expression '" + names_.back() + "' has " +
                                  std::to_string(d.rows()) + " rows, not " +
                                  std::to_string(rig.vertex_count()));
    for (int j = 0; j < kN; ++j) {
      const int v = features[static_cast<std::size_t>(j)];
      bx_(j, k) = d(v, 0);
      by_(j, k) = d(v, 1);
      bz_(j, k) = d(v, 2);
    }
  }
  const int m = std::clamp(options_.identity_modes, 0, rig.identities.size());
  ix_.resize(kN, m);
  iy_.resize(kN, m);
  iz_.resize(kN, m);
  for (int k = 0; k < m; ++k) {
    const Points& d = rig.identities.deltas[static_cast<std::size_t>(k)];
    for (int j = 0; j < kN; ++j) {
      const int v = features[static_cast<std::size_t>(j)];
      ix_(j, k) = d(v, 0);
      iy_(j, k) = d(v, 1);
      iz_(j, k) = d(v, 2);
    }
  }
  identity_ = Eigen::VectorXd::Zero(m);

  point_weight_.setOnes();
  point_weight_.segment(0, 17).setConstant(options_.jaw_weight);
  point_weight_.segment(36, 12).setConstant(options_.eye_weight);
}

int WeightsSolver::find(const std::string& name) const {
  for (std::size_t k = 0; k < names_.size(); ++k)
    if (names_[k] == name) return static_cast<int>(k);
  return -1;
}

void WeightsSolver::set_identity(const Eigen::VectorXd& coefficients) {
  if (coefficients.size() == 0) {
    identity_.setZero();
  } else if (coefficients.size() != identity_count()) {
    throw std::invalid_argument("identity has " + std::to_string(coefficients.size()) +
                                " coefficients, the solver " + "uses " + std::to_string(identity_count()));
  } else {
    identity_ = coefficients;
  }
  neutral_ = rig_neutral_;
  if (identity_count() > 0) {
    neutral_.col(0) += ix_ * identity_;
    neutral_.col(1) += iy_ * identity_;
    neutral_.col(2) += iz_ * identity_;
  }
}

RigLandmarks WeightsSolver::landmarks_3d(const Eigen::VectorXd& weights) const {
  RigLandmarks x = neutral_;
  x.col(0) += bx_ * weights;
  x.col(1) += by_ * weights;
  x.col(2) += bz_ * weights;
  return x;
}

PixelLandmarks WeightsSolver::project(const HeadPose& pose, const Eigen::VectorXd& weights) const {
  const RigLandmarks x = landmarks_3d(weights);
  PixelLandmarks u;
  for (int j = 0; j < kN; ++j)
    u.row(j) = toonface::project(options_.camera, pose, x.row(j).transpose()).transpose();
  return u;
}

Weights68 WeightsSolver::frame_weights(const HeadPose& pose) const {
  Weights68 w = point_weight_;
  const double yaw_deg = yaw_pitch_roll(pose.rotation)[0] * 180.0 / 3.14159265358979323846;
  const double span = std::max(options_.jaw_fade_end_deg - options_.jaw_fade_start_deg, 1e-6);
  const double fade = std::clamp(1.0 - (std::abs(yaw_deg) - options_.jaw_fade_start_deg) / span, 0.0, 1.0);
  if (fade < 1.0) {
    // Positive yaw turns the subject's left side (points 9-16) away from the camera.
    const int first = yaw_deg > 0 ? 9 : 0;
    w.segment(first, 8) *= fade;
  }
  return w;
}

HeadPose WeightsSolver::initial_pose(const PixelLandmarks& u, const RigLandmarks& x) const {
  return detail::weak_perspective_pose(u, x, options_.camera);
}

void WeightsSolver::pose_steps(const PixelLandmarks& u, const RigLandmarks& x, const Weights68& w,
                               HeadPose& pose, int steps) const {
  detail::gauss_newton_pose_steps(u, x, w, options_.camera, pose, steps);
}

/// The Gauss-Newton matrix of one joint step with the pose eliminated. All its blocks come from one
/// Jacobian so the Schur complement stays positive semi-definite; it may be reused for a few steps
/// (the gradient is always fresh, so the fixed point is the exact optimum).
struct WeightsSolver::Linearization {
  bool valid = false;
  HeadPose pose;                                     ///< where it was taken
  Eigen::LDLT<Eigen::Matrix<double, 6, 6>> hpp;      ///< pose block
  Eigen::Matrix<double, 6, Eigen::Dynamic> hpb;      ///< pose-weights block
  Eigen::Matrix<double, 6, Eigen::Dynamic> hpp_hpb;  ///< hpp^-1 hpb
  Eigen::MatrixXd schur;                             ///< Hbb - Hbp Hpp^-1 Hpb + l2 I (lower triangle)
};

void WeightsSolver::joint_step(const PixelLandmarks& u, const RigLandmarks& x, const Weights68& w,
                               HeadPose& pose, Eigen::VectorXd& beta, Linearization& lin) const {
  const double f = options_.camera.focal;
  const Eigen::Matrix3d c = pose.camera_from_rig();
  const int k_count = expression_count();
  // Weighted Jacobian rows, split into the u rows and the v rows of the 68 points: pose (rotation
  // about the camera axes, translation) and weights. ru/rv are the weighted residuals.
  Eigen::Matrix<double, kN, 6> pu, pv;
  Weights68 ru, rv;
  Weights68 eu[3], ev[3];  // rig-frame projection Jacobian rows per point
  for (int j = 0; j < kN; ++j) {
    const double sw = std::sqrt(std::max(w[j], 0.0));
    const Eigen::Vector3d q = c * x.row(j).transpose();
    const Eigen::Vector3d p = q + pose.translation;
    const double iz = 1.0 / p.z();
    Eigen::Matrix<double, 2, 3> a;
    a << f * iz, 0, -f * p.x() * iz * iz, 0, f * iz, -f * p.y() * iz * iz;
    a *= sw;
    ru[j] = sw * (f * p.x() * iz + options_.camera.cx - u(j, 0));
    rv[j] = sw * (f * p.y() * iz + options_.camera.cy - u(j, 1));
    const Eigen::Matrix<double, 2, 3> rot = -a * cross_matrix(q);
    pu.row(j) << rot.row(0), a.row(0);
    pv.row(j) << rot.row(1), a.row(1);
    const Eigen::Matrix<double, 2, 3> e = a * c;
    for (int k = 0; k < 3; ++k) {
      eu[k][j] = e(0, k);
      ev[k][j] = e(1, k);
    }
  }
  Eigen::MatrixXd ju = eu[0].asDiagonal() * bx_;
  ju.noalias() += eu[1].asDiagonal() * by_;
  ju.noalias() += eu[2].asDiagonal() * bz_;
  Eigen::MatrixXd jv = ev[0].asDiagonal() * bx_;
  jv.noalias() += ev[1].asDiagonal() * by_;
  jv.noalias() += ev[2].asDiagonal() * bz_;

  const bool stale = !lin.valid || rotation_difference_deg(lin.pose.rotation, pose.rotation) > 1.0 ||
                     std::abs(lin.pose.translation.z() / pose.translation.z() - 1.0) > 0.01;
  if (stale) {
    Eigen::Matrix<double, 6, 6> hpp = pu.transpose() * pu + pv.transpose() * pv;
    hpp.diagonal() *= 1.0 + 1e-9;
    lin.hpp.compute(hpp);
    lin.hpb.noalias() = pu.transpose() * ju;
    lin.hpb.noalias() += pv.transpose() * jv;
    lin.hpp_hpb = lin.hpp.solve(lin.hpb);
    lin.schur.setZero(k_count, k_count);
    lin.schur.selfadjointView<Eigen::Lower>().rankUpdate(ju.transpose());
    lin.schur.selfadjointView<Eigen::Lower>().rankUpdate(jv.transpose());
    lin.schur.triangularView<Eigen::Lower>() -= lin.hpb.transpose() * lin.hpp_hpb;
    lin.schur.diagonal().array() += options_.l2;
    lin.pose = pose;
    lin.valid = true;
  }
  const Eigen::Matrix<double, 6, 1> gp = pu.transpose() * ru + pv.transpose() * rv;
  Eigen::VectorXd gb = ju.transpose() * ru;
  gb.noalias() += jv.transpose() * rv;

  // Eliminate the pose (gs = gb - Hbp Hpp^-1 gp), take the bounded step in the weights with the priors
  // l2/2 |beta|^2 + l1 sum beta, then the pose step that goes with it.
  const Eigen::VectorXd gs = gb - lin.hpp_hpb.transpose() * gp + options_.l2 * beta +
                             Eigen::VectorXd::Constant(k_count, options_.l1);
  Eigen::VectorXd d = Eigen::VectorXd::Zero(k_count);
  solve_box_qp(lin.schur, gs, -beta, Eigen::VectorXd::Ones(k_count) - beta, d, options_.qp_iterations);
  beta = (beta + d).cwiseMax(0.0).cwiseMin(1.0);
  const Eigen::Matrix<double, 6, 1> dp = -lin.hpp.solve(gp + lin.hpb * d);
  if (!dp.allFinite()) return;
  pose.rotation = orthonormalize(exp_so3(kFlip * dp.head<3>()) * pose.rotation);
  pose.translation += dp.tail<3>();
  if (pose.translation.z() <= 1e-6) pose.translation.z() = 1e-6;
}

HeadPose WeightsSolver::solve_pose(const PixelLandmarks& landmarks, const Eigen::VectorXd& weights) const {
  require_finite(landmarks);
  if (weights.size() != expression_count())
    throw std::invalid_argument("solve_pose: " + std::to_string(weights.size()) + " weights, expected " +
                                std::to_string(expression_count()));
  const RigLandmarks x = landmarks_3d(weights);
  HeadPose pose = initial_pose(landmarks, x);
  pose_steps(landmarks, x, point_weight_, pose, 3);
  pose_steps(landmarks, x, frame_weights(pose), pose, 3);
  return pose;
}

WeightsSolution WeightsSolver::solve(const PixelLandmarks& landmarks, const WeightsSolution* warm) const {
  require_finite(landmarks);
  const int k_count = expression_count();
  if (warm && warm->valid() && warm->weights.size() != k_count)
    throw std::invalid_argument("warm start has " + std::to_string(warm->weights.size()) +
                                " weights, expected " + std::to_string(k_count));
  WeightsSolution out;
  out.weights = (warm && warm->valid()) ? warm->weights : Eigen::VectorXd::Zero(k_count);
  RigLandmarks x = landmarks_3d(out.weights);

  auto rms = [&](const HeadPose& pose, const Weights68& w) {
    double sum = 0.0, wsum = 0.0;
    const Eigen::Matrix3d c = pose.camera_from_rig();
    for (int j = 0; j < kN; ++j) {
      const Eigen::Vector3d p = c * x.row(j).transpose() + pose.translation;
      if (p.z() <= 0) return std::numeric_limits<double>::infinity();
      const double dx = options_.camera.focal * p.x() / p.z() + options_.camera.cx - landmarks(j, 0);
      const double dy = options_.camera.focal * p.y() / p.z() + options_.camera.cy - landmarks(j, 1);
      sum += w[j] * (dx * dx + dy * dy);
      wsum += w[j];
    }
    return std::sqrt(sum / std::max(wsum, 1e-12));
  };

  bool start_fresh = !(warm && warm->valid());
  if (!start_fresh) {
    out.pose = warm->pose;
    pose_steps(landmarks, x, frame_weights(out.pose), out.pose, 1);
    start_fresh = !(rms(out.pose, point_weight_) <= options_.reinit_rms_fraction * face_size(landmarks));
  }
  if (start_fresh) {
    out.pose = initial_pose(landmarks, x);
    pose_steps(landmarks, x, point_weight_, out.pose, 3);
  }
  Linearization lin;
  for (int it = 0; it < options_.iterations; ++it) {
    joint_step(landmarks, x, frame_weights(out.pose), out.pose, out.weights, lin);
    x = landmarks_3d(out.weights);
  }
  const Weights68 w = frame_weights(out.pose);
  pose_steps(landmarks, x, w, out.pose, 1);
  out.rms_px = rms(out.pose, w);
  return out;
}

Eigen::VectorXd WeightsSolver::fit_identity(const std::vector<PixelLandmarks>& neutral_frames) {
  if (neutral_frames.empty()) throw std::invalid_argument("fit_identity: no calibration frames");
  for (const auto& u : neutral_frames) require_finite(u);
  const int m = identity_count();
  if (m == 0) throw std::logic_error("fit_identity: the rig has no identity modes");
  const double f = options_.camera.focal;
  const double inv_var = 1.0 / (options_.identity_sigma_px * options_.identity_sigma_px);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(expression_count());
  std::vector<HeadPose> poses(neutral_frames.size());
  Eigen::VectorXd alpha = identity_;
  for (int round = 0; round < options_.identity_rounds; ++round) {
    set_identity(alpha);
    const RigLandmarks x = landmarks_3d(zero);
    Eigen::MatrixXd normal = Eigen::MatrixXd::Identity(m, m);
    Eigen::VectorXd rhs = -alpha;
    for (std::size_t fi = 0; fi < neutral_frames.size(); ++fi) {
      const PixelLandmarks& u = neutral_frames[fi];
      if (round == 0) {
        poses[fi] = solve_pose(u, zero);
      } else {
        pose_steps(u, x, frame_weights(poses[fi]), poses[fi], 3);
      }
      const HeadPose& pose = poses[fi];
      const Weights68 w = frame_weights(pose);
      const Eigen::Matrix3d c = pose.camera_from_rig();
      Eigen::MatrixXd jac(2 * kN, m);
      Eigen::VectorXd res(2 * kN);
      for (int j = 0; j < kN; ++j) {
        const Eigen::Vector3d p = c * x.row(j).transpose() + pose.translation;
        const double iz = 1.0 / p.z();
        Eigen::Matrix<double, 2, 3> a;
        a << f * iz, 0, -f * p.x() * iz * iz, 0, f * iz, -f * p.y() * iz * iz;
        const Eigen::Matrix<double, 2, 3> ac = a * c;
        const double sw = std::sqrt(w[j] * inv_var);
        for (int r = 0; r < 2; ++r)
          jac.row(2 * j + r) = sw * (ac(r, 0) * ix_.row(j) + ac(r, 1) * iy_.row(j) + ac(r, 2) * iz_.row(j));
        res[2 * j] = sw * (f * p.x() * iz + options_.camera.cx - u(j, 0));
        res[2 * j + 1] = sw * (f * p.y() * iz + options_.camera.cy - u(j, 1));
      }
      normal.selfadjointView<Eigen::Lower>().rankUpdate(jac.transpose());
      rhs.noalias() -= jac.transpose() * res;
    }
    alpha += normal.selfadjointView<Eigen::Lower>().ldlt().solve(rhs);
  }
  set_identity(alpha);
  return identity_;
}

}  // namespace toonface
