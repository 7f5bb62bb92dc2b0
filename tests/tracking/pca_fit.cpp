// The PCA face fit (paper Eq. 10): recovers known coefficients and pose from noise-free synthetic
// landmarks, makes the features project exactly after G-RBF, and rejects bad input.
#include <avatar/builtin.h>
#include <avatar/pca_model.h>
#include <tracking/pca_fit.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

namespace toonface {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

const BlendshapeRig& human() {
  static const BlendshapeRig rig = builtin_human_rig();
  return rig;
}

PcaModel human_model() {
  const BlendshapeRig& rig = human();
  PcaModel model = pca_from_identity_space(rig.neutral.positions, rig.identities.deltas);
  model.triangles = rig.neutral.triangles;
  model.landmarks = rig.neutral.features;
  return model;
}

PixelLandmarks observe(const PcaModel& model, const Points& head, const Camera& camera,
                       const HeadPose& pose) {
  PixelLandmarks u;
  for (int j = 0; j < 68; ++j)
    u.row(j) = project(camera, pose, head.row(model.landmarks[j]).transpose()).transpose();
  return u;
}

HeadPose pose_for(double yaw_deg, double pitch_deg, double roll_deg, double z) {
  HeadPose pose;
  pose.rotation = head_rotation(yaw_deg * kDeg, pitch_deg * kDeg, roll_deg * kDeg);
  pose.translation = {1.0, -0.5, z};
  return pose;
}

TEST(PcaFit, ExactIdentitySpaceModelReproducesItsHeads) {
  const BlendshapeRig& rig = human();
  PcaModel model = human_model();
  EXPECT_EQ(model.mode_count(), rig.identities.size());
  const Eigen::VectorXd a = builtin_identity_coefficients(77, rig.identities.size());
  const Points head = rig.evaluate(a, Eigen::VectorXd::Zero(rig.expressions.size()));
  EXPECT_LT((reconstruct(model, project(model, head)) - head).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(PcaFit, RecoversKnownCoefficientsFromNoiseFreeLandmarks) {
  PcaModel model = human_model();
  PcaFitOptions options;
  options.camera = Camera::webcam(640, 480);
  options.modes = 8;        // the leading modes, which the 68 points see
  options.sigma_px = 1e-4;  // nearly no prior: noise-free data
  options.rounds = 6;
  options.joint_steps = 30;
  const PcaFitter fitter(model, options);
  int recovered = 0;
  for (int trial = 0; trial < 3; ++trial) {
    const Eigen::VectorXd a = 1.5 * builtin_identity_coefficients(500 + trial, 8);
    const Eigen::VectorXd c = a.cwiseProduct(model.variances.head(8).cwiseSqrt());
    const Points head = reconstruct(model, c);
    const HeadPose truth = pose_for(-20.0 + 20.0 * trial, 6.0 - 4.0 * trial, 3.0, 45.0);
    const PcaFit fit = fitter.fit(observe(model, head, options.camera, truth));
    const Eigen::VectorXd a_fit = fit.coefficients.cwiseQuotient(model.variances.head(8).cwiseSqrt());
    // Every fit reproduces the landmarks; the coefficients are recovered where the 68 points determine
    // them. Measured: one of these three heads (seed 501) has a near-null direction (head size and
    // three shape modes against distance) that reprojects within 1e-4 px with coefficients off by ~2.
    EXPECT_LT(fit.rms_px, 1e-3) << "trial " << trial;
    EXPECT_LT(rotation_difference_deg(fit.pose.rotation, truth.rotation), 0.5) << "trial " << trial;
    const double error = (a_fit - a).cwiseAbs().maxCoeff();
    recovered += error < 0.05;
    std::printf("trial %d: max coefficient error %.4f (N(0,1) units), rms %.2g px\n", trial, error,
                fit.rms_px);
  }
  EXPECT_GE(recovered, 2);
}

TEST(PcaFit, TheMeanHeadGivesZeroCoefficients) {
  PcaModel model = human_model();
  PcaFitOptions options;
  options.camera = Camera::webcam(640, 480);
  const PcaFitter fitter(model, options);
  const Points mean = reconstruct(model, Eigen::VectorXd());
  PixelLandmarks u = observe(model, mean, options.camera, pose_for(0, 0, 0, 50));
  const PcaFit fit = fitter.fit(u);
  // The mean head seen exactly: nothing to explain, the coefficients stay at 0.
  EXPECT_LT(fit.coefficients.cwiseQuotient(model.variances.cwiseSqrt()).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(PcaFit, GrbfMakesTheFeaturesProjectExactly) {
  PcaModel model = human_model();
  PcaFitOptions options;
  options.camera = Camera::webcam(640, 480);
  const PcaFitter fitter(model, options);
  const Eigen::VectorXd a = builtin_identity_coefficients(9, model.mode_count());
  const Points head = reconstruct(model, a.cwiseProduct(model.variances.cwiseSqrt()));
  const HeadPose truth = pose_for(12, -4, 2, 50);
  PixelLandmarks u = observe(model, head, options.camera, truth);
  for (int j = 0; j < 68; ++j) u.row(j) += Eigen::RowVector2d(std::sin(3.0 * j), std::cos(5.0 * j));  // ~1 px
  const PcaFit fit = fitter.fit(u);
  EXPECT_GT(fit.rms_px, 0.1);  // the model cannot follow the perturbation
  const Mesh aligned = aligned_head(model, fitter, fit, u);
  double worst = 0.0;
  for (int j = 0; j < 68; ++j) {
    const Eigen::Vector2d p =
        project(options.camera, fit.pose, aligned.positions.row(model.landmarks[j]).transpose());
    worst = std::max(worst, (p - u.row(j).transpose()).norm());
  }
  EXPECT_LT(worst, 1e-6);
  EXPECT_EQ(aligned.vertex_count(), model.vertex_count());
  EXPECT_TRUE(aligned.positions.allFinite());
}

TEST(PcaFit, RejectsBadInput) {
  PcaModel model = human_model();
  PixelLandmarks u = PixelLandmarks::Constant(100.0);
  u(30, 1) = std::nan("");
  const PcaFitter fitter(model);
  try {
    fitter.fit(u);
    FAIL() << "expected an exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("landmark 30"), std::string::npos) << e.what();
  }
  PcaModel no_landmarks = model;
  no_landmarks.landmarks.clear();
  EXPECT_THROW(PcaFitter{no_landmarks}, std::invalid_argument);
  PcaFitOptions bad;
  bad.sigma_px = 0.0;
  EXPECT_THROW(PcaFitter(model, bad), std::invalid_argument);
}

}  // namespace
}  // namespace toonface
