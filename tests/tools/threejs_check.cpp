// tools/check-glb (three.js, the reference glTF renderer, in headless Chromium) on a real Ready Player Me
// avatar: the meshes and ARKit names three.js sees, and the comparison renders (--frame head, --weights,
// --unlit) measured with evaluation/image_comparison.h. Skips without chromium, build/threejs (tools/setup
// installs both) or the avatar.
#include <avatar/arkit.h>
#include <evaluation/image_comparison.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "run_command.h"
#include "test_data.h"
#include "threejs.h"

namespace fs = std::filesystem;

namespace {

using toonface::test::CommandResult;
using toonface::test::run_shell;

const char* kAvatar = "avatars/rpm-brunette-t.glb";

CommandResult check_glb(const std::string& args) {
  return run_shell(toonface::test::source_file("tools/check-glb") + " " + args);
}

/// The JSON line check-glb prints on stdout (stderr shares the output: the line starting with '{').
nlohmann::json json_line(const std::string& output) {
  std::istringstream in(output);
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && line.front() == '{') return nlohmann::json::parse(line);
  ADD_FAILURE() << "no JSON line in: " << output;
  return {};
}

/// The centre of a box.
cv::Point2d centre(const cv::Rect& r) { return {r.x + r.width / 2.0, r.y + r.height / 2.0}; }

}  // namespace

TEST(ThreejsCheck, SeesTheReadyPlayerMeMeshesAndTheirArkitNames) {
  TOONFACE_REQUIRE_THREEJS(kAvatar);
  const std::string glb = toonface::test::data_file(kAvatar);
  const CommandResult r = check_glb(glb);
  ASSERT_EQ(r.code, 0) << r.output;
  const nlohmann::json seen = json_line(r.output);
  std::map<std::string, nlohmann::json> meshes;
  for (const nlohmann::json& m : seen.at("meshes")) meshes[m.at("name").get<std::string>()] = m;
  // The data README: 10 meshes; the face ones carry 67 targets (15 visemes + the 52 ARKit shapes).
  EXPECT_EQ(meshes.size(), 10u);
  for (const char* name : {"Wolf3D_Head", "Wolf3D_Teeth", "EyeLeft", "EyeRight"}) {
    ASSERT_TRUE(meshes.count(name)) << name << " missing in " << seen.at("meshes").dump();
    EXPECT_EQ(meshes[name].at("morph_targets").get<int>(), 67) << name;
    EXPECT_GT(meshes[name].at("vertices").get<int>(), 0) << name;
  }
  for (const char* name : {"Wolf3D_Hair", "Wolf3D_Body"}) {
    ASSERT_TRUE(meshes.count(name)) << name;
    EXPECT_EQ(meshes[name].at("morph_targets").get<int>(), 0) << name;
  }
  const auto head_names = meshes["Wolf3D_Head"].at("names").get<std::vector<std::string>>();
  for (const std::string& arkit : toonface::arkit_names())
    EXPECT_NE(std::find(head_names.begin(), head_names.end(), arkit), head_names.end()) << arkit;
  // The first mesh's figures, as the clone test reads them, are meshes[0]'s.
  EXPECT_EQ(seen.at("vertices"), seen.at("meshes").at(0).at("vertices"));
  EXPECT_EQ(seen.at("morph_targets"), seen.at("meshes").at(0).at("morph_targets"));
}

