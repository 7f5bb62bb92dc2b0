// Tracking and solving one stream (see puppeteer.h).
#include "pipeline/puppeteer.h"

#include <tracking/face_detector.h>
#include <tracking/head_pose.h>

#include <chrono>

namespace toonface {

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

ExpressionTrackerOptions expression_options(cv::Size frame_size, const BlinkOptions& blink) {
  ExpressionTrackerOptions o;
  o.blink = blink;
  o.solver.camera = Camera::webcam(frame_size.width, frame_size.height);
  o.ear_blink = true;  // the eye aspect ratio is the robust blink on real trackers (docs/design/weights.md)
  o.calibration_frames = Puppeteer::kCalibrationFrames;
  return o;
}

}  // namespace

Puppeteer::Puppeteer(const BlendshapeRig& face_rig, cv::Size frame_size, const PuppeteerOptions& options)
    : options_(options),
      tracker_(make_landmark_fitter(options.tracker, options.model), make_dlib_hog_detector(options.detector_upsample),
               options.tracking),
      eyes_(EyeOpennessModel::load(default_eye_model_path())),
      expressions_(face_rig, expression_options(frame_size, options.blink)),
      solved_count_(static_cast<int>(expressions_.expression_names().size())) {}

FaceFrame Puppeteer::process(const cv::Mat& image, double time_s) {
  FaceFrame out;
  auto t = Clock::now();
  const TrackedFrame tf = tracker_.track(image);
  out.track_ms = ms_since(t);

  t = Clock::now();
  // The eyes' openness seen in the image: a wink the tracker's lid points do not follow. Patches at the
  // tracker's own eye corners: half the cost of both placements.
  const EyeOpenness eyes = tf.tracked ? eyes_.measure(image, tf.landmarks, EyePlacement::own) : EyeOpenness{};
  ExpressionFrame ef = tf.tracked ? expressions_.update(tf.landmarks.cast<double>(), time_s, &eyes)
                                  : expressions_.update_lost(time_s);
  if (ef.weights.size() != solved_count_)
    ef.weights = Eigen::VectorXd::Zero(solved_count_);  // lost from the start
  out.arkit = expressions_.arkit(ef);
  const Eigen::Vector3d ypr = yaw_pitch_roll(ef.pose.rotation);
  // The solved pitch of a frontal face is biased (the rig's landmark vertices and the trackers' points
  // differ in height): the first tracked frames' pitch is level, as they are the neutral expression.
  if (tf.tracked && pitch_samples_ < kCalibrationFrames) {
    pitch_offset_ = (pitch_offset_ * pitch_samples_ + ypr.y()) / (pitch_samples_ + 1);
    ++pitch_samples_;
  }
  out.pose.yaw = ypr.x();
  out.pose.pitch = ypr.y() - pitch_offset_;
  out.pose.roll = ypr.z();
  out.tracked = tf.tracked;
  if (tf.tracked)
    for (int k = 0; k < kNumLandmarks; ++k)
      out.landmarks.emplace_back(tf.landmarks(k, 0), tf.landmarks(k, 1));
  out.solve_ms = ms_since(t);
  return out;
}

void Puppeteer::recalibrate() {
  expressions_.start_calibration();
  pitch_offset_ = 0;
  pitch_samples_ = 0;
}

}  // namespace toonface
