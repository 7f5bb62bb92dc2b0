// ExpressionTracker (calibration, lost face, bad input), blinks from the eye aspect ratio, the Live
// Link Face CSV writer and the ARKit names.
#include "test_data.h"

#include <avatar/arkit.h>
#include <tracking/expression_tracker.h>
#include <tracking/weights_csv.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "toy_rig.h"

using namespace toonface;

namespace {

ExpressionTrackerOptions exact_options() {
  ExpressionTrackerOptions o;
  o.solver.l1 = o.solver.l2 = 0.0;
  o.solver.iterations = 20;
  return o;
}

HeadPose pose_deg(double yaw, double pitch, double roll) {
  HeadPose p;
  const double d = 3.14159265358979323846 / 180;
  p.rotation = head_rotation(yaw * d, pitch * d, roll * d);
  return p;
}

// Two synthetic eyes with the given openings (EAR) in an otherwise empty landmark set.
PixelLandmarks eyes(double ear_right, double ear_left) {
  PixelLandmarks u = PixelLandmarks::Zero();
  auto eye = [&u](int o, double cx, double ear) {
    const double w = 30, h = ear * w;  // corners w apart; both lid pairs h apart
    u.row(o) << cx - w / 2, 100;
    u.row(o + 3) << cx + w / 2, 100;
    u.row(o + 1) << cx - 5, 100 - h / 2;
    u.row(o + 2) << cx + 5, 100 - h / 2;
    u.row(o + 5) << cx - 5, 100 + h / 2;
    u.row(o + 4) << cx + 5, 100 + h / 2;
  };
  eye(36, 100, ear_right);
  eye(42, 160, ear_left);
  return u;
}

}  // namespace

TEST(ExpressionTracker, CalibrationRemovesAConstantOffset) {
  const BlendshapeRig rig = test::toy_rig();
  ExpressionTrackerOptions options = exact_options();
  options.calibration_frames = 5;
  ExpressionTracker tracker(rig, options);
  const WeightsSolver& solver = tracker.solver();
  // This user's relaxed face has jawOpen = 0.3 (e.g. a mouth that rests open).
  Eigen::VectorXd relaxed = Eigen::VectorXd::Zero(6);
  relaxed[0] = 0.3;
  double t = 0;
  for (int f = 0; f < 5; ++f, t += 0.04) {
    const ExpressionFrame out = tracker.update(solver.project(pose_deg(4.0 * f - 8, 3, 0), relaxed), t);
    EXPECT_TRUE(out.calibrating);
    EXPECT_NEAR(out.weights[0], 0.3, 1e-3);  // before calibration: the raw weight
  }
  ASSERT_TRUE(tracker.calibrated());
  EXPECT_NEAR(tracker.neutral_offset()[0], 0.3, 1e-3);
  const ExpressionFrame rest = tracker.update(solver.project(pose_deg(10, 0, 0), relaxed), t += 0.04);
  EXPECT_FALSE(rest.calibrating);
  EXPECT_LT(rest.weights.cwiseAbs().maxCoeff(), 1e-3);
  // Halfway between the relaxed 0.3 and the full 1.0 reads as 0.5.
  Eigen::VectorXd open = relaxed;
  open[0] = 0.65;
  EXPECT_NEAR(tracker.update(solver.project(pose_deg(-5, 2, 0), open), t += 0.04).weights[0], 0.5, 1e-3);
  open[0] = 1.0;
  EXPECT_NEAR(tracker.update(solver.project(pose_deg(0, 0, 0), open), t += 0.04).weights[0], 1.0, 1e-3);
}

TEST(ExpressionTracker, LostFaceRelaxesToNeutralWithoutAJump) {
  const BlendshapeRig rig = test::toy_rig();
  ExpressionTrackerOptions options = exact_options();
  options.calibration_frames = 0;
  options.relax_frames = 5;
  ExpressionTracker tracker(rig, options);
  Eigen::VectorXd w(6);
  w << 0.9, 0.0, 0.5, 0.5, 0.2, 0.0;
  const ExpressionFrame tracked = tracker.update(tracker.solver().project(pose_deg(0, 0, 0), w), 0.0);
  Eigen::VectorXd previous = tracked.weights;
  for (int f = 1; f <= 8; ++f) {
    const ExpressionFrame lost = tracker.update_lost(f * 0.04);
    EXPECT_FALSE(lost.tracked);
    // Each frame falls by at most 1/relax_frames of the last tracked value, never below 0.
    EXPECT_LE((previous - lost.weights).maxCoeff(), tracked.weights.maxCoeff() / 5 + 1e-12);
    EXPECT_GE(lost.weights.minCoeff(), 0.0);
    EXPECT_LE((lost.weights - previous).maxCoeff(), 1e-12);                               // only relaxes
    EXPECT_LT(rotation_difference_deg(lost.pose.rotation, tracked.pose.rotation), 1e-9);  // pose held
    previous = lost.weights;
  }
  EXPECT_EQ(previous.cwiseAbs().maxCoeff(), 0.0);
  // The face comes back: tracking resumes.
  const ExpressionFrame back = tracker.update(tracker.solver().project(pose_deg(5, 0, 0), w), 0.5);
  EXPECT_TRUE(back.tracked);
  EXPECT_NEAR(back.weights[0], 0.9, 1e-3);
}

