#include "tracking/one_euro_filter.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace toonface {

double low_pass_alpha(double cutoff_hz, double dt_s) {
  const double tau = 1.0 / (2.0 * 3.14159265358979323846 * cutoff_hz);
  return 1.0 / (1.0 + tau / dt_s);
}

OneEuroFilter::OneEuroFilter(int channels, OneEuroParams params) : params_(params) {
  if (channels < 1) throw std::invalid_argument("One Euro filter: needs at least one channel");
  if (!(params.min_cutoff > 0) || !(params.d_cutoff > 0) || !(params.beta >= 0))
    throw std::invalid_argument("One Euro filter: min_cutoff and d_cutoff must be > 0 and beta >= 0 (got " +
                                std::to_string(params.min_cutoff) + ", " + std::to_string(params.d_cutoff) +
                                ", " + std::to_string(params.beta) + ")");
  x_ = Eigen::VectorXd::Zero(channels);
  dx_ = Eigen::VectorXd::Zero(channels);
}

void OneEuroFilter::reset_to(const Eigen::VectorXd& value, double time_s) {
  if (value.size() != x_.size()) throw std::invalid_argument("One Euro filter: wrong channel count");
  x_ = value;
  dx_.setZero();
  last_time_ = time_s;
  initialized_ = true;
}

Eigen::VectorXd OneEuroFilter::filter(const Eigen::VectorXd& x, double time_s) {
  if (x.size() != x_.size())
    throw std::invalid_argument("One Euro filter: sample has " + std::to_string(x.size()) +
                                " channels, expected " + std::to_string(x_.size()));
  if (!initialized_) {
    reset_to(x, time_s);
    return x_;
  }
  double dt = time_s - last_time_;
  if (!(dt > 0)) dt = 1.0 / 30.0;
  last_time_ = time_s;
  // Speed, low-passed at d_cutoff; then the value, low-passed at a cutoff that grows with |speed|.
  const double ad = low_pass_alpha(params_.d_cutoff, dt);
  dx_ = dx_ + ad * ((x - x_) / dt - dx_);
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const double a = low_pass_alpha(params_.min_cutoff + params_.beta * std::abs(dx_[i]), dt);
    x_[i] += a * (x[i] - x_[i]);
  }
  return x_;
}

}  // namespace toonface
