// RigRenderer's CPU rasterizer (RenderBackend::cpu, the default) against the GL path (llvmpipe): the same
// rig, weights and poses give the same picture up to rasterization details (edge pixels, band anti-aliasing,
// mip selection).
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
#include <cstdio>
#include <cstdlib>
#include <string>

using namespace toonface;

namespace {

HeadlessGlContext& context() { return test::gl_context(); }
using test::foreground;

struct Comparison {
  double mean_abs = 0;        // per channel, 0..255
  double far_fraction = 0;    // pixels whose largest channel difference exceeds 48
  double silhouette_iou = 0;  // foreground masks
};

Comparison compare(const cv::Mat& a, const cv::Mat& b, const cv::Vec3b& background) {
  Comparison c;
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  const cv::Scalar mean = cv::mean(diff);
  c.mean_abs = (mean[0] + mean[1] + mean[2]) / 3;
  std::vector<cv::Mat> channels;
  cv::split(diff, channels);
  cv::Mat largest = cv::max(channels[0], cv::max(channels[1], channels[2]));
  c.far_fraction = cv::countNonZero(largest > 48) / double(largest.total());
  const cv::Mat fa = foreground(a, background), fb = foreground(b, background);
  c.silhouette_iou = cv::countNonZero(fa & fb) / std::max(1.0, double(cv::countNonZero(fa | fb)));
  if (const char* dir = std::getenv("TOONFACE_RENDER_COMPARE"); dir && *dir)
    std::printf("mean abs %.3f, far %.5f, silhouette IoU %.4f\n", c.mean_abs, c.far_fraction,
                c.silhouette_iou);
  return c;
}

// Writes a | b | 4x difference when TOONFACE_RENDER_COMPARE names a folder (to look at them).
void maybe_save(const std::string& name, const cv::Mat& a, const cv::Mat& b) {
  const char* dir = std::getenv("TOONFACE_RENDER_COMPARE");
  if (!dir || !*dir) return;
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  diff *= 4;
  cv::Mat row;
  cv::hconcat(std::vector<cv::Mat>{a, b, diff}, row);
  cv::imwrite(std::string(dir) + "/" + name + ".png", row);
}

RenderOptions with_backend(RenderBackend backend) {
  RenderOptions options;
  options.backend = backend;
  return options;
}

}  // namespace

TEST(CpuBackend, IsTheDefaultUnlessTheEnvironmentSaysGl) {
  const char* saved = std::getenv("TOONFACE_RENDER_BACKEND");
  const std::string keep = saved ? saved : "";
  unsetenv("TOONFACE_RENDER_BACKEND");
  EXPECT_EQ(RenderOptions{}.backend, RenderBackend::cpu);
  setenv("TOONFACE_RENDER_BACKEND", "gl", 1);
  EXPECT_EQ(RenderOptions{}.backend, RenderBackend::gl);
  setenv("TOONFACE_RENDER_BACKEND", "vulkan", 1);
  EXPECT_THROW(default_render_backend(), std::invalid_argument);
  if (saved)
    setenv("TOONFACE_RENDER_BACKEND", keep.c_str(), 1);
  else
    unsetenv("TOONFACE_RENDER_BACKEND");
}

TEST(CpuBackend, SphereMatchesTheGlPath) {
  const BlendshapeRig rig = test::sphere_rig();
  RigRenderer cpu(context(), rig, with_backend(RenderBackend::cpu));
  RigRenderer gl(context(), rig, with_backend(RenderBackend::gl));
  const RenderPose poses[] = {{}, {0.6, -0.3, 0.2}, {-0.4, 0.4, -0.5, Eigen::Vector3d(0.1, -0.05, 0.2)}};
  int k = 0;
  for (const RenderPose& pose : poses)
    for (double jaw : {0.0, 0.8}) {
      const Eigen::VectorXd w = Eigen::VectorXd::Constant(1, jaw);
      const cv::Mat a = cpu.render(w, pose), b = gl.render(w, pose);
      maybe_save("sphere-" + std::to_string(k++), a, b);
      const Comparison c = compare(a, b, cpu.options().background);
      EXPECT_LT(c.mean_abs, 0.25) << "pose " << k;
      EXPECT_LT(c.far_fraction, 0.001) << "pose " << k;
      EXPECT_GT(c.silhouette_iou, 0.99) << "pose " << k;
    }
}

