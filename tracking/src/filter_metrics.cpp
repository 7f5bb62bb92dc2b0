#include "tracking/filter_metrics.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace toonface {

double mean_abs_difference(const Eigen::MatrixXd& x) {
  if (x.rows() < 2 || x.cols() < 1) return 0.0;
  return (x.bottomRows(x.rows() - 1) - x.topRows(x.rows() - 1)).cwiseAbs().mean();
}

std::vector<bool> steady_frames(const Eigen::MatrixXd& x, int half_window, double max_step) {
  if (half_window < 1) throw std::invalid_argument("steady_frames: half_window must be >= 1");
  const Eigen::Index n = x.rows(), h = half_window;
  std::vector<bool> steady(static_cast<std::size_t>(n), false);
  for (Eigen::Index t = h + 1; t + h < n; ++t) {
    // Moving average at t minus at t - 1: (x(t + h) - x(t - h - 1)) / (2h + 1).
    const double step =
        (x.row(t + h) - x.row(t - h - 1)).cwiseAbs().maxCoeff() / static_cast<double>(2 * h + 1);
    steady[static_cast<std::size_t>(t)] = step < max_step;
  }
  return steady;
}

double mean_abs_difference(const Eigen::MatrixXd& x, const std::vector<bool>& frames) {
  if (frames.size() != static_cast<std::size_t>(x.rows()))
    throw std::invalid_argument("mean_abs_difference: frame mask has the wrong size");
  double sum = 0.0;
  long count = 0;
  for (Eigen::Index t = 1; t < x.rows(); ++t)
    if (frames[static_cast<std::size_t>(t)]) {
      sum += (x.row(t) - x.row(t - 1)).cwiseAbs().sum();
      count += static_cast<long>(x.cols());
    }
  return count > 0 ? sum / static_cast<double>(count) : 0.0;
}

double high_pass_rms(const Eigen::MatrixXd& x, int half_window) {
  if (half_window < 1) throw std::invalid_argument("high_pass_rms: half_window must be >= 1");
  const Eigen::Index n = x.rows(), h = half_window;
  if (n < 2 * h + 1 || x.cols() < 1) return 0.0;
  double sum = 0.0;
  for (Eigen::Index t = h; t < n - h; ++t) {
    const Eigen::RowVectorXd average = x.middleRows(t - h, 2 * h + 1).colwise().mean();
    sum += (x.row(t) - average).squaredNorm();
  }
  return std::sqrt(sum / static_cast<double>((n - 2 * h) * x.cols()));
}

double lag_frames(const Eigen::MatrixXd& reference, const Eigen::MatrixXd& delayed, int max_lag) {
  if (reference.rows() != delayed.rows() || reference.cols() != delayed.cols())
    throw std::invalid_argument("lag_frames: the two series differ in size");
  if (max_lag < 1) throw std::invalid_argument("lag_frames: max_lag must be >= 1");
  const Eigen::Index n = reference.rows();
  if (n <= 2 * max_lag + 2) return 0.0;
  const Eigen::MatrixXd r = reference.rowwise() - reference.colwise().mean();
  const Eigen::MatrixXd d = delayed.rowwise() - delayed.colwise().mean();
  // Correlation at each shift over the same frames (t in [max_lag, n - max_lag)) so that every shift
  // is compared on equal terms.
  std::vector<double> c(static_cast<std::size_t>(2 * max_lag + 1));
  const Eigen::Index m = n - 2 * max_lag;
  // Normalized by both segments' energies (a correlation coefficient), so that a shift is not
  // favoured just because its segment of the delayed series holds more energy.
  const Eigen::MatrixXd rs = r.middleRows(max_lag, m);
  const double rn = rs.squaredNorm();
  for (int k = -max_lag; k <= max_lag; ++k) {
    const auto ds = d.middleRows(max_lag + k, m);
    const double dn = ds.squaredNorm();
    c[static_cast<std::size_t>(k + max_lag)] =
        rn > 0 && dn > 0 ? rs.cwiseProduct(ds).sum() / std::sqrt(rn * dn) : 0.0;
  }
  const auto best = std::max_element(c.begin(), c.end());
  if (!(*best > 0)) return 0.0;
  const int i = static_cast<int>(best - c.begin());
  double shift = i - max_lag;
  if (i > 0 && i < 2 * max_lag) {
    const double a = c[i - 1], b = c[i], e = c[i + 1], curvature = a - 2 * b + e;
    if (curvature < 0) shift += 0.5 * (a - e) / curvature;
  }
  return shift;
}

AsymmetricFrames asymmetric_frames(const Eigen::MatrixXd& series, Eigen::Index a, Eigen::Index b,
                                   double threshold, int min_run) {
  if (a < 0 || b < 0 || a >= series.cols() || b >= series.cols())
    throw std::invalid_argument("asymmetric frames: column outside the series");
  if (min_run < 1) throw std::invalid_argument("asymmetric frames: min_run must be >= 1");
  AsymmetricFrames out;
  long run = 0;
  for (Eigen::Index t = 0; t <= series.rows(); ++t) {
    if (t < series.rows() && std::abs(series(t, a) - series(t, b)) >= threshold) {
      ++out.frames, ++run;
      continue;
    }
    out.runs += run >= min_run;
    run = 0;
  }
  return out;
}

}  // namespace toonface
