// RigRenderer on the headless EGL context: silhouettes, weights, poses, textures, overlays, errors.
#include <render/gl_context.h>
#include <render/rig_renderer.h>

#include "render_helpers.h"
#include "test_data.h"
#include "test_rigs.h"

#include <avatar/rig.h>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <memory>

using namespace toonface;

namespace {

HeadlessGlContext& context() { return test::gl_context(); }
using test::foreground;

cv::Point2d centroid(const cv::Mat& mask) {
  cv::Moments m = cv::moments(mask, true);
  return {m.m10 / m.m00, m.m01 / m.m00};
}

double mean_abs_difference(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  cv::Scalar s = cv::mean(diff);
  return (s[0] + s[1] + s[2]) / 3;
}

Eigen::VectorXd weights(double jaw) { return Eigen::VectorXd::Constant(1, jaw); }

}  // namespace

TEST(RigRenderer, DrawsTheSilhouetteFramedInTheMiddle) {
  RenderOptions options;
  RigRenderer renderer(context(), test::sphere_rig(), options);
  cv::Mat image = renderer.render(weights(0));
  ASSERT_EQ(image.type(), CV_8UC3);
  ASSERT_EQ(image.cols, options.width);
  ASSERT_EQ(image.rows, options.height);
  cv::Mat mask = foreground(image, options.background);
  const double fraction = cv::countNonZero(mask) / double(mask.total());
  // The head fills most of the height: a disc of diameter ~0.8 h covers ~0.38 of a 4:3 frame.
  EXPECT_GT(fraction, 0.2);
  EXPECT_LT(fraction, 0.6);
  cv::Rect box = cv::boundingRect(mask);
  EXPECT_NEAR(box.x + box.width / 2.0, options.width / 2.0, 0.05 * options.width);
  EXPECT_GT(box.height, 0.6 * options.height);
  EXPECT_LT(box.height, options.height);
  // The corners stay background.
  EXPECT_EQ(mask.at<uchar>(0, 0), 0);
  EXPECT_EQ(mask.at<uchar>(options.height - 1, options.width - 1), 0);
}

TEST(RigRenderer, OutlineDarkensTheSilhouetteEdge) {
  RenderOptions with_outline, without_outline;
  without_outline.outline = false;
  RigRenderer a(context(), test::sphere_rig(), with_outline);
  RigRenderer b(context(), test::sphere_rig(), without_outline);
  cv::Mat inked = a.render(weights(0)), plain = b.render(weights(0));
  cv::Mat gray_inked, gray_plain;
  cv::cvtColor(inked, gray_inked, cv::COLOR_BGR2GRAY);
  cv::cvtColor(plain, gray_plain, cv::COLOR_BGR2GRAY);
  // Ink is dark: many more dark pixels with the outline, and the silhouette grows by the line width.
  EXPECT_GT(cv::countNonZero(gray_inked < 60), cv::countNonZero(gray_plain < 60) + 500);
  EXPECT_GT(cv::countNonZero(foreground(inked, with_outline.background)),
            cv::countNonZero(foreground(plain, without_outline.background)));
}

TEST(RigRenderer, ImageChangesWithTheWeightsAndOnlyThen) {
  RigRenderer renderer(context(), test::sphere_rig());
  cv::Mat neutral = renderer.render(weights(0));
  cv::Mat again = renderer.render(weights(0));
  EXPECT_EQ(mean_abs_difference(neutral, again), 0.0);
  cv::Mat open = renderer.render(weights(1));
  EXPECT_GT(mean_abs_difference(neutral, open), 2.0);
  // The jaw pulls the lower half down: the silhouette extends lower, the top stays put.
  cv::Rect box_neutral = cv::boundingRect(foreground(neutral, renderer.options().background));
  cv::Rect box_open = cv::boundingRect(foreground(open, renderer.options().background));
  EXPECT_GT(box_open.br().y, box_neutral.br().y + 10);
  EXPECT_NEAR(box_open.y, box_neutral.y, 2);
  // Back to the same weights: the same pixels as the first time.
  cv::Mat back = renderer.render(weights(0));
  EXPECT_EQ(mean_abs_difference(neutral, back), 0.0);
}

