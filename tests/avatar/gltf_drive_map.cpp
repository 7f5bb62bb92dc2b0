// Users' drive maps (avatar/gltf_drive_map.h) on a small scene built here (three meshes, VRM presets
// and a custom expression) and on Ready Player Me's avatar: overrides move what they name and nothing
// else, null holds still, sums clamp, mesh keys win over bare names, and bad files give one-line errors
// naming the key.
#include <avatar/gltf_drive.h>
#include <avatar/gltf_drive_map.h>
#include <avatar/gltf_report.h>
#include <avatar/gltf_scene.h>

#include "test_data.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <fstream>

using namespace toonface;

namespace {

// Head (jawOpen, mouthOpen, eyeBlinkLeft, smile), Teeth (jawOpen, mouthOpen), an unnamed mesh
// (mouthOpen); the presets aa (Head/mouthOpen) and happy (Head/smile), the custom expression puff
// (Teeth/mouthOpen). Two ARKit names only: the automatic map drives the presets ("vrm").
GltfScene small_scene() {
  GltfScene s;
  s.path = "small.vrm";
  s.meshes = {{"Head", {"jawOpen", "mouthOpen", "eyeBlinkLeft", "smile"}},
              {"Teeth", {"jawOpen", "mouthOpen"}},
              {"", {"mouthOpen"}}};
  VrmExpression aa, happy, puff;
  aa.name = "aa", aa.preset = true, aa.binds = {{0, 1, 1.0}};
  happy.name = "happy", happy.preset = true, happy.binds = {{0, 3, 1.0}};
  puff.name = "puff", puff.binds = {{1, 1, 1.0}};
  s.expressions = {aa, happy, puff};
  return s;
}

ArkitWeights arkit_weights(std::initializer_list<std::pair<const char*, double>> values) {
  ArkitWeights a{};
  for (const auto& [name, w] : values) a[std::size_t(arkit_index(name))] = w;
  return a;
}

GltfDriveMap with_map(const GltfScene& s, const std::string& text) {
  return parse_drive_map(text, "map.json", s, map_tracker_outputs(s));
}

std::string map_error(const GltfScene& s, const std::string& text) {
  try {
    with_map(s, text);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

// The morph targets whose weight differs between \p a and \p b, as "mesh/target" indices.
std::vector<GltfMorphRef> changed(const std::vector<Eigen::VectorXd>& a,
                                  const std::vector<Eigen::VectorXd>& b) {
  std::vector<GltfMorphRef> out;
  for (std::size_t m = 0; m < a.size(); ++m)
    for (Eigen::Index t = 0; t < a[m].size(); ++t)
      if (a[m][t] != b[m][t]) out.push_back({int(m), int(t)});
  return out;
}

bool contains(const std::vector<GltfMorphRef>& refs, GltfMorphRef r) {
  return std::find(refs.begin(), refs.end(), r) != refs.end();
}

}  // namespace

TEST(GltfDriveMap, SmallSceneOverrideMovesTheNamedTargetWithItsWeightsAndNothingElse) {
  const GltfScene s = small_scene();
  const GltfDriveMap automatic = map_tracker_outputs(s);
  ASSERT_EQ(automatic.mode, GltfDriveMode::vrm);
  const GltfDriveMap map = with_map(s, R"({"Teeth/jawOpen": {"jawOpen": 0.5, "mouth_funnel": 0.25}})");
  const ArkitWeights a = arkit_weights({{"jawOpen", 0.6}, {"mouthFunnel", 0.4}, {"eyeBlinkLeft", 1.0}});
  const std::vector<Eigen::VectorXd> before = morph_weights(s, automatic, a),
                                     after = morph_weights(s, map, a);
  EXPECT_EQ(changed(before, after), (std::vector<GltfMorphRef>{{1, 0}}));
  EXPECT_DOUBLE_EQ(after[1][0], 0.5 * 0.6 + 0.25 * 0.4);
  // The presets still drive the rest: aa moves Head/mouthOpen.
  EXPECT_GT(after[0][1], 0.0);
  EXPECT_FALSE(contains(map.undriven, {1, 0}));
  ASSERT_EQ(map.overrides.size(), 1u);
  EXPECT_EQ(map.overrides[0].targets, (std::vector<GltfMorphRef>{{1, 0}}));
  EXPECT_EQ(map.user_map, "map.json");
}

TEST(GltfDriveMap, BareNamesReachEveryMeshAndMeshKeysWinInAnyOrder) {
  const GltfScene s = small_scene();
  for (const char* text : {R"({"mouthOpen": "jawOpen", "Teeth/mouthOpen": "eyeBlinkLeft"})",
                           R"({"Teeth/mouthOpen": "eyeBlinkLeft", "mouthOpen": "jawOpen"})"}) {
    const GltfDriveMap map = with_map(s, text);
    const std::vector<Eigen::VectorXd> w = morph_weights(s, map, arkit_weights({{"jawOpen", 0.3}}));
    EXPECT_DOUBLE_EQ(w[0][1], 0.3) << text;  // Head/mouthOpen: the file's weight, not aa's on top
    EXPECT_DOUBLE_EQ(w[2][0], 0.3) << text;  // the unnamed mesh
    EXPECT_DOUBLE_EQ(w[1][1], 0.0) << text;  // Teeth/mouthOpen: its own key, eyeBlinkLeft = 0
    EXPECT_DOUBLE_EQ(morph_weights(s, map, arkit_weights({{"eyeBlinkLeft", 0.8}}))[1][1], 0.8) << text;
  }
  // An unnamed mesh is "mesh N", as avatar-info names it.
  const GltfDriveMap unnamed = with_map(s, R"({"mesh 2/mouthOpen": "cheekPuff"})");
  EXPECT_DOUBLE_EQ(morph_weights(s, unnamed, arkit_weights({{"cheekPuff", 0.9}}))[2][0], 0.9);
}

TEST(GltfDriveMap, NullEmptyStringAndEmptyObjectHoldStill) {
  const GltfScene s = small_scene();
  const ArkitWeights open = arkit_weights({{"jawOpen", 1.0}});
  ASSERT_GT(morph_weights(s, map_tracker_outputs(s), open)[0][1], 0.5);  // aa moves Head/mouthOpen
  for (const char* value : {"null", "\"\"", "{}"}) {
    // A target held still, though the aa expression binds it.
    const GltfDriveMap map = with_map(s, std::string(R"({"Head/mouthOpen": )") + value + "}");
    EXPECT_DOUBLE_EQ(morph_weights(s, map, open)[0][1], 0.0) << value;
    EXPECT_TRUE(contains(map.undriven, {0, 1})) << value;
    // An expression held still: happy no longer smiles.
    const GltfDriveMap no_happy = with_map(s, std::string(R"({"vrm:happy": )") + value + "}");
    // happy = a smile that reaches the eyes (vrm_from_arkit()).
    const ArkitWeights smile = arkit_weights({{"mouthSmileLeft", 1.0},
                                              {"mouthSmileRight", 1.0},
                                              {"cheekSquintLeft", 1.0},
                                              {"cheekSquintRight", 1.0}});
    ASSERT_GT(morph_weights(s, map_tracker_outputs(s), smile)[0][3], 0.5) << value;
    EXPECT_DOUBLE_EQ(morph_weights(s, no_happy, smile)[0][3], 0.0) << value;
    EXPECT_TRUE(contains(no_happy.undriven, {0, 3})) << value;
  }
}

TEST(GltfDriveMap, ExpressionsByNameVrmZeroNameAndCustom) {
  const GltfScene s = small_scene();
  // aa by jawOpen alone (the preset's formula subtracts the funnel), happy by its VRM 0 name, the custom
  // expression puff (undriven automatically) by cheekPuff.
  const GltfDriveMap map =
      with_map(s, R"({"vrm:aa": "jawOpen", "vrm:Joy": {"mouthSmileLeft": 1}, "vrm:puff": "cheekPuff"})");
  const ArkitWeights a =
      arkit_weights({{"jawOpen", 0.7}, {"mouthFunnel", 0.7}, {"mouthSmileLeft", 0.4}, {"cheekPuff", 0.6}});
  ASSERT_TRUE(contains(map_tracker_outputs(s).undriven, {1, 1}));
  const std::vector<double> e = vrm_expression_weights(s, map, a);
  EXPECT_DOUBLE_EQ(e[0], 0.7);
  EXPECT_DOUBLE_EQ(e[1], 0.4);
  EXPECT_DOUBLE_EQ(e[2], 0.6);
  const std::vector<Eigen::VectorXd> w = morph_weights(s, map, a);
  EXPECT_DOUBLE_EQ(w[0][1], 0.7);
  EXPECT_DOUBLE_EQ(w[0][3], 0.4);
  EXPECT_DOUBLE_EQ(w[1][1], 0.6);
  EXPECT_FALSE(contains(map.undriven, {1, 1}));
}

TEST(GltfDriveMap, WeightedSumsClampToZeroAndOne) {
  const GltfScene s = small_scene();
  const GltfDriveMap map = with_map(s, R"({"Head/jawOpen": {"jawOpen": 2.0, "mouthClose": -0.5}})");
  EXPECT_DOUBLE_EQ(morph_weights(s, map, arkit_weights({{"jawOpen", 0.8}}))[0][0], 1.0);  // 1.6
  EXPECT_DOUBLE_EQ(morph_weights(s, map, arkit_weights({{"jawOpen", 0.1}, {"mouthClose", 0.6}}))[0][0],
                   0.0);  // -0.1
  EXPECT_NEAR(morph_weights(s, map, arkit_weights({{"jawOpen", 0.2}, {"mouthClose", 0.2}}))[0][0], 0.3,
              1e-12);
  const GltfDriveMap expr = with_map(s, R"({"vrm:aa": {"jawOpen": 3}})");
  EXPECT_DOUBLE_EQ(vrm_expression_weights(s, expr, arkit_weights({{"jawOpen", 0.5}}))[0], 1.0);
}

TEST(GltfDriveMap, BadFilesGiveOneLineErrorsNamingTheFileAndTheKey) {
  const GltfScene s = small_scene();
  const struct {
    const char* text;
    std::vector<const char*> expected;  // pieces of the message
  } cases[] = {
      {R"({"mouthOpn": "jawOpen"})", {"'mouthOpn'", "no morph target", "close: mouthOpen"}},
      {R"({"Head/mouthOpn": "jawOpen"})", {"'Head/mouthOpn'", "close: Head/mouthOpen"}},
      {R"({"Lips/mouthOpen": "jawOpen"})", {"'Lips/mouthOpen'", "no mesh/morph target"}},
      {R"({"aa": "jawOpen"})", {"'aa'", "the VRM expression is 'vrm:aa'"}},
      {R"({"vrm:surprised": "jawOpen"})", {"'vrm:surprised'", "no VRM expression"}},
      {R"({"mouthOpen": "jawOpn"})", {"'mouthOpen'", "'jawOpn' is not an ARKit shape", "close: jawOpen"}},
      {R"({"mouthOpen": {"jawOpen": "1"}})", {"'mouthOpen'", "gain of 'jawOpen' is not a number"}},
      {R"({"mouthOpen": {"jawOpen": 1, "JawOpen": 1}})", {"'mouthOpen'", "are both jawOpen"}},
      {R"({"mouthOpen": 1})", {"'mouthOpen'", "expected an ARKit shape name", "not number"}},
      {R"({"mouthOpen": ["jawOpen"]})", {"'mouthOpen'", "not array"}},
      {R"({"mouthOpen": "jawOpen", "mouthOpen": null})", {"'mouthOpen'", "given twice"}},
      {R"({"vrm:happy": "mouthSmileLeft", "vrm:Joy": "mouthSmileLeft"})", {"'vrm:", "as 'vrm:"}},
      {R"({"mouthOpen": {"jawOpen": 1e999}})", {"not valid JSON"}},
      {R"({"mouthOpen": "jawOpen",})", {"not valid JSON", "line 1"}},
      {R"(["jawOpen"])", {"JSON object", "not array"}},
      {"", {"not valid JSON"}},
      {"{\"mouth\\nOpen\": 1}", {"'mouth\\x0aOpen'"}},
  };
  for (const auto& c : cases) {
    const std::string e = map_error(s, c.text);
    ASSERT_FALSE(e.empty()) << c.text << " was accepted";
    EXPECT_EQ(e.rfind("map.json: ", 0), 0u) << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
    for (const char* piece : c.expected) EXPECT_NE(e.find(piece), std::string::npos) << piece << " in: " << e;
  }
  GltfScene plain = small_scene();
  plain.expressions.clear();
  EXPECT_NE(map_error(plain, R"({"vrm:aa": "jawOpen"})").find("no VRM expressions"), std::string::npos);
  EXPECT_THROW(load_drive_map("/nonexistent/map.json", s, map_tracker_outputs(s)), std::runtime_error);
  // Comments are keys starting with "//".
  EXPECT_TRUE(map_error(s, R"({"// note": 3, "//": ["anything"]})").empty());
}

TEST(GltfDriveMap, ReportShowsTheOverridesAndItsMapReadsBackAsTheSameDrive) {
  const GltfScene s = small_scene();
  const GltfDriveMap map = with_map(
      s,
      R"({"mouthOpen": {"jawOpen": 0.5, "cheekPuff": 0.5}, "Teeth/mouthOpen": null, "vrm:puff": "cheekPuff"})");
  const nlohmann::json r = gltf_scene_report(s, map)["drive"];
  EXPECT_EQ(r["drive_map"], "map.json");
  ASSERT_EQ(r["overrides"].size(), 3u);
  EXPECT_EQ(r["overrides"][0]["key"], "mouthOpen");
  EXPECT_EQ(r["overrides"][0]["sets"], nlohmann::json({"Head/mouthOpen", "mesh 2/mouthOpen"}));
  EXPECT_EQ(r["overrides"][0]["drive"]["cheekPuff"], 0.5);
  EXPECT_TRUE(r["overrides"][1]["drive"].is_null());
  EXPECT_EQ(r["arkit"]["cheekPuff"], nlohmann::json({"Head/mouthOpen", "mesh 2/mouthOpen", "vrm:puff"}));
  EXPECT_EQ(r["vrm_presets"], nlohmann::json({"aa", "happy"}));
  // "map" is a drive map file of the same drive (the presets aside, which keep their automatic drive).
  const GltfDriveMap back = with_map(s, r["map"].dump());
  for (const ArkitWeights& a : {arkit_weights({{"jawOpen", 0.4}, {"cheekPuff", 0.9}}),
                                arkit_weights({{"mouthSmileLeft", 0.7}, {"mouthSmileRight", 0.5}})})
    EXPECT_TRUE(changed(morph_weights(s, map, a), morph_weights(s, back, a)).empty());
  EXPECT_EQ(back.undriven, map.undriven);
}

TEST(GltfDriveMap, ReadyPlayerMeOverrideMovesOneMeshTargetAndNullStopsTheJaw) {
  TOONFACE_REQUIRE_DATA("avatars/rpm-brunette-t.glb");
  const GltfScene rpm = load_gltf_scene(test::data_file("avatars/rpm-brunette-t.glb"));
  const GltfDriveMap automatic = map_tracker_outputs(rpm);
  ASSERT_EQ(automatic.mode, GltfDriveMode::arkit);
  const int head = int(std::find_if(rpm.meshes.begin(), rpm.meshes.end(),
                                    [](const GltfMesh& m) { return m.name == "Wolf3D_Head"; }) -
                       rpm.meshes.begin());
  ASSERT_LT(head, int(rpm.meshes.size()));
  const auto& names = rpm.meshes[std::size_t(head)].target_names;
  const int aa = int(std::find(names.begin(), names.end(), "viseme_aa") - names.begin());
  ASSERT_LT(aa, int(names.size()));

  const ArkitWeights a = arkit_weights({{"jawOpen", 0.6}, {"mouthFunnel", 0.2}, {"eyeBlinkRight", 0.9}});
  const GltfDriveMap viseme = parse_drive_map(
      R"({"Wolf3D_Head/viseme_aa": {"jawOpen": 0.5, "mouthFunnel": 0.5}})", "rpm.json", rpm, automatic);
  const std::vector<Eigen::VectorXd> before = morph_weights(rpm, automatic, a);
  const std::vector<Eigen::VectorXd> after = morph_weights(rpm, viseme, a);
  EXPECT_EQ(changed(before, after), (std::vector<GltfMorphRef>{{head, aa}}));
  EXPECT_DOUBLE_EQ(after[std::size_t(head)][aa], 0.5 * 0.6 + 0.5 * 0.2);
  EXPECT_EQ(viseme.undriven.size(), automatic.undriven.size() - 1);

  // null: jawOpen no longer moves any of the four meshes; the rest still does.
  const GltfDriveMap still = parse_drive_map(R"({"jawOpen": null})", "rpm.json", rpm, automatic);
  const std::vector<Eigen::VectorXd> held = morph_weights(rpm, still, a);
  const std::vector<GltfMorphRef> moved = changed(before, held);
  EXPECT_EQ(moved.size(), 4u);  // head, teeth, both eyes
  for (const GltfMorphRef& r : moved) {
    EXPECT_EQ(rpm.meshes[std::size_t(r.mesh)].target_names[std::size_t(r.target)], "jawOpen");
    EXPECT_DOUBLE_EQ(held[std::size_t(r.mesh)][r.target], 0.0);
    EXPECT_TRUE(contains(still.undriven, r));
  }
  EXPECT_TRUE(gltf_scene_report(rpm, still)["drive"]["arkit"].count("eyeBlinkRight"));
  EXPECT_FALSE(gltf_scene_report(rpm, still)["drive"]["arkit"].count("jawOpen"));

  // The example file of the docs is a valid map for this avatar.
  const GltfDriveMap example =
      load_drive_map(test::source_file("docs/examples/drive-map.json"), rpm, automatic);
  EXPECT_FALSE(example.overrides.empty());
  const std::vector<Eigen::VectorXd> smile =
      morph_weights(rpm, example, arkit_weights({{"mouthSmileLeft", 0.5}, {"tongueOut", 1.0}}));
  const int smile_left = int(std::find(names.begin(), names.end(), "mouthSmileLeft") - names.begin());
  const int tongue = int(std::find(names.begin(), names.end(), "tongueOut") - names.begin());
  EXPECT_DOUBLE_EQ(smile[std::size_t(head)][smile_left], 0.65);  // gain 1.3
  EXPECT_DOUBLE_EQ(smile[std::size_t(head)][tongue], 0.0);       // null
}
