// `toonface clone --target HEAD.glb` end to end, the paper's flow on a user's own head without expressions:
// Ready Player Me's avatar with its morph targets stripped here gets the source rig's expressions as ARKit
// morph targets of its head mesh, keeps its materials and textures, plays in replay (the jaw moves the
// mouth in GltfRenderer), loads in three.js; the cloned shapes resemble RPM's own artist-made ones; a VRM
// stays a VRM with its extension; bad targets end with one `toonface: error:` line.
#include <avatar/arkit.h>
#include <avatar/avatar_format.h>
#include <avatar/gltf_drive.h>
#include <avatar/gltf_face.h>
#include <avatar/gltf_scene.h>
#include <render/gltf_renderer.h>

#include "file_bytes.h"
#include "meshopt_glb.h"
#include "render_helpers.h"
#include "run_command.h"
#include "test_data.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstring>
#include <filesystem>
#include <fstream>

using namespace toonface;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

const char* kRpm = "avatars/rpm-brunette-t.glb";

const auto& read_bytes = test::read_file_bytes;
const auto& write_bytes = test::write_file_bytes;

/// A .glb's JSON and binary chunk.
std::pair<json, std::vector<std::uint8_t>> split_glb(const std::vector<std::uint8_t>& glb) {
  std::uint32_t length = 0, bin_length = 0;
  std::memcpy(&length, glb.data() + 12, 4);
  std::memcpy(&bin_length, glb.data() + 20 + length, 4);
  return {json::parse(glb.begin() + 20, glb.begin() + 20 + length),
          {glb.begin() + 28 + length, glb.begin() + 28 + length + bin_length}};
}

/// RPM's avatar without expressions: every mesh's morph targets, weights and target names removed (the
/// data they used stays in the binary chunk, unreferenced). \p edit may change the JSON further.
std::string expressionless_rpm(const std::string& dir, const std::string& name,
                               const std::function<void(json&)>& edit = {}) {
  auto [j, bin] = split_glb(read_bytes(test::data_file(kRpm)));
  for (json& m : j["meshes"]) {
    m.erase("weights");
    m.erase("extras");
    for (json& p : m["primitives"]) p.erase("targets");
  }
  if (edit) edit(j);
  const std::string path = dir + "/" + name;
  write_bytes(path, test::glb_bytes(j, bin));
  return path;
}

std::string source_rig() {
  return test::data_file("meshes/ict-facekit/head_skin_shapes.bin").empty() ? "builtin-human" : "ict";
}

/// The cosine between two displacement fields.
double cosine(const Points& a, const Points& b) {
  return (a.array() * b.array()).sum() / std::sqrt(a.squaredNorm() * b.squaredNorm());
}

int mesh_index(const GltfScene& scene, const std::string& name) {
  for (std::size_t m = 0; m < scene.meshes.size(); ++m)
    if (scene.meshes[m].name == name) return int(m);
  return -1;
}

const Points& target(const GltfScene& scene, int mesh, const std::string& name) {
  const std::vector<std::string>& names = scene.meshes[std::size_t(mesh)].target_names;
  const auto t = std::size_t(std::find(names.begin(), names.end(), name) - names.begin());
  for (const GltfPrimitive& p : scene.primitives)
    if (p.mesh == mesh) return p.targets.at(t).positions;
  throw std::runtime_error("no primitive of mesh " + std::to_string(mesh));
}

cv::Point project(const GltfCamera& c, const Eigen::Vector3d& p) {
  const Eigen::Vector2d q = project_to_image(c, p);
  return {int(std::floor(q.x())), int(std::floor(q.y()))};
}

}  // namespace