TEST(RigRenderer, PoseMovesAndTurnsTheHead) {
  RigRenderer renderer(context(), test::sphere_rig());
  const cv::Vec3b bg = renderer.options().background;
  cv::Point2d c0 = centroid(foreground(renderer.render(weights(0)), bg));

  RenderPose right;
  right.translation = {0.2, 0, 0};  // a fifth of the head's height to the right
  cv::Point2d c1 = centroid(foreground(renderer.render(weights(0), right), bg));
  EXPECT_GT(c1.x, c0.x + 20);
  EXPECT_NEAR(c1.y, c0.y, 2);

  RenderPose up;
  up.translation = {0, 0.2, 0};
  cv::Point2d c2 = centroid(foreground(renderer.render(weights(0), up), bg));
  EXPECT_LT(c2.y, c0.y - 20);

  RenderPose closer;
  closer.translation = {0, 0, 0.5};
  EXPECT_GT(cv::countNonZero(foreground(renderer.render(weights(0), closer), bg)),
            1.3 * cv::countNonZero(foreground(renderer.render(weights(0)), bg)));

  // Yaw turns the nose: it sticks out of the silhouette on the side it turns to.
  RenderPose turned;
  turned.yaw = 1.2;
  cv::Mat front = renderer.render(weights(0));
  cv::Mat side = renderer.render(weights(0), turned);
  EXPECT_GT(mean_abs_difference(front, side), 2.0);
  cv::Rect box_front = cv::boundingRect(foreground(front, bg));
  cv::Rect box_side = cv::boundingRect(foreground(side, bg));
  EXPECT_GT(box_side.br().x, box_front.br().x + 5);  // the nose pokes out to the viewer's right
  EXPECT_GT(box_side.width, box_front.width + 10);
}

TEST(RigRenderer, RotationMatrixFollowsTheDocumentedConvention) {
  RenderPose yaw;
  yaw.yaw = M_PI / 2;
  EXPECT_TRUE((rotation_matrix(yaw) * Eigen::Vector3d::UnitZ()).isApprox(Eigen::Vector3d::UnitX(), 1e-12));
  RenderPose pitch;
  pitch.pitch = M_PI / 2;
  EXPECT_TRUE((rotation_matrix(pitch) * Eigen::Vector3d::UnitZ()).isApprox(-Eigen::Vector3d::UnitY(), 1e-12));
  RenderPose roll;
  roll.roll = M_PI / 2;
  EXPECT_TRUE((rotation_matrix(roll) * Eigen::Vector3d::UnitY()).isApprox(-Eigen::Vector3d::UnitX(), 1e-12));
}

TEST(RigRenderer, SamplesTheTexture) {
  RenderOptions options;
  options.outline = false;
  RigRenderer renderer(context(), test::sphere_rig(3, true), options);
  EXPECT_TRUE(renderer.textured());
  cv::Mat image = renderer.render(weights(0));
  // Viewer's left half red, right half blue (BGR).
  cv::Vec3b left = image.at<cv::Vec3b>(options.height / 2, options.width / 2 - 40);
  cv::Vec3b right = image.at<cv::Vec3b>(options.height / 2, options.width / 2 + 40);
  EXPECT_GT(left[2], left[0] + 80) << left;
  EXPECT_GT(right[0], right[2] + 80) << right;

  RigRenderer untextured(context(), test::sphere_rig(3, false), options);
  EXPECT_FALSE(untextured.textured());
}

TEST(RigRenderer, OverlayDrawsTheInsetAndText) {
  RigRenderer renderer(context(), test::sphere_rig());
  cv::Mat plain = renderer.render(weights(0));
  RenderOverlay overlay;
  overlay.camera = cv::Mat(300, 400, CV_8UC3, cv::Scalar(0, 0, 255));
  for (int i = 0; i < 68; ++i) overlay.landmarks.emplace_back(150.f + i, 150.f + 0.5f * i);
  overlay.text = {"fps 200", "latency 4.0 ms"};
  cv::Mat with = renderer.render(weights(0), {}, overlay);
  // Bottom-right corner now shows the (red) camera frame; the top-left band holds text.
  cv::Vec3b corner = with.at<cv::Vec3b>(with.rows - 10, with.cols - 10);
  EXPECT_GT(corner[2], 200);
  EXPECT_LT(corner[0], 60);
  EXPECT_GT(mean_abs_difference(plain(cv::Rect(0, 0, 80, 30)), with(cv::Rect(0, 0, 80, 30))), 10.0);
  // The head in the middle is untouched.
  cv::Rect middle(150, 100, 100, 100);
  EXPECT_EQ(mean_abs_difference(plain(middle), with(middle)), 0.0);
}

