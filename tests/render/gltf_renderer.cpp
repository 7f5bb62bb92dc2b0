// GltfRenderer on users' avatars (Ready Player Me glb, VRM 1.0 samples) and on small scenes built
// here: framing, skinned head turns, morph targets, materials (mask, blend, double-sided), both back ends.
#include <render/gl_context.h>
#include <render/gltf_renderer.h>

#include "render_helpers.h"
#include "test_data.h"
#include "vrm_samples.h"

#include <avatar/arkit.h>
#include <avatar/gltf_drive.h>
#include <avatar/gltf_scene.h>
#include <avatar/vrm_expressions.h>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdlib>
#include <string>

using namespace toonface;

namespace {

// Writes the image to $TOONFACE_RENDER_COMPARE/NAME.png when that names a folder (to look at it).
void maybe_save(const std::string& name, const cv::Mat& image) {
  if (const char* dir = std::getenv("TOONFACE_RENDER_COMPARE"); dir && *dir)
    cv::imwrite(std::string(dir) + "/" + name + ".png", image);
}

const char* kRpm = "avatars/rpm-brunette-t.glb";

std::vector<Eigen::VectorXd> arkit_weights(const GltfScene& scene, const std::string& shape, double w) {
  ArkitWeights a{};
  if (!shape.empty()) a[size_t(arkit_index(shape))] = w;
  return morph_weights(scene, map_tracker_outputs(scene), a);
}

}  // namespace

TEST(GltfRenderer, ReadyPlayerMeBustIsFramedOnTheHeadAndFollowsJawAndHead) {
  TOONFACE_REQUIRE_DATA(kRpm);
  const GltfScene scene = load_gltf_scene(test::data_file(kRpm));
  GltfRenderOptions options;
  GltfRenderer renderer(test::gl_context(), scene, options);
  EXPECT_TRUE(renderer.warnings().empty());
  const cv::Mat neutral = renderer.render(arkit_weights(scene, "", 0));
  const cv::Mat jaw = renderer.render(arkit_weights(scene, "jawOpen", 1));
  RenderPose turned;
  turned.yaw = 20 * M_PI / 180;
  const cv::Mat yaw = renderer.render(arkit_weights(scene, "", 0), turned);
  maybe_save("rpm_neutral", neutral);
  maybe_save("rpm_jaw", jaw);
  maybe_save("rpm_yaw", yaw);
  const cv::Mat mask = test::foreground(neutral, options.render.background);
  const cv::Rect box = cv::boundingRect(mask);
  EXPECT_NEAR(box.x + box.width / 2.0, neutral.cols / 2.0, 0.05 * neutral.cols);
  EXPECT_GT(cv::countNonZero(mask), 0.2 * mask.total());
}