TEST(ExpressionTracker, WeightsFilterStartsFromTheRelaxedState) {
  const BlendshapeRig rig = test::toy_rig();
  ExpressionTrackerOptions options = exact_options();
  options.calibration_frames = 0;
  options.weights_filter = OneEuroParams{1.0, 0.0, 1.0};
  ExpressionTracker tracker(rig, options);
  Eigen::VectorXd w = Eigen::VectorXd::Zero(6);
  w[0] = 1.0;
  tracker.update(tracker.solver().project(HeadPose{}, Eigen::VectorXd::Zero(6)), 0.0);
  for (int f = 1; f <= 6; ++f) tracker.update_lost(f / 30.0);
  // After the loss the filter continues from 0: the weight rises, it does not jump to 1.
  const double first = tracker.update(tracker.solver().project(HeadPose{}, w), 7 / 30.0).weights[0];
  EXPECT_GT(first, 0.0);
  EXPECT_LT(first, 0.5);
}

TEST(ExpressionTracker, NonFiniteLandmarksAreAClearError) {
  ExpressionTrackerOptions options;
  options.landmark_filter = OneEuroParams{};
  ExpressionTracker tracker(test::toy_rig(), options);
  PixelLandmarks u = tracker.solver().project(HeadPose{}, Eigen::VectorXd::Zero(6));
  u(30, 0) = std::nan("");
  try {
    tracker.update(u, 0.0);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("landmark 30"), std::string::npos) << e.what();
  }
  BlendshapeRig bare = test::toy_rig();
  bare.neutral.features.resize(10);
  EXPECT_THROW(ExpressionTracker(bare, options), std::invalid_argument);
}

TEST(Blink, EyeAspectRatioAndWinkAsymmetry) {
  EXPECT_NEAR(eye_aspect_ratio(eyes(0.3, 0.2), false), 0.3, 1e-12);
  EXPECT_NEAR(eye_aspect_ratio(eyes(0.3, 0.2), true), 0.2, 1e-12);
  BlinkEstimator blink;
  blink.calibrate({eyes(0.30, 0.32), eyes(0.31, 0.31), eyes(0.29, 0.33)});
  EXPECT_NEAR(blink.open_ear(false), 0.30, 1e-12);
  EXPECT_NEAR(blink.open_ear(true), 0.32, 1e-12);
  const BlinkWeights open = blink.estimate(eyes(0.30, 0.32));
  EXPECT_NEAR(open.left, 0.0, 1e-9);
  EXPECT_NEAR(open.right, 0.0, 1e-9);
  const BlinkWeights closed = blink.estimate(eyes(0.02, 0.02));
  EXPECT_GT(closed.left, 0.99);
  EXPECT_GT(closed.right, 0.99);
  // A wink (left eye shut, right open) stays asymmetric.
  const BlinkWeights wink = blink.estimate(eyes(0.30, 0.03));
  EXPECT_GT(wink.left, 0.9);
  EXPECT_LT(wink.right, 0.1);
  // A small difference (noise) is averaged away.
  const BlinkWeights noisy = blink.estimate(eyes(0.295, 0.32));
  EXPECT_NEAR(noisy.left, noisy.right, 1e-12);
  EXPECT_THROW(blink.calibrate({}), std::invalid_argument);
}

TEST(Blink, YawForeshorteningIsCompensated) {
  BlinkEstimator blink;
  blink.calibrate({eyes(0.3, 0.3)});
  // At 40 degrees yaw the eye looks narrower, so its raw EAR rises; corrected, it is still open.
  const double c = std::cos(40 * 3.14159265358979323846 / 180);
  const BlinkWeights b = blink.estimate(eyes(0.3 / c, 0.3 / c), pose_deg(40, 0, 0));
  EXPECT_NEAR(b.left, 0.0, 1e-9);
  EXPECT_NEAR(blink.corrected_ear(eyes(0.3 / c, 0.3 / c), pose_deg(40, 0, 0), true), 0.3, 1e-9);
}

