// WeightsSolver: exact recovery of weights and pose from noise-free landmarks, bounds, bad input.
#include "test_data.h"

#include <avatar/rig.h>
#include <tracking/weights_solver.h>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "toy_rig.h"

using namespace toonface;

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

HeadPose make_pose(double yaw, double pitch, double roll, const Eigen::Vector3d& t) {
  HeadPose pose;
  pose.rotation = head_rotation(yaw * kDeg, pitch * kDeg, roll * kDeg);
  pose.translation = t;
  return pose;
}

}  // namespace

TEST(WeightsSolver, ToyRigExactRecovery) {
  const BlendshapeRig rig = test::toy_rig();
  WeightsSolverOptions options;
  options.l1 = options.l2 = 0.0;
  options.iterations = 30;
  options.qp_iterations = 200;
  const WeightsSolver solver(rig, options);
  ASSERT_EQ(solver.expression_count(), 6);
  Eigen::VectorXd truth(6);
  truth << 0.7, 0.0, 0.35, 1.0, 0.5, 0.2;
  const HeadPose pose = make_pose(20, -10, 8, {2, -1, 45});
  const PixelLandmarks u = solver.project(pose, truth);
  const WeightsSolution s = solver.solve(u);
  EXPECT_LT((s.weights - truth).cwiseAbs().maxCoeff(), 1e-4) << s.weights.transpose();
  EXPECT_LT(rotation_difference_deg(s.pose.rotation, pose.rotation), 0.01);
  EXPECT_LT((s.pose.translation - pose.translation).norm(), 1e-3);
  EXPECT_LT(s.rms_px, 1e-4);
}

TEST(WeightsSolver, BoundsRespected) {
  const BlendshapeRig rig = test::toy_rig();
  WeightsSolverOptions options;
  options.l1 = options.l2 = 0.0;
  options.iterations = 20;
  const WeightsSolver solver(rig, options);
  Eigen::VectorXd truth(6);
  truth << 1.6, -0.7, 0.4, 0.0, 2.0, -1.0;  // outside [0, 1]: the fit must clamp
  const WeightsSolution s = solver.solve(solver.project(make_pose(-10, 5, 0, {0, 0, 50}), truth));
  EXPECT_GE(s.weights.minCoeff(), 0.0);
  EXPECT_LE(s.weights.maxCoeff(), 1.0);
  EXPECT_NEAR(s.weights[0], 1.0, 1e-9);
  EXPECT_NEAR(s.weights[1], 0.0, 1e-9);
  EXPECT_NEAR(s.weights[4], 1.0, 1e-9);
}

TEST(WeightsSolver, WarmStartGivesTheSameAnswer) {
  const BlendshapeRig rig = test::toy_rig();
  WeightsSolverOptions options;
  options.l1 = options.l2 = 0.0;
  options.iterations = 30;
  const WeightsSolver solver(rig, options);
  Eigen::VectorXd a(6), b(6);
  a << 0.2, 0.1, 0.0, 0.3, 0.9, 0.0;
  b << 0.3, 0.0, 0.1, 0.3, 0.7, 0.1;
  const WeightsSolution first = solver.solve(solver.project(make_pose(5, 0, 0, {0, 0, 50}), a));
  const HeadPose pose_b = make_pose(8, 2, -1, {0.5, 0, 49});
  const WeightsSolution second = solver.solve(solver.project(pose_b, b), &first);
  EXPECT_LT((second.weights - b).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_LT(rotation_difference_deg(second.pose.rotation, pose_b.rotation), 0.01);
}

TEST(WeightsSolver, NonFiniteLandmarkIsAClearError) {
  const BlendshapeRig rig = test::toy_rig();
  const WeightsSolver solver(rig);
  PixelLandmarks u = solver.project(HeadPose{}, Eigen::VectorXd::Zero(solver.expression_count()));
  u(5, 1) = std::nan("");
  try {
    (void)solver.solve(u);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("landmark 5"), std::string::npos) << e.what();
  }
  u(5, 1) = INFINITY;
  EXPECT_THROW((void)solver.solve_pose(u, Eigen::VectorXd::Zero(solver.expression_count())),
               std::invalid_argument);
}

TEST(WeightsSolver, RigWithoutLandmarksIsAClearError) {
  BlendshapeRig rig = test::toy_rig();
  rig.neutral.features.clear();
  try {
    const WeightsSolver solver(rig);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("68 iBUG landmarks"), std::string::npos) << e.what();
  }
  BlendshapeRig no_names = test::toy_rig();
  no_names.expressions.names.assign(6, "notArkit");
  EXPECT_THROW(WeightsSolver{no_names}, std::invalid_argument);
  WeightsSolverOptions options;
  options.expressions = {"jawOpen", "noSuchShape"};
  EXPECT_THROW((WeightsSolver{test::toy_rig(), options}), std::invalid_argument);
}

TEST(WeightsSolver, WrongWarmStartSizeIsAClearError) {
  const WeightsSolver solver(test::toy_rig());
  WeightsSolution warm;
  warm.weights = Eigen::VectorXd::Zero(3);
  const PixelLandmarks u = solver.project(HeadPose{}, Eigen::VectorXd::Zero(6));
  EXPECT_THROW((void)solver.solve(u, &warm), std::invalid_argument);
}