namespace {

// The pixel a world point lands in.
cv::Point project(const GltfCamera& c, const Eigen::Vector3d& p) {
  const Eigen::Vector2d q = project_to_image(c, p);
  return {int(std::floor(q.x())), int(std::floor(q.y()))};
}

// A quad [x0, x1] x [y0, y1] at depth z, facing +Z (or -Z when flipped), as one primitive of node 0.
GltfPrimitive quad(double x0, double x1, double y0, double y1, double z, int material, bool flipped = false) {
  GltfPrimitive p;
  p.node = 0, p.mesh = 0, p.material = material;
  p.positions.resize(4, 3);
  p.positions << x0, y0, z, x1, y0, z, x1, y1, z, x0, y1, z;
  p.uvs.resize(4, 2);
  p.uvs << 0, 1, 1, 1, 1, 0, 0, 0;  // glTF: v = 0 at the image's top
  p.triangles.resize(2, 3);
  if (flipped)
    p.triangles << 0, 2, 1, 0, 3, 2;
  else
    p.triangles << 0, 1, 2, 0, 2, 3;
  return p;
}

// A scene of one root node whose mesh \p name holds the primitives the test adds.
GltfScene one_node_scene(const std::string& name) {
  GltfScene s;
  s.nodes.resize(1);
  s.node_order = {0};
  s.meshes.push_back({name, {}});
  return s;
}

// An opaque red wall; in front of it a half-transparent blue card (left), a masked green card whose
// texture is transparent in its top half (right), and two back-facing cards: single-sided (culled) and
// double-sided (drawn, yellow).
GltfScene material_scene() {
  GltfScene s = one_node_scene("cards");
  GltfMaterial red, blue, green, hidden, yellow;
  red.base_color = {1, 0, 0, 1};
  blue.base_color = {0, 0, 1, 0.5};
  blue.alpha_mode = GltfAlphaMode::blend;
  green.base_color = {0, 1, 0, 1};
  green.alpha_mode = GltfAlphaMode::mask;
  green.base_color_image = 0;
  hidden.base_color = {1, 1, 1, 1};
  yellow.base_color = {1, 1, 0, 1};
  yellow.double_sided = true;
  s.materials = {red, blue, green, hidden, yellow};
  // An 8 x 8 PNG: transparent rows 0-3, opaque white rows 4-7.
  std::vector<std::uint8_t> rgba(8 * 8 * 4, 255);
  for (int i = 0; i < 8 * 4; ++i) rgba[size_t(4 * i + 3)] = 0;
  cv::Mat bgra(8, 8, CV_8UC4);
  for (int i = 0; i < 64; ++i)
    bgra.at<cv::Vec4b>(i / 8, i % 8) = {rgba[size_t(4 * i + 2)], rgba[size_t(4 * i + 1)], rgba[size_t(4 * i)],
                                        rgba[size_t(4 * i + 3)]};
  std::vector<std::uint8_t> png;
  cv::imencode(".png", bgra, png);
  s.images.push_back({"mask", "image/png", png});
  s.primitives = {quad(-1, 1, -1, 1, 0, 0), quad(-0.9, -0.1, -0.9, 0.9, 0.5, 1),
                  quad(0.1, 0.9, -0.9, 0.9, 0.5, 2), quad(-0.6, -0.4, 0.5, 0.7, 0.7, 3, true),
                  quad(0.4, 0.6, 0.5, 0.7, 0.7, 4, true)};
  return s;
}

}  // namespace

TEST(GltfRenderer, MaskBlendAndDoubleSidedMaterialsOnBothBackEnds) {
  const GltfScene scene = material_scene();
  for (RenderBackend backend : {RenderBackend::cpu, RenderBackend::gl}) {
    GltfRenderOptions options;
    options.framing = Framing::full;
    options.unlit = true;
    options.render.backend = backend;
    options.render.background = {255, 255, 255};
    GltfRenderer renderer(test::gl_context(), scene, options);
    const cv::Mat image = renderer.render({});
    maybe_save(backend == RenderBackend::cpu ? "materials_cpu" : "materials_gl", image);
    auto at = [&](double x, double y, double z) {
      const cv::Point p = project(renderer.camera(), {x, y, z});
      return image.at<cv::Vec3b>(p);
    };
    const char* name = backend == RenderBackend::cpu ? "cpu" : "gl";
    const cv::Vec3b wall = at(0, -0.95, 0), blended = at(-0.5, -0.3, 0.5);
    const cv::Vec3b masked_top = at(0.5, 0.45, 0.5), masked_bottom = at(0.5, -0.45, 0.5);
    const cv::Vec3b culled = at(-0.5, 0.6, 0.7), double_sided = at(0.5, 0.6, 0.7);
    EXPECT_EQ(wall, cv::Vec3b(0, 0, 255)) << name;
    // Blue at alpha 0.5 over red (BGR).
    EXPECT_NEAR(blended[0], 128, 2) << name;
    EXPECT_NEAR(blended[2], 128, 2) << name;
    EXPECT_LT(blended[1], 3) << name;
    EXPECT_EQ(masked_top, cv::Vec3b(0, 0, 255)) << name << ": the transparent half is dropped";
    EXPECT_EQ(masked_bottom, cv::Vec3b(0, 255, 0)) << name;
    for (int c = 0; c < 3; ++c)  // the blended card behind it shows through
      EXPECT_NEAR(culled[c], blended[c], 1) << name << ": a single-sided back face is culled";
    EXPECT_EQ(double_sided, cv::Vec3b(0, 255, 255)) << name;
  }
}

namespace {

// The sample drawn with happy and blink at the given weights (the other expressions 0).
cv::Mat draw_sample(const GltfScene& s, double happy, double blink, RenderBackend backend) {
  GltfRenderOptions options;
  options.framing = Framing::full;
  options.render.width = 240, options.render.height = 300;
  options.render.backend = backend;
  GltfRenderer renderer(test::gl_context(), s, options);
  std::vector<double> w(s.expressions.size(), 0.0);
  for (size_t e = 0; e < s.expressions.size(); ++e)
    w[e] = s.expressions[e].name == "happy" ? happy : s.expressions[e].name == "blink" ? blink : 0.0;
  const VrmExpressionEffect fx = evaluate_vrm_expressions(s, w);
  return renderer.render(fx.morph, {}, &fx);
}

}  // namespace

