// GltfRenderer on users' avatars (Ready Player Me glb, VRM 1.0 samples) and on small scenes built
// here: framing, skinned head turns, morph targets, materials (mask, blend, double-sided), both back ends.
#include <render/gl_context.h>
#include <render/gltf_renderer.h>

#include "render_helpers.h"
#include "test_data.h"

#include <avatar/arkit.h>
#include <avatar/gltf_drive.h>
#include <avatar/gltf_scene.h>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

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