TEST(Arkit, NamesAndIctMapping) {
  ASSERT_EQ(arkit_names().size(), 52u);
  EXPECT_EQ(arkit_names()[0], "eyeBlinkLeft");
  EXPECT_EQ(arkit_names()[51], "tongueOut");
  EXPECT_EQ(live_link_column(17), "JawOpen");
  EXPECT_THROW(live_link_column(52), std::out_of_range);
  EXPECT_EQ(arkit_from_ict("eyeBlink_L"), "eyeBlinkLeft");
  EXPECT_EQ(arkit_from_ict("mouthSmile_R"), "mouthSmileRight");
  EXPECT_EQ(arkit_from_ict("browInnerUp_R"), "browInnerUp");
  EXPECT_EQ(arkit_from_ict("cheekPuff_L"), "cheekPuff");
  EXPECT_EQ(arkit_from_ict("jawOpen"), "jawOpen");
  EXPECT_EQ(arkit_from_ict("cheekRaiser_L"), "");
  EXPECT_EQ(arkit_from_ict("PupilDilate_R"), "");
  // Every ARKit name but tongueOut is reached from ICT's names.
  const std::vector<std::string> ict = {"browInnerUp_L", "browInnerUp_R", "eyeBlink_L", "jawOpen",
                                        "cheekRaiser_L"};
  Eigen::VectorXd w(5);
  w << 0.8, 0.2, 0.7, 0.4, 1.0;
  const ArkitWeights a = to_arkit(ict, w);
  EXPECT_NEAR(a[static_cast<std::size_t>(arkit_index("browInnerUp"))], 0.5, 1e-12);
  EXPECT_NEAR(a[static_cast<std::size_t>(arkit_index("eyeBlinkLeft"))], 0.7, 1e-12);
  EXPECT_NEAR(a[static_cast<std::size_t>(arkit_index("jawOpen"))], 0.4, 1e-12);
  EXPECT_THROW(to_arkit(ict, Eigen::VectorXd::Zero(2)), std::invalid_argument);
}

TEST(LiveLinkCsv, LayoutFlushAndErrors) {
  const std::string dir = test::scratch_dir("weights_csv");
  const std::string path = dir + "/take.csv";
  {
    LiveLinkCsvWriter writer(path, 30.0);
    ArkitWeights w{};
    w[17] = 0.5;
    w[0] = 2.0;  // clamped
    writer.write(0, w, 0.1, -0.2, 0.05);
    // Flushed per row: readable before the writer closes.
    std::ifstream early(path);
    std::string header, row;
    std::getline(early, header);
    std::getline(early, row);
    EXPECT_FALSE(row.empty());
    writer.write(45, w, 0, 0, 0);
  }
  std::ifstream in(path);
  std::string header, row0, row1;
  std::getline(in, header);
  std::getline(in, row0);
  std::getline(in, row1);
  auto split = [](const std::string& s) {
    std::vector<std::string> out;
    std::stringstream ss(s);
    for (std::string cell; std::getline(ss, cell, ',');) out.push_back(cell);
    return out;
  };
  const auto h = split(header), r0 = split(row0), r1 = split(row1);
  ASSERT_EQ(h.size(), 57u);  // Timecode, BlendShapeCount, 52 shapes, 3 head angles
  EXPECT_EQ(h[0], "Timecode");
  EXPECT_EQ(h[1], "BlendShapeCount");
  EXPECT_EQ(h[2], "EyeBlinkLeft");
  EXPECT_EQ(h[53], "TongueOut");
  EXPECT_EQ(h[54], "HeadYaw");
  EXPECT_EQ(h[56], "HeadRoll");
  ASSERT_EQ(r0.size(), 57u);
  EXPECT_EQ(r0[0], "00:00:00:00.000");
  EXPECT_EQ(r0[1], "55");
  EXPECT_EQ(std::stod(r0[2]), 1.0);
  EXPECT_EQ(std::stod(r0[2 + 17]), 0.5);
  EXPECT_NEAR(std::stod(r0[55]), -0.2, 1e-9);
  EXPECT_EQ(r1[0], "00:00:01:15.000");
  EXPECT_EQ(live_link_timecode(30 * 3661 + 7, 30.0), "01:01:01:07.000");

  LiveLinkCsvWriter full(dir + "/full.csv", 60.0, true);
  EXPECT_EQ(full.value_columns(), 61);
  try {
    LiveLinkCsvWriter bad(dir + "/no/such/folder/take.csv");
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no/such/folder/take.csv"), std::string::npos) << e.what();
  }
  EXPECT_THROW(LiveLinkCsvWriter(dir + "/x.csv", 0.0), std::invalid_argument);
  std::filesystem::remove_all(dir);
}