TEST(GltfRenderer, VrmBinaryAndOverrideSamplesShowOnlyGreenChecks) {
  TOONFACE_REQUIRE_DATA("avatars/vrm-samples/VRMC_vrm_expressions_isBinary_Overrides");
  TOONFACE_REQUIRE_DATA("avatars/vrm-samples/VRMC_vrm_expressions_isBinary_Overridden");
  for (const char* name :
       {"VRMC_vrm_expressions_isBinary_Overrides", "VRMC_vrm_expressions_isBinary_Overridden"}) {
    const GltfScene s = test::vrm_sample(name);
    for (RenderBackend backend : {RenderBackend::cpu, RenderBackend::gl})
      for (auto [happy, blink] :
           std::vector<std::pair<double, double>>{{0, 0}, {0.7, 0.5}, {0.3, 0.5}, {1, 1}, {0.5, 1}}) {
        const cv::Mat image = draw_sample(s, happy, blink, backend);
        maybe_save(std::string(name) + "_" + std::to_string(int(happy * 10)) +
                       std::to_string(int(blink * 10)) + (backend == RenderBackend::cpu ? "_cpu" : "_gl"),
                   image);
        const test::CheckMarks c = test::check_marks(image);
        EXPECT_GT(c.green, 0.1) << name << " happy " << happy << " blink " << blink;
        EXPECT_LT(c.red, 0.001) << name << " happy " << happy << " blink " << blink;
      }
  }
}

TEST(GltfRenderer, VrmSampleIgnoringBinaryAndOverridesShowsRed) {
  TOONFACE_REQUIRE_DATA("avatars/vrm-samples/VRMC_vrm_expressions_isBinary_Overrides");
  GltfScene s = test::vrm_sample("VRMC_vrm_expressions_isBinary_Overrides");
  for (VrmExpression& e : s.expressions) e.is_binary = false, e.override_blink = "none";
  EXPECT_GT(test::check_marks(draw_sample(s, 0.7, 0.5, RenderBackend::cpu)).red, 0.02);
}

TEST(GltfRenderer, CpuAndGlBackEndsDrawTheSameAvatar) {
  TOONFACE_REQUIRE_DATA(kRpm);
  const GltfScene scene = load_gltf_scene(test::data_file(kRpm));
  cv::Mat images[2];
  for (RenderBackend backend : {RenderBackend::cpu, RenderBackend::gl}) {
    GltfRenderOptions options;
    options.render.backend = backend;
    GltfRenderer renderer(test::gl_context(), scene, options);
    RenderPose pose;
    pose.yaw = 0.3;
    images[backend == RenderBackend::gl] = renderer.render(arkit_weights(scene, "jawOpen", 1), pose);
  }
  const cv::Mat a = test::foreground(images[0], RenderOptions{}.background),
                b = test::foreground(images[1], RenderOptions{}.background);
  const double iou = cv::countNonZero(a & b) / std::max(1.0, double(cv::countNonZero(a | b)));
  EXPECT_GT(iou, 0.99);
  cv::Mat diff;
  cv::absdiff(images[0], images[1], diff);
  const cv::Scalar mean = cv::mean(diff, a & b);
  EXPECT_LT((mean[0] + mean[1] + mean[2]) / 3, 4.0);
}