TEST(CloneGltf, ReadyPlayerMeHeadWithoutExpressionsGetsThemKeepsItsLookAndPlays) {
  TOONFACE_REQUIRE_DATA(kRpm);
  const std::string dir = test::scratch_dir("clone_gltf_rpm");
  const std::string plain = expressionless_rpm(dir, "plain.glb"), out = dir + "/avatar";
  const test::CommandResult r =
      test::run_toonface("clone --source-rig " + source_rig() + " --target " + plain + " -o " + out +
                         " --target-picture " + dir + "/front.png --report " + dir + "/clone.json");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("face mesh 'Wolf3D_Head'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("target landmarks found by dlib on the front view"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::is_regular_file(dir + "/front.png"));
  ASSERT_EQ(gltf_avatar_file(out), out + "/avatar.glb");

  // What the app loads: the head mesh has the expressions as ARKit-named morph targets; the rest is kept.
  const GltfScene input = load_gltf_scene(plain), scene = load_gltf_scene(out + "/avatar.glb");
  const int head = mesh_index(scene, "Wolf3D_Head");
  ASSERT_GE(head, 0);
  const std::vector<std::string>& names = scene.meshes[std::size_t(head)].target_names;
  EXPECT_GE(names.size(), source_rig() == "ict" ? 51u : 17u);
  for (const std::string& n : names) EXPECT_GE(arkit_index(n), 0) << n;
  for (std::size_t m = 0; m < scene.meshes.size(); ++m)
    if (int(m) != head) EXPECT_TRUE(scene.meshes[m].target_names.empty()) << scene.meshes[m].name;
  const GltfDriveMap map = map_tracker_outputs(scene);
  EXPECT_EQ(map.mode, GltfDriveMode::arkit);
  EXPECT_EQ(map.arkit_shapes_found, int(names.size()));
  ASSERT_EQ(scene.materials.size(), input.materials.size());
  ASSERT_EQ(scene.images.size(), input.images.size());
  for (std::size_t i = 0; i < scene.images.size(); ++i)
    EXPECT_EQ(scene.images[i].bytes, input.images[i].bytes);
  ASSERT_EQ(scene.primitives.size(), input.primitives.size());
  for (std::size_t k = 0; k < scene.primitives.size(); ++k) {
    EXPECT_EQ(scene.primitives[k].positions, input.primitives[k].positions);
    EXPECT_EQ(scene.primitives[k].material, input.primitives[k].material);
  }
  // As the rig it also is: the landmarks of avatar.json on the face at rest.
  const BlendshapeRig rig = load_avatar(out);
  EXPECT_EQ(rig.neutral.features.size(), 68u);
  EXPECT_EQ(rig.expressions.size(), int(names.size()));

  // Against RPM's own artist-made shapes on the same mesh: the clones move the same vertices the same way.
  const GltfScene rpm = load_gltf_scene(test::data_file(kRpm));
  std::printf("cosine with RPM's own shapes:");
  for (const char* shape : {"jawOpen", "eyeBlinkLeft", "eyeBlinkRight", "mouthSmileLeft", "mouthFunnel"}) {
    const double c = cosine(target(scene, head, shape), target(rpm, head, shape));
    std::printf(" %s %.2f", shape, c);
    EXPECT_GT(c, source_rig() == "ict" ? 0.6 : 0.3) << shape;
  }
  std::printf("\n");

  // The jaw opens the mouth: in GltfRenderer, pixels change around the mouth and chin, little elsewhere.
  GltfRenderOptions options;
  options.framing = Framing::head;
  GltfRenderer renderer(test::gl_context(), scene, options);
  std::vector<Eigen::VectorXd> weights(scene.meshes.size());
  for (std::size_t m = 0; m < scene.meshes.size(); ++m)
    weights[m] = Eigen::VectorXd::Zero(Eigen::Index(scene.meshes[m].target_names.size()));
  const cv::Mat rest = renderer.render(weights);
  weights[std::size_t(head)][std::find(names.begin(), names.end(), "jawOpen") - names.begin()] = 1.0;
  const cv::Mat open = renderer.render(weights);
  cv::imwrite(dir + "/rest.png", rest);
  cv::imwrite(dir + "/jaw_open.png", open);
  cv::Mat diff;
  cv::absdiff(rest, open, diff);
  cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
  const cv::Mat changed = diff > 40;
  // Where the landmarks are at rest, as the renderer's camera sees them.
  const auto seen_at = [&](int k) {
    return project(renderer.camera(),
                   rig.neutral.positions.row(rig.neutral.features[std::size_t(k)]).transpose());
  };
  std::vector<cv::Point> lips;
  for (int k = 48; k < 68; ++k) lips.push_back(seen_at(k));
  cv::Rect mouth = cv::boundingRect(lips);
  mouth -= cv::Point(mouth.width / 2, mouth.height / 2);
  mouth += cv::Size(mouth.width, mouth.height * 2);  // half a mouth more each side and above, more below
  mouth &= cv::Rect(0, 0, rest.cols, rest.rows);
  const int bridge = seen_at(28).y;  // eyes, brows, forehead and hair are above the middle of the nose
  const int total = cv::countNonZero(changed), near_mouth = cv::countNonZero(changed(mouth)),
            upper = cv::countNonZero(changed(cv::Rect(0, 0, rest.cols, bridge)));
  std::printf(
      "jawOpen changes %d pixels: %d around the mouth (%d x %d at %d, %d), %d above the nose's middle\n",
      total, near_mouth, mouth.width, mouth.height, mouth.x, mouth.y, upper);
  EXPECT_GT(total, int(0.005 * double(changed.total())));
  EXPECT_GT(near_mouth, total / 2);
  EXPECT_LT(upper, int(0.03 * total));

  // replay plays the folder (and its glb) with the solver's weights.
  const test::CommandResult p = test::run_toonface(
      "replay " + test::source_file("recordings/synthetic_human.mp4") + " --headless --avatar " + out +
          " --record " + dir + "/out.mp4 --report " + dir + "/replay.json",
      "EGL_PLATFORM=surfaceless");
  ASSERT_EQ(p.code, 0) << p.output;
  std::ifstream report_file(dir + "/replay.json");
  const json report = json::parse(report_file);
  EXPECT_EQ(report.at("frames_recorded"), report.at("frames"));
  EXPECT_GT(report.at("frames_tracked").get<int>(), 0.9 * report.at("frames").get<int>());
  EXPECT_NE(report.at("avatar").get<std::string>().find("avatar.glb"), std::string::npos);
  const test::CommandResult probe = test::run_shell(
      "ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames -of csv=p=0 " +
      dir + "/out.mp4");
  EXPECT_EQ(std::atoi(probe.output.c_str()), report.at("frames").get<int>()) << probe.output;

  // three.js sees the targets on the head mesh (when Chromium and the npm packages are there).
  const std::string three = test::source_file("build/threejs/node_modules/three/build/three.module.js");
  if (test::run_shell("command -v chromium").code != 0 || !fs::exists(three)) {
    std::printf("three.js check skipped: needs chromium and %s (tools/setup installs both)\n", three.c_str());
    return;
  }
  const test::CommandResult c =
      test::run_shell(test::source_file("tools/check-glb") + " " + out + "/avatar.glb " + dir +
                      "/three.png jawOpen eyeBlinkLeft eyeBlinkRight");
  ASSERT_EQ(c.code, 0) << c.output;
  const std::string line = c.output.substr(c.output.find('{'));
  const json seen = json::parse(line.substr(0, line.find('\n')));
  bool found = false;
  for (const json& m : seen.at("meshes"))
    if (m.at("name") == "Wolf3D_Head") {
      found = true;
      EXPECT_EQ(m.at("morph_targets").get<std::size_t>(), names.size());
      EXPECT_EQ(m.at("names").get<std::vector<std::string>>(), names);
    }
  EXPECT_TRUE(found) << c.output;
}

TEST(CloneGltf, VrmStaysAVrmAndClonesAgainOntoItsFolder) {
  TOONFACE_REQUIRE_DATA(kRpm);
  const std::string dir = test::scratch_dir("clone_gltf_vrm");
  // RPM as a VRM 1.0: the humanoid's head is the Head node; the extension must come through unchanged.
  json vrm;
  const std::string file = expressionless_rpm(dir, "head.vrm", [&](json& j) {
    int head = 0;
    for (std::size_t i = 0; i < j["nodes"].size(); ++i)
      if (j["nodes"][i].value("name", "") == "Head") head = int(i);
    vrm = {{"specVersion", "1.0"},
           {"meta",
            {{"name", "rpm"},
             {"authors", {"test"}},
             {"licenseUrl", "https://vrm.dev/licenses/1.0/"},
             {"references", json::array()}}},
           {"humanoid", {{"humanBones", {{"head", {{"node", head}}}}}}},
           {"expressions", {{"preset", json::object()}, {"custom", json::object()}}}};
    j["extensionsUsed"] = {"VRMC_vrm"};
    j["extensions"] = {{"VRMC_vrm", vrm}};
  });
  const std::string out = dir + "/avatar";
  test::CommandResult r =
      test::run_toonface("clone --source-rig builtin-human --target " + file + " -o " + out);
  ASSERT_EQ(r.code, 0) << r.output;
  ASSERT_EQ(gltf_avatar_file(out), out + "/avatar.vrm");
  const auto [j, bin] = split_glb(read_bytes(out + "/avatar.vrm"));
  EXPECT_EQ(j.at("extensions").at("VRMC_vrm"), vrm);
  const GltfScene scene = load_gltf_scene(out + "/avatar.vrm");
  EXPECT_EQ(scene.vrm, "1.0");
  EXPECT_EQ(map_tracker_outputs(scene).mode, GltfDriveMode::arkit);
  const std::size_t count = scene.meshes[std::size_t(mesh_index(scene, "Wolf3D_Head"))].target_names.size();
  EXPECT_GE(count, 10u);

  // Its folder is a target too: its face mesh and landmarks come from avatar.json, the targets are replaced.
  r = test::run_toonface("clone --source-rig builtin-human --target " + out + " -o " + dir + "/again");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("target landmarks from avatar.json"), std::string::npos) << r.output;
  EXPECT_NE(
      r.output.find("0 morph targets added to mesh 'Wolf3D_Head' (" + std::to_string(count) + " replaced)"),
      std::string::npos)
      << r.output;
  EXPECT_EQ(load_gltf_scene(dir + "/again/avatar.vrm")
                .meshes[std::size_t(mesh_index(scene, "Wolf3D_Head"))]
                .target_names.size(),
            count);
}