TEST(ThreejsCheck, HeadFramedRendersShowJawOpenAtTheMouthAndBlinkAtTheLeftEye) {
  TOONFACE_REQUIRE_THREEJS(kAvatar);
  const std::string glb = toonface::test::data_file(kAvatar);
  const std::string dir = toonface::test::scratch_dir("threejs_check_render");
  const int width = 320, height = 400;
  CommandResult r = check_glb(glb + " --frame head --size " + std::to_string(width) + "x" +
                              std::to_string(height) + " --write-view " + dir + "/view.json");
  ASSERT_EQ(r.code, 0) << r.output;
  const nlohmann::json view = json_line(r.output);
  std::ifstream written(dir + "/view.json");
  EXPECT_EQ(nlohmann::json::parse(written), view);
  EXPECT_EQ(view.at("width").get<int>(), width);
  EXPECT_EQ(view.at("fov_y_deg").get<double>(), 25.0);
  // On +Z looking at the head: the eye differs from the target in z only, the head of a standing adult.
  EXPECT_EQ(view.at("eye")[0], view.at("target")[0]);
  EXPECT_EQ(view.at("eye")[1], view.at("target")[1]);
  EXPECT_GT(view.at("eye")[2].get<double>(), view.at("target")[2].get<double>());
  EXPECT_GT(view.at("target")[1].get<double>(), 1.3);

  const std::vector<std::pair<std::string, std::string>> renders = {
      {"neutral", ""}, {"jaw", "--weights jawOpen=1"}, {"blink", "--weights eyeBlinkLeft=1"}};
  std::map<std::string, cv::Mat> images;
  for (const auto& [name, weights] : renders) {
    const std::string png = dir + "/" + name + ".png";
    r = check_glb(glb + " --render " + png + " --view " + dir + "/view.json --unlit " + weights);
    ASSERT_EQ(r.code, 0) << r.output;
    images[name] = cv::imread(png, cv::IMREAD_COLOR);
    ASSERT_EQ(images[name].cols, width) << png;
    ASSERT_EQ(images[name].rows, height) << png;
  }
  // The last render set eyeBlinkLeft on the four face meshes that have it.
  EXPECT_EQ(json_line(r.output).at("rendered").at("weights").at("eyeBlinkLeft").at("meshes").size(), 4u)
      << r.output;

  // Framed: the head's top is about 8% below the image's top (the box's back projects a little lower).
  const cv::Rect drawn = cv::boundingRect(toonface::foreground_mask(images["neutral"]));
  EXPECT_GE(drawn.y, static_cast<int>(0.08 * height) - 2) << "drawn " << drawn;
  EXPECT_LE(drawn.y, static_cast<int>(0.2 * height)) << "drawn " << drawn;

  const toonface::ImageComparison jaw = toonface::compare_images(images["neutral"], images["jaw"]);
  const toonface::ImageComparison blink = toonface::compare_images(images["neutral"], images["blink"]);
  // The silhouette barely moves; the change is local: some of the face, not the whole picture.
  EXPECT_GT(jaw.iou, 0.9);
  EXPECT_GT(blink.iou, 0.9);
  EXPECT_GT(jaw.pixels_changed, jaw.pixels_both / 200) << jaw.changed_box;
  EXPECT_LT(jaw.pixels_changed, jaw.pixels_both / 5) << jaw.changed_box;
  EXPECT_GT(blink.pixels_changed, 20);
  EXPECT_GT(jaw.colour_difference, blink.colour_difference);
  // The mouth is on the face's axis (the middle of the picture) and below the eye; the avatar's left eye
  // is on the picture's right (it faces the camera).
  EXPECT_NEAR(centre(jaw.changed_box).x, width / 2.0, 0.08 * width) << jaw.changed_box;
  EXPECT_GT(centre(blink.changed_box).x, width / 2.0) << blink.changed_box;
  EXPECT_LT(blink.changed_box.br().y, centre(jaw.changed_box).y)
      << "blink " << blink.changed_box << ", jaw " << jaw.changed_box;
}

TEST(ThreejsCheck, BadInputsGiveOneErrorLineNamingTheFile) {
  TOONFACE_REQUIRE_THREEJS(kAvatar);
  const std::string dir = toonface::test::scratch_dir("threejs_check_bad");
  std::ofstream(dir + "/bad.glb") << "not a glb";
  CommandResult r = check_glb(dir + "/bad.glb");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("check-glb: error: three.js on '" + dir + "/bad.glb'"), std::string::npos)
      << r.output;
  r = check_glb(dir + "/absent.glb");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("absent.glb' does not exist"), std::string::npos) << r.output;
  const std::string glb = toonface::test::data_file(kAvatar);
  r = check_glb(glb + " --frame head --render " + dir + "/o.png --weights noSuchShape=1");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("no mesh has a morph target named 'noSuchShape'"), std::string::npos) << r.output;
  std::ofstream(dir + "/view.json") << R"({"width": 0, "height": 10})";
  r = check_glb(glb + " --render " + dir + "/o.png --view " + dir + "/view.json");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("'width' must be an integer"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir + "/o.png"));
}