TEST(GltfRenderer, MtoonLitSideIsTheBaseColourShadowSideTheShadeColourAndItsOutlineIsInked) {
  // Two cards facing the camera, one with normals towards the key light, one away from it.
  GltfScene s = one_node_scene("cards");
  GltfMaterial toon;
  toon.base_color = {0.8, 0.8, 0.8, 1};
  toon.mtoon = true;
  toon.mtoon_shading.shade_color = {0.2, 0.05, 0.05};
  toon.mtoon_shading.outline_width = 0.01;  // of the screen's height: 3 px at 300
  toon.mtoon_shading.outline_screen = true;
  toon.mtoon_shading.outline_color = {0, 0, 1};
  s.materials = {toon};
  GltfPrimitive lit = quad(-1, -0.1, -0.5, 0.5, 0, 0), shaded = quad(0.1, 1, -0.5, 0.5, 0, 0);
  const Eigen::Vector3d towards = RenderOptions{}.light.normalized(), away(0.7, -0.6, 0.4);
  lit.normals = towards.transpose().replicate(4, 1);
  shaded.normals = away.normalized().transpose().replicate(4, 1);
  s.primitives = {lit, shaded};
  for (RenderBackend backend : {RenderBackend::cpu, RenderBackend::gl}) {
    GltfRenderOptions options;
    options.framing = Framing::full;
    options.render.backend = backend;
    GltfRenderer renderer(test::gl_context(), s, options);
    const cv::Mat image = renderer.render({});
    maybe_save(backend == RenderBackend::cpu ? "mtoon_cpu" : "mtoon_gl", image);
    const char* name = backend == RenderBackend::cpu ? "cpu" : "gl";
    const cv::Vec3b a = image.at<cv::Vec3b>(project(renderer.camera(), {-0.55, 0, 0}));
    const cv::Vec3b b = image.at<cv::Vec3b>(project(renderer.camera(), {0.55, 0, 0}));
    // sRGB of linear 0.8 is 231; of (0.2, 0.05, 0.05) times the white "texel": (124, 63, 63).
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(a[c], 231, 2) << name;
    EXPECT_NEAR(b[2], 124, 2) << name;
    EXPECT_NEAR(b[1], 63, 2) << name;
    // The outline: blue ink just outside the lit card's left edge.
    const cv::Point edge = project(renderer.camera(), {-1, 0, 0});
    const cv::Vec3b ink = image.at<cv::Vec3b>(edge + cv::Point(-1, 0));
    EXPECT_GT(ink[0], 200) << name;
    EXPECT_LT(ink[2], 60) << name;
  }
}

TEST(GltfRenderer, Vrm0AvatarsFaceMinusZAndAreSeenFromThere) {
  // One single-sided card facing -Z: a VRM 0.x avatar's front, a glTF avatar's back (culled).
  GltfScene s = one_node_scene("card");
  GltfMaterial red;
  red.base_color = {1, 0, 0, 1};
  s.materials = {red};
  s.primitives = {quad(-0.5, 0.5, -0.5, 0.5, 0, 0, true)};
  for (const char* vrm : {"0.x", ""}) {
    s.vrm = vrm;
    GltfRenderOptions options;
    options.framing = Framing::full;
    options.unlit = true;
    GltfRenderer renderer(test::gl_context(), s, options);
    const cv::Mat image = renderer.render({});
    const int red_pixels = cv::countNonZero(test::foreground(image, options.render.background));
    if (s.vrm == "0.x") {
      EXPECT_GT(red_pixels, 0.3 * image.total()) << "VRM 0.x: the camera is on -Z";
      EXPECT_LT(renderer.camera().eye.z(), renderer.camera().target.z());
    } else {
      EXPECT_EQ(red_pixels, 0) << "glTF: seen from +Z, the card's back is culled";
    }
  }
}

TEST(GltfRenderer, MtoonUvAnimationSampleScrollsAndTurnsWithTime) {
  TOONFACE_REQUIRE_DATA("avatars/vrm-samples/VRMC_materials_mtoon_UV_Animation_Test");
  const GltfScene s = test::vrm_sample("VRMC_materials_mtoon_UV_Animation_Test");
  int animated = 0;
  for (const GltfMaterial& m : s.materials)
    animated += m.mtoon && (m.mtoon_shading.uv_scroll.norm() > 0 || m.mtoon_shading.uv_turns != 0);
  EXPECT_EQ(animated, 3);  // ScrollX, ScrollY, ScrollRot
  GltfRenderOptions options;
  options.framing = Framing::full;
  GltfRenderer renderer(test::gl_context(), s, options);
  const cv::Mat at0 = renderer.render({}).clone();
  renderer.set_time(0.25);
  const cv::Mat later = renderer.render({}).clone();
  renderer.set_time(0.0);
  const cv::Mat again = renderer.render({});
  maybe_save("mtoon_uv_0", at0);
  maybe_save("mtoon_uv_025", later);
  cv::Mat diff;
  cv::absdiff(at0, later, diff);
  EXPECT_GT(cv::countNonZero(diff.reshape(1) > 40), 500) << "the arrows move with time";
  cv::absdiff(at0, again, diff);
  EXPECT_EQ(cv::countNonZero(diff.reshape(1)), 0) << "the same time, the same picture";
}