TEST(ExpressionTracker, LostBeforeAnyFaceStaysNeutral) {
  // A tracker that never saw the face: lost frames give neutral weights, no crash, no NaN.
  const BlendshapeRig rig = test::toy_rig();
  ExpressionTracker tracker(rig, exact_options());
  for (int f = 0; f < 3; ++f) {
    const ExpressionFrame lost = tracker.update_lost(f * 0.04);
    EXPECT_FALSE(lost.tracked);
    ASSERT_EQ(lost.weights.size(), tracker.solver().expression_count());
    EXPECT_EQ(lost.weights.cwiseAbs().maxCoeff(), 0.0);
    EXPECT_TRUE(lost.pose.rotation.allFinite());
  }
}

TEST(Blink, ImageOpennessTellsAWinkTheLidPointsMissed) {
  // The lid points of both eyes stay open (as the trackers place them on a wink), the image shows
  // the left eye closed: with the openness the blink is asymmetric, without it it is not.
  BlinkEstimator blink;
  const PixelLandmarks open = eyes(0.3, 0.3);
  blink.calibrate({open}, {}, {EyeOpenness{0.4, 0.4}});
  const EyeOpenness wink{0.06, 0.38};
  const BlinkWeights with = blink.estimate(eyes(0.27, 0.27), HeadPose{}, &wink);
  const BlinkWeights without = blink.estimate(eyes(0.27, 0.27), HeadPose{});
  EXPECT_GT(with.left - with.right, 0.5);
  EXPECT_LT(std::abs(without.left - without.right), 1e-9);
  EXPECT_LE(with.left, 1.0);
  // Uncalibrated openness is ignored (the EAR alone decides).
  BlinkEstimator plain;
  plain.calibrate({open});
  const BlinkWeights ignored = plain.estimate(eyes(0.27, 0.27), HeadPose{}, &wink);
  EXPECT_LT(std::abs(ignored.left - ignored.right), 1e-9);
}

TEST(Blink, ImageOpennessNearTheCalibratedValueReadsOpen) {
  // An open eye's image openness dips a little (gaze down, small turns): down to open_image_fraction
  // of its calibrated value it stays open, below that the closure rises linearly to 1 at
  // closed_image_fraction.
  BlinkOptions options;
  options.open_image_fraction = 0.75;
  options.closed_image_fraction = 0.15;
  BlinkEstimator blink(options);
  const PixelLandmarks open = eyes(0.3, 0.3);
  blink.calibrate({open}, {}, {EyeOpenness{1.0, 1.0}});
  const EyeOpenness dipped{0.8, 0.76};
  const BlinkWeights steady = blink.estimate(open, HeadPose{}, &dipped);
  EXPECT_EQ(steady.left, 0.0);
  EXPECT_EQ(steady.right, 0.0);
  // Far apart (a wink), so the eyes are not averaged: closure (0.75 - seen) / (0.75 - 0.15).
  const EyeOpenness wink{0.1, 0.6};
  const BlinkWeights w = blink.estimate(open, HeadPose{}, &wink);
  EXPECT_NEAR(w.left, 1.0, 1e-12);
  EXPECT_NEAR(w.right, 0.25, 1e-12);
  // With the fractions at 1 and 0 the plain linear map is back: 0.6 of open is 0.4 closed.
  options.open_image_fraction = 1.0;
  options.closed_image_fraction = 0.0;
  BlinkEstimator linear(options);
  linear.calibrate({open}, {}, {EyeOpenness{1.0, 1.0}});
  EXPECT_NEAR(linear.estimate(open, HeadPose{}, &wink).right, 0.4, 1e-12);
  options.closed_image_fraction = 1.0;  // not below the open fraction
  EXPECT_THROW(BlinkEstimator{options}, std::invalid_argument);
}

TEST(Blink, ImageOpennessOfTinyEyesFadesOut) {
  // The same wink seen with 30 px eyes, scaled to 14 px (half trusted) and 9 px (not trusted: the lid
  // points alone decide, and they say open).
  BlinkEstimator blink;
  const EyeOpenness wink{0.0, 1.0};
  for (const auto& [scale, expected] :
       {std::pair{1.0, 1.0}, std::pair{14.0 / 30, 0.5}, std::pair{0.3, 0.0}}) {
    const PixelLandmarks open = eyes(0.3, 0.3) * scale;
    blink.calibrate({open}, {}, {EyeOpenness{1.0, 1.0}});
    const BlinkWeights w = blink.estimate(open, HeadPose{}, &wink);
    EXPECT_NEAR(w.left, expected, 1e-9) << "scale " << scale;
    EXPECT_EQ(w.right, 0.0) << "scale " << scale;
  }
  BlinkOptions bad;
  bad.image_min_eye_px = bad.image_full_eye_px;
  EXPECT_THROW(BlinkEstimator{bad}, std::invalid_argument);
}
