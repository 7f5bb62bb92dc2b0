// evaluate_vrm_expressions() on the VRM specification's isBinary/override samples: drawn by the glTF
// preview with the expressions' texture transforms, each sample shows green check marks when the
// expressions are evaluated as the specification says and red when they are not (the samples' README).
#include <avatar/gltf_images.h>
#include <avatar/gltf_pose.h>
#include <avatar/gltf_preview.h>
#include <avatar/vrm_expressions.h>

#include "test_data.h"
#include "vrm_samples.h"

#include <opencv2/imgproc.hpp>

#include <gtest/gtest.h>

#include <cmath>

using namespace toonface;

namespace {

// The sample drawn with happy and blink at the given weights (the other expressions 0).
test::CheckMarks draw(const GltfScene& s, double happy, double blink) {
  std::vector<Image> textures;
  for (const GltfImage& im : s.images) textures.push_back(decode_gltf_image(im));
  GltfPoser poser(s);
  Eigen::AlignedBox3d box;
  for (const Points& p : poser.positions())
    for (Eigen::Index v = 0; v < p.rows(); ++v) box.extend(p.row(v).transpose());
  BoundingBox framed;
  framed.min = box.min(), framed.max = box.max();
  std::vector<double> w(s.expressions.size(), 0.0);
  for (std::size_t e = 0; e < s.expressions.size(); ++e)
    w[e] = s.expressions[e].name == "happy" ? happy : s.expressions[e].name == "blink" ? blink : 0.0;
  const VrmExpressionEffect fx = evaluate_vrm_expressions(s, w);
  const Image image =
      preview_gltf(s, poser.positions(), textures, PreviewView::framing(framed, 240, 300), &fx);
  cv::Mat bgr;
  cv::cvtColor(cv::Mat(image.height, image.width, CV_8UC4, const_cast<std::uint8_t*>(image.rgba.data())), bgr,
               cv::COLOR_RGBA2BGR);
  return test::check_marks(bgr);
}

}  // namespace

TEST(VrmExpressions, BinaryAndOverrideSamplesShowOnlyGreenChecks) {
  TOONFACE_REQUIRE_DATA("avatars/vrm-samples/VRMC_vrm_expressions_isBinary_Overrides");
  TOONFACE_REQUIRE_DATA("avatars/vrm-samples/VRMC_vrm_expressions_isBinary_Overridden");
  for (const char* name :
       {"VRMC_vrm_expressions_isBinary_Overrides", "VRMC_vrm_expressions_isBinary_Overridden"}) {
    const GltfScene s = test::vrm_sample(name);
    for (auto [happy, blink] :
         std::vector<std::pair<double, double>>{{0, 0}, {0.7, 0.5}, {0.3, 0.5}, {1, 1}, {0.5, 1}}) {
      const test::CheckMarks c = draw(s, happy, blink);
      EXPECT_GT(c.green, 0.2) << name << " happy " << happy << " blink " << blink;
      EXPECT_LT(c.red, 0.001) << name << " happy " << happy << " blink " << blink;
    }
  }
}

TEST(VrmExpressions, IgnoringBinaryAndOverridesShowsRed) {
  TOONFACE_REQUIRE_DATA("avatars/vrm-samples/VRMC_vrm_expressions_isBinary_Overrides");
  GltfScene s = test::vrm_sample("VRMC_vrm_expressions_isBinary_Overrides");
  for (VrmExpression& e : s.expressions) e.is_binary = false, e.override_blink = "none";
  EXPECT_GT(draw(s, 0.7, 0.5).red, 0.05);  // what an implementation without them shows
}

TEST(VrmExpressions, TheRulesOnTheirOwn) {
  GltfScene s;
  s.meshes.push_back({"face", {"a", "b"}});
  VrmExpression happy, blink, aa;
  happy.name = "happy", happy.preset = true, happy.override_blink = "block", happy.override_mouth = "blend";
  blink.name = "blink", blink.preset = true, blink.binds = {{0, 0, 1.0}};
  aa.name = "aa", aa.preset = true, aa.is_binary = true, aa.binds = {{0, 1, 0.5}};
  s.expressions = {happy, blink, aa};
  VrmExpressionEffect fx = evaluate_vrm_expressions(s, {0.0, 0.8, 0.9});
  EXPECT_DOUBLE_EQ(fx.weights[1], 0.8);
  EXPECT_DOUBLE_EQ(fx.weights[2], 1.0);  // binary: above 0.5
  EXPECT_DOUBLE_EQ(fx.morph[0][0], 0.8);
  EXPECT_DOUBLE_EQ(fx.morph[0][1], 0.5);  // bind weight 0.5
  fx = evaluate_vrm_expressions(s, {0.1, 0.8, 0.9});
  EXPECT_DOUBLE_EQ(fx.weights[1], 0.0);  // blocked: happy > 0
  EXPECT_DOUBLE_EQ(fx.weights[2], 0.0);  // blended by 0.1, and binary: suppressed
  fx = evaluate_vrm_expressions(s, {0.0, std::nan(""), 2.0});
  EXPECT_DOUBLE_EQ(fx.weights[1], 0.0);  // NaN counts as 0
  EXPECT_DOUBLE_EQ(fx.weights[2], 1.0);  // clamped, then binary
}
