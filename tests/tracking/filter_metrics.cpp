// Jitter and lag measures of filtered series (the figures eval-weights-video reports), checked on
// signals whose answer is known, and the One Euro filter measured with them.
#include <tracking/filter_metrics.h>
#include <tracking/one_euro_filter.h>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace toonface;

namespace {

// A smooth random signal (sum of slow sines with random phases), frames x channels.
Eigen::MatrixXd smooth_signal(int frames, int channels, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> phase(0.0, 6.283);
  Eigen::MatrixXd x(frames, channels);
  for (int c = 0; c < channels; ++c) {
    const double p1 = phase(rng), p2 = phase(rng);
    for (int t = 0; t < frames; ++t)
      x(t, c) = 0.5 + 0.3 * std::sin(0.05 * t + p1) + 0.15 * std::sin(0.13 * t + p2);
  }
  return x;
}

}  // namespace

TEST(FilterMetrics, JitterOfKnownSignals) {
  Eigen::MatrixXd constant = Eigen::MatrixXd::Constant(50, 3, 0.4);
  EXPECT_DOUBLE_EQ(mean_abs_difference(constant), 0.0);
  EXPECT_DOUBLE_EQ(high_pass_rms(constant), 0.0);
  Eigen::MatrixXd alternating(50, 2);
  for (int t = 0; t < 50; ++t) alternating.row(t).setConstant(t % 2 ? 1.0 : -1.0);
  EXPECT_DOUBLE_EQ(mean_abs_difference(alternating), 2.0);
  // A straight ramp is all "real motion": the centred average follows it exactly.
  Eigen::MatrixXd ramp(50, 1);
  for (int t = 0; t < 50; ++t) ramp(t, 0) = 0.02 * t;
  EXPECT_NEAR(high_pass_rms(ramp), 0.0, 1e-12);
  EXPECT_NEAR(mean_abs_difference(ramp), 0.02, 1e-12);
  EXPECT_GT(high_pass_rms(alternating), 0.5);
  EXPECT_THROW(high_pass_rms(ramp, 0), std::invalid_argument);
}

TEST(FilterMetrics, SteadyFramesAreWhereTheSignalHolds) {
  // Flat for 40 frames, a fast ramp for 20, flat again: only the flat parts (away from the ramp by the
  // averaging window) are steady; jitter measured there ignores the ramp.
  Eigen::MatrixXd x(100, 1);
  for (int t = 0; t < 100; ++t) x(t, 0) = t < 40 ? 0.0 : t < 60 ? 0.05 * (t - 40) : 1.0;
  for (int t = 0; t < 100; t += 2) x(t, 0) += 0.001;  // small jitter everywhere
  const std::vector<bool> steady = steady_frames(x, 4, 0.005);
  EXPECT_TRUE(steady[20]);
  EXPECT_TRUE(steady[80]);
  EXPECT_FALSE(steady[50]);
  EXPECT_FALSE(steady[0]);
  EXPECT_NEAR(mean_abs_difference(x, steady), 0.001, 1e-9);
  EXPECT_GT(mean_abs_difference(x), 0.01);
  EXPECT_THROW(mean_abs_difference(x, std::vector<bool>(3, true)), std::invalid_argument);
}

TEST(FilterMetrics, LagRecoversAKnownShift) {
  const Eigen::MatrixXd x = smooth_signal(400, 4, 7);
  for (int shift : {0, 1, 3}) {
    Eigen::MatrixXd delayed = x;
    for (int t = 0; t < x.rows(); ++t) delayed.row(t) = x.row(std::max(t - shift, 0));
    EXPECT_NEAR(lag_frames(x, delayed), shift, 0.05) << "shift " << shift;
  }
  // Half a frame: the average of the signal and its 1-frame delay.
  Eigen::MatrixXd half = x;
  for (int t = 1; t < x.rows(); ++t) half.row(t) = 0.5 * (x.row(t) + x.row(t - 1));
  EXPECT_NEAR(lag_frames(x, half), 0.5, 0.1);
  EXPECT_THROW(lag_frames(x, x.topRows(10)), std::invalid_argument);
  EXPECT_DOUBLE_EQ(lag_frames(Eigen::MatrixXd::Zero(100, 2), Eigen::MatrixXd::Zero(100, 2)), 0.0);
}

TEST(FilterMetrics, OneEuroCutsNoiseJitterWithLittleLag) {
  // A smooth signal plus white noise at 25 fps through a fast One Euro filter (cutoff 4 Hz at rest:
  // an exponential filter with alpha 0.5, one frame of lag): less jitter, a lag under a frame and a
  // half; a slower filter lags more.
  const Eigen::MatrixXd clean = smooth_signal(500, 3, 3);
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.03);
  Eigen::MatrixXd raw = clean;
  for (int t = 0; t < raw.rows(); ++t)
    for (int c = 0; c < raw.cols(); ++c) raw(t, c) += noise(rng);
  auto run = [&raw](OneEuroParams p) {
    OneEuroFilter f(static_cast<int>(raw.cols()), p);
    Eigen::MatrixXd out(raw.rows(), raw.cols());
    for (int t = 0; t < raw.rows(); ++t) out.row(t) = f.filter(raw.row(t).transpose(), t / 25.0).transpose();
    return out;
  };
  const Eigen::MatrixXd fast = run({4.0, 1.0, 1.0}), slow = run({0.5, 0.0, 1.0});
  EXPECT_LT(mean_abs_difference(fast), 0.7 * mean_abs_difference(raw));
  EXPECT_LT(high_pass_rms(fast), high_pass_rms(raw));
  const double lag_fast = lag_frames(raw, fast), lag_slow = lag_frames(raw, slow);
  EXPECT_GT(lag_fast, 0.0);
  EXPECT_LT(lag_fast, 1.5);
  EXPECT_GT(lag_slow, lag_fast + 1.0);
}

TEST(FilterMetrics, AsymmetricFramesCountsFramesAndLongRuns) {
  // Column 0 against column 1: differences 0.5 at frames 1, 4-6 and 9-12 (the last run ends the
  // series), 0.29 at frame 7 (below the threshold); column 2 is never compared.
  Eigen::MatrixXd s = Eigen::MatrixXd::Zero(13, 3);
  for (int t : {1, 4, 5, 6, 9, 10, 11, 12}) s(t, 0) = 0.5;
  s(7, 1) = 0.29;
  s.col(2).setConstant(9.0);
  const AsymmetricFrames a = asymmetric_frames(s, 0, 1);
  EXPECT_EQ(a.frames, 8);
  EXPECT_EQ(a.runs, 2);  // 4-6 and 9-12; frame 1 alone is too short
  EXPECT_EQ(asymmetric_frames(s, 1, 0, 0.3, 1).runs, 3);
  EXPECT_EQ(asymmetric_frames(s, 0, 1, 0.6).frames, 0);
  EXPECT_EQ(asymmetric_frames(Eigen::MatrixXd::Zero(0, 2), 0, 1).frames, 0);
  EXPECT_THROW(asymmetric_frames(s, 0, 3), std::invalid_argument);
  EXPECT_THROW(asymmetric_frames(s, 0, 1, 0.3, 0), std::invalid_argument);
}