TEST(CpuBackend, TexturedSphereMatchesTheGlPath) {
  const BlendshapeRig rig = test::sphere_rig(3, true);
  RigRenderer cpu(context(), rig, with_backend(RenderBackend::cpu));
  RigRenderer gl(context(), rig, with_backend(RenderBackend::gl));
  EXPECT_TRUE(cpu.textured());
  const Eigen::VectorXd w = Eigen::VectorXd::Zero(rig.expressions.size());
  for (const RenderPose& pose : {RenderPose{}, RenderPose{0.3, 0.2, 0.1}}) {
    const cv::Mat a = cpu.render(w, pose), b = gl.render(w, pose);
    maybe_save("textured-" + std::to_string(pose.yaw), a, b);
    const Comparison c = compare(a, b, cpu.options().background);
    EXPECT_LT(c.mean_abs, 1.5);
    EXPECT_LT(c.far_fraction, 0.01);
  }
}

TEST(CpuBackend, NearPlaneClipsLikeGl) {
  // The head pushed towards the camera until it crosses the near plane: both paths cut it open.
  const BlendshapeRig rig = test::sphere_rig();
  RigRenderer cpu(context(), rig, with_backend(RenderBackend::cpu));
  RigRenderer gl(context(), rig, with_backend(RenderBackend::gl));
  const RenderPose pose{0.2, 0.1, 0, Eigen::Vector3d(0, 0, 2.3)};
  const Eigen::VectorXd w = Eigen::VectorXd::Zero(1);
  const cv::Mat a = cpu.render(w, pose), b = gl.render(w, pose);
  maybe_save("near", a, b);
  const Comparison c = compare(a, b, cpu.options().background);
  EXPECT_LT(c.mean_abs, 2.0);
  EXPECT_GT(c.silhouette_iou, 0.97);
}

TEST(CpuBackend, JeelizBoyMatchesTheGlPath) {
  TOONFACE_REQUIRE_DATA("meshes/jeeliz/boy/base.obj");
  const BlendshapeRig boy = load_jeeliz_set(test::data_file("meshes/jeeliz/boy"));
  RigRenderer cpu(context(), boy, with_backend(RenderBackend::cpu));
  RigRenderer gl(context(), boy, with_backend(RenderBackend::gl));
  // Both learn the same hidden pieces from their own probes.
  EXPECT_EQ(cpu.hidden_part_count(), gl.hidden_part_count());
  std::srand(11);
  Eigen::VectorXd w(boy.expressions.size());
  for (int trial = 0; trial < 6; ++trial) {
    for (Eigen::Index i = 0; i < w.size(); ++i) {
      const double r = std::rand() / double(RAND_MAX);
      w[i] = r < 0.6 ? 0.0 : (r - 0.6) / 0.4 * (trial % 2 == 0 ? 1.0 : 0.3);
    }
    const RenderPose pose{0.5 * std::sin(trial), 0.3 * std::cos(trial), 0.2 * std::sin(2.0 * trial)};
    const cv::Mat a = cpu.render(w, pose), b = gl.render(w, pose);
    maybe_save("boy-" + std::to_string(trial), a, b);
    const Comparison c = compare(a, b, cpu.options().background);
    EXPECT_LT(c.mean_abs, 0.5) << "trial " << trial;
    EXPECT_LT(c.far_fraction, 0.001) << "trial " << trial;
    EXPECT_GT(c.silhouette_iou, 0.99) << "trial " << trial;
    EXPECT_EQ(cpu.last_timings().triangles_drawn, gl.last_timings().triangles_drawn) << "trial " << trial;
  }
}

TEST(CpuBackend, BandsOnTwoThreadsGiveTheSamePixelsAsOne) {
  const BlendshapeRig rig = test::sphere_rig(3, true);
  RenderOptions one = with_backend(RenderBackend::cpu), two = one;
  one.cpu_threads = 1;
  two.cpu_threads = 2;
  RigRenderer a(context(), rig, one), b(context(), rig, two);
  for (const RenderPose& pose : {RenderPose{}, RenderPose{0.4, -0.2, 0.3, Eigen::Vector3d(0.05, 0.1, 0)}}) {
    const Eigen::VectorXd w = Eigen::VectorXd::Constant(1, 0.5);
    cv::Mat diff;
    cv::absdiff(a.render(w, pose), b.render(w, pose), diff);
    EXPECT_EQ(cv::countNonZero(diff.reshape(1)), 0);
  }
  RenderOptions none = one;
  none.cpu_threads = 0;
  EXPECT_THROW(RigRenderer(context(), rig, none), std::invalid_argument);
}
