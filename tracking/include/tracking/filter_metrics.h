#pragma once
/// \file filter_metrics.h
/// \brief How much a temporal filter smooths a signal and how much it delays it: jitter and lag of
/// multi-channel series (rows = frames, columns = channels, e.g. blendshape weights per video frame).

#include <Eigen/Core>

#include <vector>

namespace toonface {

/// \brief Mean absolute frame-to-frame difference |x(t) - x(t-1)| over all frames t >= 1 and channels.
/// 0 for fewer than 2 frames.
double mean_abs_difference(const Eigen::MatrixXd& series);

/// \brief The steady frames of \p series: frames t >= 1 where its centred moving average (t - half_window
/// .. t + half_window) moves by less than \p max_step per frame in every channel, i.e. where the signal
/// holds still and what changes from frame to frame is jitter. Frames too close to either end are not
/// steady. \pre half_window >= 1.
std::vector<bool> steady_frames(const Eigen::MatrixXd& series, int half_window = 4, double max_step = 0.005);

/// \brief mean_abs_difference() over the frames t with \p frames[t] true (0 when there are none).
/// \throw std::invalid_argument if \p frames has another size than the series' rows.
double mean_abs_difference(const Eigen::MatrixXd& series, const std::vector<bool>& frames);

/// \brief High-frequency jitter: the RMS over frames and channels of x(t) minus the centred moving
/// average over t - half_window .. t + half_window (frames too close to either end are skipped). Real
/// motion over several frames is mostly kept by the average, frame-to-frame noise is not.
/// \pre half_window >= 1.
double high_pass_rms(const Eigen::MatrixXd& series, int half_window = 2);

/// \brief The delay in frames of \p delayed against \p reference: the shift k in [-max_lag, max_lag]
/// maximizing the cross-correlation sum_t,c r(t, c) d(t + k, c) of the mean-removed channels, refined to
/// a fraction of a frame by a parabola through the peak and its neighbours. 0 for flat signals.
/// \throw std::invalid_argument if the sizes differ or max_lag < 1.
double lag_frames(const Eigen::MatrixXd& reference, const Eigen::MatrixXd& delayed, int max_lag = 10);

/// Frames where two channels differ by at least a threshold, and how many runs of them last long
/// enough to be seen.
struct AsymmetricFrames {
  long frames = 0;  ///< frames with |a - b| >= threshold
  long runs = 0;    ///< maximal runs of such consecutive frames at least min_run long
};

/// \brief The frames where columns \p a and \p b of \p series differ by >= \p threshold (eyeBlink_L and
/// _R: a wink, or on a clip without winks a false one) and their runs of >= \p min_run frames (a wink
/// one sees; one eye's blink starting a frame early is shorter).
/// \throw std::invalid_argument for a column outside the series or min_run < 1.
AsymmetricFrames asymmetric_frames(const Eigen::MatrixXd& series, Eigen::Index a, Eigen::Index b,
                                   double threshold = 0.3, int min_run = 3);

}  // namespace toonface
