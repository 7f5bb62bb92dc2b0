#include "tracking/blink.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace toonface {

double eye_aspect_ratio(const PixelLandmarks& u, bool left_eye) {
  const int o = left_eye ? 42 : 36;  // corners o, o+3; upper lid o+1, o+2; lower lid o+5, o+4
  auto dist = [&u](int a, int b) { return (u.row(a) - u.row(b)).norm(); };
  const double width = dist(o, o + 3);
  if (width <= 0) return 0.0;
  return 0.5 * (dist(o + 1, o + 5) + dist(o + 2, o + 4)) / width;
}

BlinkEstimator::BlinkEstimator(BlinkOptions options) : options_(options) {
  if (!(options.closed_image_fraction >= 0.0 && options.closed_image_fraction < options.open_image_fraction &&
        options.open_image_fraction <= 1.0))
    throw std::invalid_argument("blink options: need 0 <= closed_image_fraction < open_image_fraction <= 1");
  if (!(options.image_min_eye_px >= 0.0 && options.image_min_eye_px < options.image_full_eye_px))
    throw std::invalid_argument("blink options: need 0 <= image_min_eye_px < image_full_eye_px");
}

double BlinkEstimator::corrected_ear(const PixelLandmarks& u, const HeadPose& pose, bool left_eye) const {
  // Yaw shortens the eye's width by about cos(yaw), pitch its height by about cos(pitch).
  const Eigen::Vector3d ypr = yaw_pitch_roll(pose.rotation);
  const double cy = std::max(std::cos(ypr[0]), 0.5), cp = std::max(std::cos(ypr[1]), 0.5);
  return eye_aspect_ratio(u, left_eye) * cy / cp;
}

void BlinkEstimator::calibrate(const std::vector<PixelLandmarks>& frames, const std::vector<HeadPose>& poses,
                               const std::vector<EyeOpenness>& openness) {
  if (frames.empty()) throw std::invalid_argument("blink calibration: no frames");
  std::vector<double> left, right;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const HeadPose pose = i < poses.size() ? poses[i] : HeadPose{};
    left.push_back(corrected_ear(frames[i], pose, true));
    right.push_back(corrected_ear(frames[i], pose, false));
  }
  auto median = [](std::vector<double>& v) {
    std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  open_left_ = std::max(median(left), 1e-3);
  open_right_ = std::max(median(right), 1e-3);
  open_image_ = {};
  if (!openness.empty()) {
    std::vector<double> l, r;
    for (const EyeOpenness& o : openness) {
      l.push_back(o.left);
      r.push_back(o.right);
    }
    open_image_ = {median(l), median(r)};
  }
}

BlinkWeights BlinkEstimator::estimate(const PixelLandmarks& u, const HeadPose& pose,
                                      const EyeOpenness* openness) const {
  auto closure = [&](bool left_eye) {
    const double open = open_ear(left_eye), closed = options_.closed_fraction * open;
    double c =
        std::clamp((open - corrected_ear(u, pose, left_eye)) / std::max(open - closed, 1e-9), 0.0, 1.0);
    const double open_image = left_eye ? open_image_.left : open_image_.right;
    // A calibration frame whose eyes did not look open to the image measure: do not trust it.
    if (openness && open_image >= 0.25) {
      const double seen = left_eye ? openness->left : openness->right;
      // Open eyes read down to about 3/4 of their calibrated value (gaze down, small turns) and closed
      // ones up to about a sixth: closure runs linearly between the two.
      const double open_knee = options_.open_image_fraction * open_image;
      const double closed_knee = options_.closed_image_fraction * open_image;
      const double image = std::clamp((open_knee - seen) / std::max(open_knee - closed_knee, 1e-9), 0.0, 1.0);
      // An eye smaller than the model was trained on is a few blurred pixels: fade its reading out.
      const int o = left_eye ? 42 : 36;
      const double width = (u.row(o + 3) - u.row(o)).norm();
      const double trust =
          std::clamp((width - options_.image_min_eye_px) /
                         std::max(options_.image_full_eye_px - options_.image_min_eye_px, 1e-9),
                     0.0, 1.0);
      c = std::max(c, trust * image);
    }
    return c;
  };
  BlinkWeights b{closure(true), closure(false)};
  // Keep a wink, average small differences: mix = 0 (average) .. 1 (independent eyes).
  const double diff = std::abs(b.left - b.right);
  const double t =
      std::clamp((diff - options_.symmetric_band) / std::max(options_.blend_band, 1e-9), 0.0, 1.0);
  const double mix = t * t * (3 - 2 * t);
  const double mean = 0.5 * (b.left + b.right);
  b.left = mean + mix * (b.left - mean);
  b.right = mean + mix * (b.right - mean);
  return b;
}

}  // namespace toonface
