#pragma once
/// \file threejs_comparison.h
/// \brief toonface's renderer of users' glTF avatars (render/gltf_renderer.h) against the reference glTF
/// renderer, three.js (tools/check-glb in headless Chromium), on the same avatar, weights, head pose and
/// camera: per case the silhouette IoU and the colour difference (evaluation/image_comparison.h), and a
/// side-by-side picture (docs/design/threejs-check.md).

#include <evaluation/image_comparison.h>
#include <render/gltf_renderer.h>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace toonface {

/// \brief One comparison: an ARKit shape at weight 1 (or none) and a head yaw, the rest neutral.
struct ThreejsCase {
  std::string name;         ///< "neutral", "jawOpen", ..., "yaw20"
  std::string arkit_shape;  ///< an ARKit name (avatar/arkit.h) set to 1, or "" for none
  double head_yaw_deg = 0;  ///< > 0 turns the face to the viewer's right (both renderers' convention)
};

/// \brief The five cases: neutral, jawOpen 1, eyeBlinkLeft 1, mouthSmileLeft 1, head yaw 20 degrees.
std::vector<ThreejsCase> threejs_cases();

/// \brief How the two renders are made and compared.
struct ThreejsComparisonOptions {
  std::string check_glb;  ///< path of the source tree's tools/check-glb (required)
  int width = 400, height = 400;
  RenderBackend backend = RenderBackend::cpu;  ///< toonface's back end
  /// Where VIEW.json and three.js's PNGs go; "" for a fresh temporary folder removed afterwards.
  std::string work_dir;
  int tolerance = ImageComparisonOptions{}.tolerance;  ///< foreground tolerance (white background)
  double timeout_s = 120;                              ///< check-glb's --timeout per render
};

/// \brief One case's renders (BGR, the options' size, white background) and their comparison
/// (a = toonface, b = three.js).
struct ThreejsCaseResult {
  ThreejsCase which;
  cv::Mat toonface, threejs;
  std::string threejs_weights;  ///< the --weights given to check-glb (threejs_weights()), "" for none
  ImageComparison comparison;
};

/// \brief Every case's result for one avatar.
/// Ensures: one result per case, in threejs_cases() order; min_iou is the smallest case IoU.
struct ThreejsComparison {
  std::string avatar;
  int width = 0, height = 0;
  GltfCamera camera;  ///< toonface's head framing, as written to VIEW.json
  std::vector<ThreejsCaseResult> cases;
  double min_iou = 0;
};

/// \brief The VIEW.json (docs/design/threejs-check.md) of \p camera with a white background.
nlohmann::json threejs_view(const GltfCamera& camera);

/// \brief check-glb's --weights for \p mesh_weights (per mesh, per morph target) of \p scene: NAME=VALUE
/// for every morph target name with a non-zero weight, "" when none is.
/// \throw std::invalid_argument when check-glb cannot say them, as it sets a name on every mesh that has
/// it: one name with different weights on two meshes, or a non-zero weight on an unnamed target.
std::string threejs_weights(const GltfScene& scene, const std::vector<Eigen::VectorXd>& mesh_weights);

/// \brief Renders each case of threejs_cases() with toonface (GltfRenderer: head framing, unlit,
/// neck_share 0, white background; weights by map_tracker_outputs()) and with three.js (check-glb
/// --render on toonface's camera, --unlit, the same morph targets, --head-yaw), and compares them.
/// \pre options.check_glb names tools/check-glb; chromium and its npm packages are installed.
/// \throw std::runtime_error in one line naming the case: the avatar does not load, check-glb fails (its
/// last error line) or writes no PNG, or the PNG's size differs; std::invalid_argument for options out
/// of range or weights check-glb cannot express.
ThreejsComparison compare_with_threejs(const std::string& avatar_path,
                                       const ThreejsComparisonOptions& options);

/// \brief The side-by-side picture: a row per case, columns toonface | three.js | 4 x |difference| per
/// channel (black where both agree), each under a small label (the case; its IoU and colour difference).
/// \pre every case's images are non-empty BGR of one size.
cv::Mat threejs_comparison_picture(const ThreejsComparison& comparison);

/// \brief The report: {avatar, size: [w, h], camera (VIEW.json), min_iou, cases: {NAME: {iou,
/// colour_difference, pixels_toonface, pixels_threejs, pixels_both, pixels_either, pixels_changed,
/// changed_box, arkit_shape, head_yaw_deg}}}.
nlohmann::json threejs_comparison_report(const ThreejsComparison& comparison);

}  // namespace toonface
