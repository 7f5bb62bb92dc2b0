// Tracking real clips: the face is kept, landmarks stay on it; bad inputs are errors.
#include "test_data.h"
#include "tracking/asm.h"
#include "tracking/dlib_tracker.h"
#include "tracking/landmark_tracker.h"

#include <opencv2/videoio.hpp>

using namespace toonface;

namespace {

struct ClipStats {
  int frames = 0, tracked = 0, detections = 0;
  float max_jump = 0;  // largest frame-to-frame landmark motion / interocular distance
  float max_jaw = 0;   // largest jaw_reach() over the tracked frames
};

// How far the jaw contour reaches beyond the outer eye corners, along the eye line, in interocular
// distances (the larger side). On the 300-W annotations: median 0.42, 90% under 0.69, 99% under 0.98
// (profiles, where the eye line is short).
float jaw_reach(const Landmarks& u) {
  const Eigen::RowVector2f a = u.row(36);
  const float iod = interocular_distance(u);
  const Eigen::RowVector2f e = (u.row(45) - a) / iod;
  float reach = 0.f;
  for (int k = 0; k <= 8; ++k) reach = std::max(reach, -(u.row(k) - a).dot(e) / iod);
  for (int k = 8; k <= 16; ++k) reach = std::max(reach, (u.row(k) - a).dot(e) / iod - 1.f);
  return reach;
}

ClipStats track_clip(const std::string& path, int max_frames) {
  cv::VideoCapture video(path);
  EXPECT_TRUE(video.isOpened()) << path;
  LandmarkTracker tracker(make_landmark_fitter("asm"), make_face_detector("dlib"));
  ClipStats st;
  TrackedFrame prev;
  cv::Mat frame;
  while (st.frames < max_frames && video.read(frame)) {
    TrackedFrame t = tracker.track(frame);
    ++st.frames;
    st.tracked += t.tracked;
    st.detections += t.detected;
    if (t.tracked) {
      EXPECT_TRUE(t.landmarks.allFinite());
      Eigen::Vector2f c = t.landmarks.colwise().mean().transpose();
      EXPECT_TRUE(c.x() >= 0 && c.y() >= 0 && c.x() < frame.cols && c.y() < frame.rows)
          << "frame " << st.frames;
      st.max_jaw = std::max(st.max_jaw, jaw_reach(t.landmarks));
      if (prev.tracked)
        st.max_jump = std::max(st.max_jump, (t.landmarks - prev.landmarks).rowwise().norm().mean() /
                                                interocular_distance(t.landmarks));
    }
    prev = t;
  }
  return st;
}

}  // namespace

TEST(VideoTracking, KeepsTheFaceOnAWebcamClip) {
  TOONFACE_REQUIRE_DATA("video/headtrackr-capture5.mp4");
  ClipStats st = track_clip(test::data_file("video/headtrackr-capture5.mp4"), 150);
  ASSERT_EQ(st.frames, 150);
  EXPECT_GE(st.tracked, 0.95 * st.frames);
  // Tracking, not detecting every frame.
  EXPECT_LE(st.detections, 0.1 * st.frames);
  // No landmarks flying off: consecutive frames move far less than an eye distance.
  EXPECT_LT(st.max_jump, 0.5f);
}

TEST(VideoTracking, KeepsTheFaceOnFranck) {
  TOONFACE_REQUIRE_DATA("video/franck.webm");
  ClipStats st = track_clip(test::data_file("video/franck.webm"), 150);
  EXPECT_GE(st.tracked, 0.95 * st.frames);
  EXPECT_LT(st.max_jump, 0.5f);
}

// headtrackr-capture4 turns fast around frame 100 (motion blur). Tracking from the whole previous
// shape let the far jaw drift off the face there, frame after frame (reach 1.19 eye distances at frame
// 106); from half of it (the default tracking start) the jaw stays on the face through the whole clip.
TEST(VideoTracking, JawStaysOnTheFaceThroughAFastTurn) {
  TOONFACE_REQUIRE_DATA("video/headtrackr-capture4.mp4");
  ClipStats st = track_clip(test::data_file("video/headtrackr-capture4.mp4"), 391);
  EXPECT_GE(st.tracked, 0.95 * st.frames);
  EXPECT_LT(st.max_jaw, 0.8f) << "the jaw reaches past the eyes by " << st.max_jaw << " eye distances";
  EXPECT_LT(st.max_jump, 0.5f);
}

TEST(VideoTracking, TrackingStartShapeIsAFraction) {
  ActiveShapeModel m = ActiveShapeModel::load(default_asm_model_path());
  EXPECT_EQ(m.tracking_start_shape(), 0.5f);
  m.set_tracking_start_shape(1.f);
  EXPECT_EQ(m.tracking_start_shape(), 1.f);
  EXPECT_THROW(m.set_tracking_start_shape(-0.1f), std::invalid_argument);
  EXPECT_THROW(m.set_tracking_start_shape(1.5f), std::invalid_argument);
}

TEST(VideoTracking, NoFaceIsNotTracked) {
  LandmarkTracker tracker(make_landmark_fitter("asm"), make_face_detector("dlib"));
  cv::Mat blank(240, 320, CV_8UC3, cv::Scalar(90, 90, 90));
  TrackedFrame t = tracker.track(blank);
  EXPECT_FALSE(t.tracked);
  EXPECT_TRUE(t.detected);
  EXPECT_THROW(tracker.track(cv::Mat()), std::invalid_argument);
}

TEST(VideoTracking, BadBackendsAreClearErrors) {
  EXPECT_THROW(make_landmark_fitter("nope"), std::invalid_argument);
  EXPECT_THROW(make_landmark_fitter("asm", "/nonexistent/model.tfasm"), std::runtime_error);
  EXPECT_THROW(make_landmark_fitter("dlib", "/nonexistent/model.dat"), std::runtime_error);
  EXPECT_THROW(make_face_detector("nope"), std::invalid_argument);
  EXPECT_THROW(make_haar_detector("/nonexistent/cascade.xml"), std::runtime_error);
}