TEST(RigRenderer, RejectsWrongInput) {
  RigRenderer renderer(context(), test::sphere_rig());
  EXPECT_THROW(renderer.render(Eigen::VectorXd::Zero(3)), std::invalid_argument);
  EXPECT_THROW(renderer.render(weights(NAN)), std::invalid_argument);
  RenderPose bad;
  bad.yaw = INFINITY;
  EXPECT_THROW(renderer.render(weights(0), bad), std::invalid_argument);

  BlendshapeRig empty;
  empty.name = "empty";
  EXPECT_THROW(RigRenderer(context(), empty), std::invalid_argument);
  BlendshapeRig broken = test::sphere_rig();
  broken.expressions.deltas[0] = Points::Zero(5, 3);
  EXPECT_THROW(RigRenderer(context(), broken), std::invalid_argument);
  RenderOptions tiny;
  tiny.width = 0;
  EXPECT_THROW(RigRenderer(context(), test::sphere_rig(), tiny), std::invalid_argument);
}

TEST(RigRenderer, OddSizesDraw) {
  RenderOptions options;
  options.width = 321;  // odd width: rows are not 4-byte aligned
  options.height = 241;
  RigRenderer renderer(context(), test::sphere_rig(), options);
  cv::Mat image = renderer.render(weights(0));
  EXPECT_EQ(image.size(), cv::Size(321, 241));
  EXPECT_GT(cv::countNonZero(foreground(image, options.background)), 0.2 * image.total());
}

TEST(RigRenderer, JeelizBoyIsTexturedAndOpensItsMouth) {
  TOONFACE_REQUIRE_DATA("meshes/jeeliz/boy/base.obj");
  BlendshapeRig boy = load_jeeliz_set(test::data_file("meshes/jeeliz/boy"));
  RigRenderer renderer(context(), boy);
  EXPECT_TRUE(renderer.textured());
  const int mouth = boy.expressions.find("mouthOpen");
  ASSERT_GE(mouth, 0);
  Eigen::VectorXd w = Eigen::VectorXd::Zero(boy.expressions.size());
  cv::Mat neutral = renderer.render(w);
  const cv::Vec3b bg = renderer.options().background;
  const double fraction = cv::countNonZero(foreground(neutral, bg)) / double(neutral.total());
  EXPECT_GT(fraction, 0.15);
  EXPECT_LT(fraction, 0.8);
  // The texture shows: the head is not a single colour.
  cv::Scalar mean, stddev;
  cv::meanStdDev(neutral, mean, stddev, foreground(neutral, bg));
  EXPECT_GT(stddev[0] + stddev[1] + stddev[2], 30);

  w[mouth] = 1;
  cv::Mat open = renderer.render(w);
  cv::Mat diff;
  cv::absdiff(neutral, open, diff);
  cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
  cv::Mat changed = diff > 40;
  ASSERT_GT(cv::countNonZero(changed), 200);
  // What changed is the mouth: in the lower part of the head, near the middle.
  cv::Rect head = cv::boundingRect(foreground(neutral, bg));
  cv::Point2d c = centroid(changed);
  EXPECT_GT(c.y, head.y + 0.45 * head.height);
  EXPECT_NEAR(c.x, head.x + head.width / 2.0, 0.15 * head.width);
}