TEST(CloneGltf, BadTargetsEndWithOneLine) {
  const std::string dir = test::scratch_dir("clone_gltf_bad");
  // A glTF of one flat quad: no face on its front view.
  std::vector<float> pos = {-1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0};
  std::vector<std::uint32_t> idx = {0, 1, 2, 0, 2, 3};
  std::vector<std::uint8_t> bin(reinterpret_cast<const std::uint8_t*>(pos.data()),
                                reinterpret_cast<const std::uint8_t*>(pos.data()) + 48);
  bin.insert(bin.end(), reinterpret_cast<const std::uint8_t*>(idx.data()),
             reinterpret_cast<const std::uint8_t*>(idx.data()) + 24);
  const json quad = {
      {"asset", {{"version", "2.0"}}},
      {"scenes", {{{"nodes", {0}}}}},
      {"nodes", {{{"mesh", 0}}}},
      {"meshes", {{{"name", "Quad"}, {"primitives", {{{"attributes", {{"POSITION", 0}}}, {"indices", 1}}}}}}},
      {"buffers", {{{"byteLength", 72}}}},
      {"bufferViews",
       {{{"buffer", 0}, {"byteLength", 48}}, {{"buffer", 0}, {"byteOffset", 48}, {"byteLength", 24}}}},
      {"accessors",
       {{{"bufferView", 0},
         {"componentType", 5126},
         {"count", 4},
         {"type", "VEC3"},
         {"min", {-1, -1, 0}},
         {"max", {1, 1, 0}}},
        {{"bufferView", 1}, {"componentType", 5125}, {"count", 6}, {"type", "SCALAR"}}}}};
  write_bytes(dir + "/quad.glb", test::glb_bytes(quad, bin));
  const std::string clone = "clone --source-rig builtin-human -o " + dir + "/out --target ";
  test::expect_error(
      test::run_toonface(clone + dir + "/quad.glb"),
      "no face found on the front view of '" + dir +
          "/quad.glb': give its 68 landmarks with --target-landmarks FILE (vertices of mesh 'Quad' at "
          "rest, one index per line)");
  test::expect_error(test::run_toonface(clone + dir + "/quad.glb --target-mesh Head"),
                     dir + "/quad.glb: no mesh named 'Head' (meshes: Quad)");
  {
    std::ofstream lm(dir + "/few.txt");
    lm << "99\n";
  }
  test::expect_error(test::run_toonface(clone + dir + "/quad.glb --target-landmarks " + dir + "/few.txt"),
                     "target landmarks: landmark 0 is vertex 99, out of range [0, 4)");
  test::expect_error(test::run_toonface(clone + "builtin-cartoon --target-mesh Head"),
                     "--target-mesh Head: only for a glTF / VRM target, not 'builtin-cartoon'");
  const std::vector<std::uint8_t> whole = read_bytes(dir + "/quad.glb");
  write_bytes(dir + "/cut.glb", {whole.begin(), whole.begin() + 40});
  test::expect_error(test::run_toonface(clone + dir + "/cut.glb"),
                     "cannot read '" + dir + "/cut.glb' as glTF");
}