TEST(WeightsSolver, YawConventionAndEulerRoundTrip) {
  const Eigen::Matrix3d r = head_rotation(0.3, -0.2, 0.1);
  const Eigen::Vector3d ypr = yaw_pitch_roll(r);
  EXPECT_NEAR(ypr[0], 0.3, 1e-12);
  EXPECT_NEAR(ypr[1], -0.2, 1e-12);
  EXPECT_NEAR(ypr[2], 0.1, 1e-12);
  // Positive yaw: the nose (+Z) turns towards +X, which the camera sees on the image's right.
  HeadPose pose = make_pose(30, 0, 0, {0, 0, 50});
  const Camera cam;
  EXPECT_GT(project(cam, pose, {0, 0, 10}).x(), project(cam, pose, {0, 0, 0}).x());
  EXPECT_GT(project(cam, HeadPose{}, {0, 1, 0}).y(), -1e9);
  EXPECT_LT(project(cam, HeadPose{}, {0, 1, 0}).y(), cam.cy);  // rig Y up -> image up
}

// --- ICT-FaceKit -----------------------------------------------------------------------------------

namespace {

const BlendshapeRig& ict_rig() {
  static const BlendshapeRig rig = load_ict_pack(test::data_file("meshes/ict-facekit"));
  return rig;
}

const std::vector<std::string> kMain = {"jawOpen",       "mouthSmile_L",  "mouthSmile_R",  "browInnerUp_L",
                                        "browInnerUp_R", "browOuterUp_L", "browOuterUp_R", "browDown_L",
                                        "browDown_R",    "eyeBlink_L",    "eyeBlink_R",    "mouthFunnel",
                                        "mouthPucker"};

}  // namespace

TEST(WeightsSolverIct, SolvesTheArkitExpressions) {
  TOONFACE_REQUIRE_DATA("meshes/ict-facekit/head_skin_shapes.bin");
  const WeightsSolver solver(ict_rig());
  EXPECT_EQ(solver.expression_count(), 53);  // 57 minus cheekRaiser_L/R, PupilDilate_L/R
  EXPECT_EQ(solver.identity_count(), 100);
  EXPECT_GE(solver.find("eyeBlink_L"), 0);
  EXPECT_LT(solver.find("PupilDilate_L"), 0);
}

TEST(WeightsSolverIct, ExactRecoveryOfMainWeightsAndPose) {
  TOONFACE_REQUIRE_DATA("meshes/ict-facekit/head_skin_shapes.bin");
  WeightsSolverOptions options;
  options.expressions = kMain;
  options.l1 = options.l2 = 0.0;
  options.iterations = 30;
  options.qp_iterations = 300;
  if (const char* e = std::getenv("IT")) options.iterations = std::atoi(e);
  if (const char* e = std::getenv("SW")) options.qp_iterations = std::atoi(e);
  const WeightsSolver solver(ict_rig(), options);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> unit(0, 1), angle(-1, 1);
  for (int trial = 0; trial < 5; ++trial) {
    Eigen::VectorXd truth = Eigen::VectorXd::Zero(solver.expression_count());
    for (int k = 0; k < 3; ++k) truth[static_cast<int>(unit(rng) * truth.size()) % truth.size()] = unit(rng);
    const HeadPose pose =
        make_pose(30 * angle(rng), 20 * angle(rng), 15 * angle(rng), {angle(rng), angle(rng), 45});
    const WeightsSolution s = solver.solve(solver.project(pose, truth));
    EXPECT_LT((s.weights - truth).cwiseAbs().maxCoeff(), 1e-3) << "trial " << trial << "\n"
                                                               << s.weights.transpose() << "\n"
                                                               << truth.transpose();
    EXPECT_LT(rotation_difference_deg(s.pose.rotation, pose.rotation), 0.05) << "trial " << trial;
  }
}

TEST(WeightsSolverIct, IdentityFitFromNeutralFrames) {
  TOONFACE_REQUIRE_DATA("meshes/ict-facekit/head_skin_shapes.bin");
  WeightsSolver solver(ict_rig());
  std::mt19937 rng(11);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> angle(-1, 1);
  Eigen::VectorXd alpha(solver.identity_count());
  for (int k = 0; k < alpha.size(); ++k) alpha[k] = normal(rng);
  solver.set_identity(alpha);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(solver.expression_count());
  std::vector<PixelLandmarks> frames;
  for (int f = 0; f < 10; ++f)
    frames.push_back(
        solver.project(make_pose(30 * angle(rng), 20 * angle(rng), 15 * angle(rng), {0, 0, 45}), zero));
  solver.set_identity({});
  const double rms_before = solver.solve(frames[0]).rms_px;
  solver.fit_identity(frames);
  double rms_after = 0.0, max_weight = 0.0;
  for (const auto& u : frames) {
    const WeightsSolution s = solver.solve(u);
    rms_after = std::max(rms_after, s.rms_px);
    max_weight = std::max(max_weight, s.weights.maxCoeff());
  }
  EXPECT_LT(rms_after, 0.5);
  EXPECT_LT(rms_after, rms_before);
  EXPECT_LT(max_weight, 0.1);
}
