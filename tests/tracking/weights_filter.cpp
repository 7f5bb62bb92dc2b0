// One Euro filter: pass-through of the first sample, fixed points, step response and lag.
#include <tracking/one_euro_filter.h>

#include <gtest/gtest.h>

#include <cmath>

using namespace toonface;

namespace {
Eigen::VectorXd scalar(double v) { return Eigen::VectorXd::Constant(1, v); }
}  // namespace

TEST(OneEuroFilter, FirstSamplePassesAndConstantIsFixed) {
  OneEuroFilter f(3, {1.0, 0.5, 1.0});
  const Eigen::Vector3d x(0.2, -4, 7);
  EXPECT_EQ(f.filter(x, 0.0), Eigen::VectorXd(x));
  for (int i = 1; i < 50; ++i) EXPECT_LT((f.filter(x, i / 30.0) - x).norm(), 1e-12);
}

TEST(OneEuroFilter, StepResponseIsMonotoneAndMatchesTheLowPass) {
  // beta = 0: a first-order low-pass at min_cutoff; after a step each output is
  // y_k = 1 - (1 - a)^k with a = low_pass_alpha(min_cutoff, dt).
  const double dt = 1.0 / 30.0, cutoff = 2.0;
  OneEuroFilter f(1, {cutoff, 0.0, 1.0});
  f.filter(scalar(0), 0);
  const double a = low_pass_alpha(cutoff, dt);
  double previous = 0;
  for (int k = 1; k <= 30; ++k) {
    const double y = f.filter(scalar(1), k * dt)[0];
    EXPECT_NEAR(y, 1 - std::pow(1 - a, k), 1e-12);
    EXPECT_GT(y, previous);
    EXPECT_LE(y, 1.0);
    previous = y;
  }
  EXPECT_GT(previous, 0.99);
}

TEST(OneEuroFilter, SpeedTermCutsTheLagOfFastMotion) {
  // Frames to reach 90 % of a step: a high beta reacts faster than beta = 0.
  auto frames_to_90 = [](double beta) {
    OneEuroFilter f(1, {1.0, beta, 1.0});
    f.filter(scalar(0), 0);
    for (int k = 1; k < 300; ++k)
      if (f.filter(scalar(1), k / 30.0)[0] >= 0.9) return k;
    return 300;
  };
  EXPECT_LT(frames_to_90(5.0), frames_to_90(0.0));
  EXPECT_LE(frames_to_90(50.0), 3);
}

TEST(OneEuroFilter, ResetAndBadInput) {
  OneEuroFilter f(2);
  f.filter(Eigen::Vector2d(0, 0), 0);
  f.reset();
  EXPECT_EQ(f.filter(Eigen::Vector2d(5, 5), 1.0), Eigen::VectorXd(Eigen::Vector2d(5, 5)));
  EXPECT_THROW(f.filter(Eigen::Vector3d(1, 2, 3), 2.0), std::invalid_argument);
  EXPECT_THROW(OneEuroFilter(0), std::invalid_argument);
  EXPECT_THROW(OneEuroFilter(1, {0.0, 0.0, 1.0}), std::invalid_argument);
  EXPECT_THROW(OneEuroFilter(1, {1.0, -1.0, 1.0}), std::invalid_argument);
  // A repeated timestamp does not divide by zero.
  EXPECT_TRUE(f.filter(Eigen::Vector2d(6, 6), 1.0).allFinite());
}