namespace {

// A sphere head with a small ball inside (a hidden piece, like teeth) and one expression "reveal" that
// pushes the ball out through the front of the head, proportionally to its weight.
BlendshapeRig head_with_inner_ball() {
  BlendshapeRig rig = test::sphere_rig();
  rig.name = "test-inner-ball";
  const Mesh ball = test::icosphere(2);
  const Eigen::Index n0 = rig.neutral.positions.rows(), t0 = rig.neutral.triangles.rows();
  const Eigen::Index n1 = ball.positions.rows();
  rig.neutral.positions.conservativeResize(n0 + n1, 3);
  rig.neutral.positions.bottomRows(n1) = 3.0 * ball.positions;  // radius 3 inside radius 10
  rig.neutral.triangles.conservativeResize(t0 + ball.triangles.rows(), 3);
  rig.neutral.triangles.bottomRows(ball.triangles.rows()) = ball.triangles.array() + int(n0);
  for (auto& delta : rig.expressions.deltas)
    delta.conservativeResize(n0 + n1, 3), delta.bottomRows(n1).setZero();
  Points reveal = Points::Zero(n0 + n1, 3);
  reveal.bottomRows(n1).col(2).setConstant(16.0);  // ball centre to z = 16 at weight 1
  rig.expressions.names.push_back("reveal");
  rig.expressions.deltas.push_back(reveal);
  return rig;
}

int differing_pixels(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
  return cv::countNonZero(diff);
}

}  // namespace

TEST(RigRenderer, SkipsAHiddenPieceUntilAWeightRevealsIt) {
  const BlendshapeRig rig = head_with_inner_ball();
  RenderOptions all;
  all.skip_hidden_parts = false;
  RigRenderer skipping(context(), rig), full(context(), rig, all);
  EXPECT_EQ(skipping.part_count(), 2);
  ASSERT_EQ(skipping.hidden_part_count(), 1);
  EXPECT_EQ(full.hidden_part_count(), 0);
  const int head_triangles = int(test::sphere_rig().neutral.triangle_count());
  Eigen::VectorXd w = Eigen::VectorXd::Zero(rig.expressions.size());
  for (double reveal : {0.0, 0.1, 0.3, 0.6, 1.0}) {
    for (double jaw : {0.0, 0.5}) {
      w << jaw, reveal;
      const cv::Mat a = skipping.render(w), b = full.render(w);
      EXPECT_EQ(differing_pixels(a, b), 0) << "reveal " << reveal << " jaw " << jaw;
      if (reveal == 0.0) EXPECT_EQ(skipping.last_timings().triangles_drawn, head_triangles);
    }
  }
  w << 0.0, 1.0;
  skipping.render(w);
  EXPECT_EQ(skipping.last_timings().triangles_drawn, int(rig.neutral.triangle_count()));
  // Beyond the probed poses every piece is drawn.
  w << 0.0, 0.0;
  skipping.render(w, RenderPose{1.2, 0, 0});
  EXPECT_EQ(skipping.last_timings().triangles_drawn, int(rig.neutral.triangle_count()));
}

TEST(RigRenderer, JeelizBoyLooksTheSameWithHiddenPartsSkipped) {
  TOONFACE_REQUIRE_DATA("meshes/jeeliz/boy/base.obj");
  BlendshapeRig boy = load_jeeliz_set(test::data_file("meshes/jeeliz/boy"));
  RenderOptions all;
  all.skip_hidden_parts = false;
  RigRenderer skipping(context(), boy), full(context(), boy, all);
  EXPECT_GE(skipping.hidden_part_count(), 1);
  // Weights as a tracker gives them: most near zero, a few active, some mouth opening; a few poses.
  std::srand(7);
  Eigen::VectorXd w(boy.expressions.size());
  int fewer = 0;
  for (int trial = 0; trial < 12; ++trial) {
    for (Eigen::Index i = 0; i < w.size(); ++i) {
      const double r = std::rand() / double(RAND_MAX);
      w[i] = r < 0.6 ? 0.0 : (r - 0.6) / 0.4 * (trial % 3 == 0 ? 1.0 : 0.3);
    }
    const RenderPose pose{0.5 * std::sin(trial), 0.3 * std::cos(trial), 0.2 * std::sin(2.0 * trial)};
    const cv::Mat a = skipping.render(w, pose), b = full.render(w, pose);
    // Triangle order within the drawn pieces is the same, so the pixels are identical.
    EXPECT_EQ(differing_pixels(a, b), 0) << "trial " << trial;
    fewer += skipping.last_timings().triangles_drawn < full.last_timings().triangles_drawn;
  }
  w.setZero();
  skipping.render(w);
  full.render(w);
  EXPECT_LT(skipping.last_timings().triangles_drawn, 0.6 * full.last_timings().triangles_drawn);
  EXPECT_GE(fewer, 1);
}
