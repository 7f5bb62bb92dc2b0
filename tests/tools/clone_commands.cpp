// `toonface clone` and `toonface eval-clone` (issue 6) end to end: the ICT rig cloned onto the jeeliz
// boy gives an avatar folder the app (and three.js, when Chromium is installed) loads with its 53 morph
// targets; bad input ends with one `toonface: error:` line and exit 1.
#include <avatar/avatar_format.h>
#include <avatar/mesh_io.h>
#include <nlohmann/json.hpp>

#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "run_command.h"
#include "test_data.h"
#include "test_meshes.h"

namespace fs = std::filesystem;

namespace {

using toonface::test::CommandResult;
using toonface::test::run_shell;

CommandResult run(const std::string& command) { return run_shell(command); }

std::string bin() { return TOONFACE_BIN; }

}  // namespace

TEST(CloneCommand, IctOntoBoyGivesAPlayableAvatar) {
  TOONFACE_REQUIRE_DATA("meshes/ict-facekit/head_skin_shapes.bin");
  TOONFACE_REQUIRE_DATA("meshes/jeeliz/boy/base.obj");
  const std::string dir = toonface::test::scratch_dir("clone_ict_boy");
  const std::string out = dir + "/avatar";
  const CommandResult r =
      run(bin() + " clone --source-rig " + toonface::test::data_file("meshes/ict-facekit") + " --target " +
          toonface::test::data_file("meshes/jeeliz/boy") + " -o " + out + " --no-optimize --report " + dir +
          "/r.json");
  ASSERT_EQ(r.code, 0) << r.output;
  const toonface::BlendshapeRig rig = toonface::load_avatar(out);
  EXPECT_EQ(rig.expressions.size(), 53);
  EXPECT_EQ(rig.vertex_count(),
            toonface::read_mesh(toonface::test::data_file("meshes/jeeliz/boy/base.obj")).vertex_count());
  EXPECT_EQ(rig.neutral.features.size(), 68u);
  EXPECT_FALSE(rig.texture.empty());
  EXPECT_GE(rig.expressions.find("jawOpen"), 0);
  EXPECT_GE(rig.expressions.find("eyeBlinkLeft"), 0);
  // jawOpen moves the chin down, a lot more than the forehead.
  const toonface::Points& jaw = rig.expressions.deltas[rig.expressions.find("jawOpen")];
  EXPECT_GT(jaw.rowwise().norm().maxCoeff(), 0.01 * toonface::bounding_box(rig.neutral.positions).diagonal());
  std::ifstream report(dir + "/r.json");
  const nlohmann::json j = nlohmann::json::parse(report);
  EXPECT_EQ(j.at("expressions").get<int>(), 53);
  EXPECT_GT(j.at("seconds_total").get<double>(), 0.0);

  // three.js in headless Chromium, only when both are already there (CI does not need them).
  const std::string three =
      toonface::test::source_file("build/threejs/node_modules/three/build/three.module.js");
  if (run("command -v chromium").code != 0 || !fs::exists(three)) {
    std::printf("three.js check skipped: needs chromium and %s (tools/check-glb installs it)\n",
                three.c_str());
    return;
  }
  const CommandResult c = run(toonface::test::source_file("tools/check-glb") + " " + out + "/avatar.glb");
  ASSERT_EQ(c.code, 0) << c.output;
  const nlohmann::json seen = nlohmann::json::parse(c.output.substr(c.output.find('{')));
  EXPECT_EQ(seen.at("morph_targets").get<int>(), 53);
  EXPECT_EQ(seen.at("vertices").get<int>(), rig.vertex_count());
}

TEST(CloneCommand, BadInputsGiveOneErrorLine) {
  const std::string dir = toonface::test::scratch_dir("clone_bad");
  toonface::Mesh ball = toonface::test::icosphere(2);
  toonface::write_mesh(ball, dir + "/ball.obj");
  // A target without landmarks.
  CommandResult r =
      run(bin() + " clone --source-rig builtin-human --target " + dir + "/ball.obj -o " + dir + "/o");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("toonface: error: no landmarks"), std::string::npos) << r.output;
  // A missing target, an unknown rig, a bad method.
  r = run(bin() + " clone --source-rig builtin-human --target " + dir + "/nothing.obj -o " + dir + "/o");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("toonface: error:"), std::string::npos) << r.output;
  r = run(bin() + " clone --source-rig no-such-rig --target " + dir + "/ball.obj -o " + dir + "/o");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("unknown rig"), std::string::npos) << r.output;
  r = run(bin() + " clone --source-rig builtin-human --target " + dir + "/ball.obj --method magic -o " + dir +
          "/o");
  EXPECT_NE(r.code, 0) << r.output;
  // A corrupt avatar folder as the target.
  fs::create_directories(dir + "/broken");
  std::ofstream(dir + "/broken/avatar.json") << "{ \"format\": \"toonface-avatar\" }";
  r = run(bin() + " clone --source-rig builtin-human --target " + dir + "/broken -o " + dir + "/o");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("toonface: error:"), std::string::npos) << r.output;
}

TEST(EvalCloneCommand, BoyOntoItselfIsExactWithTheReportKeys) {
  TOONFACE_REQUIRE_DATA("meshes/jeeliz/boy/base.obj");
  const std::string dir = toonface::test::scratch_dir("eval_clone_boy");
  const std::string boy = toonface::test::data_file("meshes/jeeliz/boy");
  const CommandResult r = run(bin() + " eval-clone --source " + boy + " --target " + boy + " --report " +
                              dir + "/r.json --no-optimize");
  ASSERT_EQ(r.code, 0) << r.output;
  std::ifstream in(dir + "/r.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j.at("expressions").get<int>(), 11);
  for (const char* m : {"grbf", "deformation_transfer", "naive"}) {
    EXPECT_LT(j.at("relative_error").at(m).get<double>(), 1e-3) << m;
    EXPECT_EQ(j.at("methods").at(m).at("expressions").size(), 11u) << m;
    EXPECT_TRUE(j.at("methods").at(m).at("expressions").contains("mouthOpen")) << m;
  }
}
