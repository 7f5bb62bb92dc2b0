#pragma once
/// \file puppeteer.h
/// \brief One camera frame -> 68 landmarks -> ARKit weights and the head pose: the tracking and solving
/// stages of the pipeline, for one stream.
#include <avatar/arkit.h>
#include <avatar/rig.h>
#include <render/rig_renderer.h>
#include <tracking/blink.h>
#include <tracking/expression_tracker.h>
#include <tracking/eye_openness_model.h>
#include <tracking/landmark_tracker.h>

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace toonface {

/// \brief What the tracking and solving stages made of one camera frame.
struct FaceFrame {
  bool tracked = false;
  std::vector<cv::Point2f> landmarks;  ///< 68 points in camera pixels; empty when lost
  ArkitWeights arkit{};                ///< the solver's weights, ARKit order, in [0, 1]
  RenderPose pose;                     ///< the head pose for the avatar (pitch levelled), radians
  double track_ms = 0, solve_ms = 0;   ///< wall time spent in each stage
};

/// \brief How a Puppeteer tracks and solves.
struct PuppeteerOptions {
  std::string tracker = "asm";  ///< landmark fitter: "asm" or "dlib"
  std::string model;            ///< its model file (empty: the tracker's own, see make_landmark_fitter)
  BlinkOptions blink;           ///< how eye closure becomes blink weights
  TrackerOptions tracking;      ///< detection, loss and face choice
  /// Times a frame is doubled before face detection (which runs on the first frame and when the face is
  /// lost). 1 for frames shrunk from the camera's size (detector_upsample_for()), so that faces as small as
  /// at the camera's own size are still found (dlib's HOG needs about 80 px).
  int detector_upsample = 0;
};

/// \brief The detector_upsample for frames of \p size decoded from a camera or video of \p native size.
inline int detector_upsample_for(cv::Size size, cv::Size native) { return native.width > size.width ? 1 : 0; }

/// \brief Tracks a face through a stream and turns each frame into ARKit weights and a head pose.
///
/// Represents: one stream's landmark tracker, eye-openness model, expression tracker (neutral
/// calibration on the first kCalibrationFrames tracked frames, filters) and pitch levelling.
/// Requires: frames of the size given at construction; one thread. Ensures: weights in [0, 1]; a lost
/// face relaxes to neutral; the same frames in the same order give the same output.
class Puppeteer {
 public:
  /// Tracked frames taken as the neutral face (expression and pitch) at the start and after recalibrate().
  static constexpr int kCalibrationFrames = 10;

  /// \throw std::invalid_argument for an unknown tracker or bad blink options; std::runtime_error if its
  /// model or the eye model (tracking/models/eyes.tfeye) is missing or corrupt.
  Puppeteer(const BlendshapeRig& face_rig, cv::Size frame_size, const PuppeteerOptions& options = {});

  /// \brief Processes the frame \p image taken at \p time_s seconds. \throw std::invalid_argument for an
  /// empty image.
  FaceFrame process(const cv::Mat& image, double time_s);

  /// \brief Takes the next tracked frames of a relaxed face as the new neutral (expression and pitch).
  void recalibrate();

  const std::vector<std::string>& solved_names() const { return expressions_.expression_names(); }
  const PuppeteerOptions& options() const { return options_; }
  const LandmarkTracker& tracker() const { return tracker_; }

 private:
  PuppeteerOptions options_;
  LandmarkTracker tracker_;
  EyeOpennessModel eyes_;
  ExpressionTracker expressions_;
  int solved_count_;
  double pitch_offset_ = 0;
  int pitch_samples_ = 0;
};

}  // namespace toonface
