// load_gltf_scene() on real avatars (Ready Player Me glb, VRM 1.0 samples) and on small glTF files
// written here (sparse morph targets, quantized attributes, strips, broken files), the drive map and
// the ARKit spellings.
#include <avatar/gltf_drive.h>
#include <avatar/gltf_report.h>
#include <avatar/gltf_scene.h>

#include "test_data.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstring>

using namespace toonface;

namespace {

// A glTF JSON file whose one buffer is \p bytes as a data: URI.
std::string base64(const std::vector<std::uint8_t>& in) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < in.size(); i += 3) {
    const std::uint32_t v = (std::uint32_t(in[i]) << 16) |
                            (i + 1 < in.size() ? std::uint32_t(in[i + 1]) << 8 : 0) |
                            (i + 2 < in.size() ? in[i + 2] : 0);
    out += k[(v >> 18) & 63];
    out += k[(v >> 12) & 63];
    out += i + 1 < in.size() ? k[(v >> 6) & 63] : '=';
    out += i + 2 < in.size() ? k[v & 63] : '=';
  }
  return out;
}

template <typename T>
void put(std::vector<std::uint8_t>& b, std::initializer_list<T> values) {
  for (T v : values) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
    b.insert(b.end(), p, p + sizeof(T));
  }
}

// A quad (4 vertices) as a triangle strip, UVs as normalized unsigned shorts, one sparse morph target
// "JawOpen" moving vertex 2 up by 0.5, and one named "Blendshape.eyeBlink_L" with no data (zeros).
struct QuadFile {
  nlohmann::json gltf;
  std::vector<std::uint8_t> buffer;
  QuadFile() {
    put<float>(buffer, {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0});              // 0: positions, 48 bytes
    put<std::uint16_t>(buffer, {0, 0, 65535, 0, 0, 65535, 65535, 65535});  // 48: uvs, 16 bytes
    put<std::uint16_t>(buffer, {0, 1, 2, 3});                              // 64: strip indices, 8 bytes
    put<std::uint32_t>(buffer, {2});                                       // 72: sparse index
    put<float>(buffer, {0, 0.5f, 0});                                      // 76: sparse value
    gltf = {
        {"asset", {{"version", "2.0"}, {"generator", "toonface test"}}},
        {"scene", 0},
        {"scenes", {{{"nodes", {0}}}}},
        {"nodes", {{{"name", "Head"}, {"mesh", 0}, {"translation", {0, 1.5, 0}}}}},
        {"meshes",
         {{{"name", "Face"},
           {"extras", {{"targetNames", {"JawOpen", "Blendshape.eyeBlink_L"}}}},
           {"primitives",
            {{{"attributes", {{"POSITION", 0}, {"TEXCOORD_0", 1}}},
              {"indices", 2},
              {"mode", 5},
              {"targets", {{{"POSITION", 3}}, {{"POSITION", 4}}}}}}}}}},
        {"buffers", {{{"byteLength", buffer.size()}, {"uri", ""}}}},
        {"bufferViews",
         {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 48}},
          {{"buffer", 0}, {"byteOffset", 48}, {"byteLength", 16}},
          {{"buffer", 0}, {"byteOffset", 64}, {"byteLength", 8}},
          {{"buffer", 0}, {"byteOffset", 72}, {"byteLength", 4}},
          {{"buffer", 0}, {"byteOffset", 76}, {"byteLength", 12}}}},
        {"accessors",
         {{{"bufferView", 0},
           {"componentType", 5126},
           {"count", 4},
           {"type", "VEC3"},
           {"min", {0, 0, 0}},
           {"max", {1, 1, 0}}},
          {{"bufferView", 1}, {"componentType", 5123}, {"normalized", true}, {"count", 4}, {"type", "VEC2"}},
          {{"bufferView", 2}, {"componentType", 5123}, {"count", 4}, {"type", "SCALAR"}},
          {{"componentType", 5126},
           {"count", 4},
           {"type", "VEC3"},
           {"sparse",
            {{"count", 1},
             {"indices", {{"bufferView", 3}, {"componentType", 5125}}},
             {"values", {{"bufferView", 4}}}}}},
          {{"componentType", 5126}, {"count", 4}, {"type", "VEC3"}}}}};
  }
  std::vector<std::uint8_t> bytes() {
    gltf["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64(buffer);
    const std::string text = gltf.dump();
    return {text.begin(), text.end()};
  }
};

std::string load_error(const std::vector<std::uint8_t>& bytes) {
  try {
    load_gltf_scene(bytes, "test.gltf", "");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(ArkitSpelling, CommonSpellingsFindTheShape) {
  const int blink = arkit_index("eyeBlinkLeft");
  for (const char* s : {"eyeBlinkLeft", "EyeBlinkLeft", "eyeBlink_L", "EYEBLINK_L", "Blendshape.eyeBlinkLeft",
                        "blendShape1.eyeBlinkLeft", "ARKit:eye_blink_left"})
    EXPECT_EQ(arkit_index_any_spelling(s), blink) << s;
  EXPECT_EQ(arkit_index_any_spelling("JawOpen"), arkit_index("jawOpen"));
  EXPECT_EQ(arkit_index_any_spelling("mouthSmile_R"), arkit_index("mouthSmileRight"));
  for (const char* s : {"", "viseme_aa", "Fcl_EYE_Close_L", "eyeBlink", "Blendshape."})
    EXPECT_EQ(arkit_index_any_spelling(s), -1) << s;
}

TEST(GltfScene, QuadWithSparseTargetsQuantizedUvsAndAStrip) {
  QuadFile f;
  const GltfScene s = load_gltf_scene(f.bytes(), "quad.gltf", "");
  ASSERT_EQ(s.primitives.size(), 1u);
  const GltfPrimitive& p = s.primitives[0];
  EXPECT_EQ(p.triangles.rows(), 2);  // the strip 0 1 2 3: (0 1 2) and, as the spec orders it, (1 3 2)
  EXPECT_EQ(p.triangles.row(1), Eigen::RowVector3i(1, 3, 2));
  EXPECT_DOUBLE_EQ(p.uvs(3, 0), 1.0);  // 65535 normalized
  ASSERT_EQ(p.targets.size(), 2u);
  EXPECT_DOUBLE_EQ(p.targets[0].positions(2, 1), 0.5);  // the sparse value, on vertex 2 only
  EXPECT_DOUBLE_EQ(p.targets[0].positions.cwiseAbs().sum(), 0.5);
  EXPECT_DOUBLE_EQ(s.nodes[0].world(1, 3), 1.5);
  EXPECT_EQ(s.bones.head, 0);
  EXPECT_EQ(s.bones.source, "names");
  const GltfDriveMap d = map_tracker_outputs(s);
  EXPECT_EQ(d.arkit[std::size_t(arkit_index("jawOpen"))], (std::vector<GltfMorphRef>{{0, 0}}));
  EXPECT_EQ(d.arkit[std::size_t(arkit_index("eyeBlinkLeft"))], (std::vector<GltfMorphRef>{{0, 1}}));
  EXPECT_EQ(d.mode, "pose");  // 2 ARKit shapes are not perfect sync, and there are no VRM presets
}

TEST(GltfScene, BrokenFilesGiveOneLineErrorsNamingThePart) {
  {
    QuadFile f;
    f.gltf["extensionsRequired"] = {"EXT_meshopt_compression"};
    EXPECT_NE(load_error(f.bytes()).find("EXT_meshopt_compression"), std::string::npos);
  }
  {
    QuadFile f;
    f.gltf["bufferViews"][0]["byteLength"] = 40;  // POSITION needs 48
    EXPECT_NE(load_error(f.bytes()).find("POSITION"), std::string::npos) << load_error(f.bytes());
  }
  {
    QuadFile f;
    std::memcpy(f.buffer.data() + 64 + 6, "\x09\x00", 2);  // index 9 of 4 vertices
    EXPECT_NE(load_error(f.bytes()).find("index 9"), std::string::npos) << load_error(f.bytes());
  }
  {
    QuadFile f;
    std::memcpy(f.buffer.data() + 72, "\x07\x00\x00\x00", 4);  // sparse index 7 of 4
    EXPECT_NE(load_error(f.bytes()).find("sparse index"), std::string::npos) << load_error(f.bytes());
  }
  {
    QuadFile f;
    f.gltf["meshes"][0]["primitives"][0]["mode"] = 1;  // lines only: nothing to draw
    EXPECT_NE(load_error(f.bytes()).find("no triangle mesh"), std::string::npos) << load_error(f.bytes());
  }
  const std::vector<std::uint8_t> bad_magic = {'g', 'l', 'T', 'F', 1, 0, 0, 0, 20, 0, 0, 0};
  EXPECT_NE(load_error(bad_magic).find("truncated"), std::string::npos) << load_error(bad_magic);
  const std::string text = "{\"asset\": {\"version\": \"2.0\"";
  EXPECT_NE(load_error({text.begin(), text.end()}).find("malformed"), std::string::npos);
  EXPECT_THROW(load_gltf_scene("/nonexistent/avatar.glb"), std::runtime_error);
}

TEST(GltfScene, ReadyPlayerMeAvatarHasItsMeshesBonesAndTheArkitShapesOnEveryFaceMesh) {
  TOONFACE_REQUIRE_DATA("avatars/rpm-brunette-t.glb");
  const GltfScene s = load_gltf_scene(test::data_file("avatars/rpm-brunette-t.glb"));
  EXPECT_EQ(s.meshes.size(), 10u);
  ASSERT_EQ(s.skins.size(), 1u);
  EXPECT_EQ(s.skins[0].joints.size(), 67u);
  ASSERT_GE(s.bones.head, 0);
  EXPECT_EQ(s.nodes[std::size_t(s.bones.head)].name, "Head");
  EXPECT_GE(s.bones.left_eye, 0);
  // A standing adult: the head bone 1.4-1.9 m above the feet.
  const double head_y = s.nodes[std::size_t(s.bones.head)].world(1, 3);
  EXPECT_GT(head_y, 1.4);
  EXPECT_LT(head_y, 1.9);
  // The skin's rest pose is the mesh as stored: joint world * inverse bind ~ identity for the head.
  for (std::size_t j = 0; j < s.skins[0].joints.size(); ++j)
    if (s.skins[0].joints[j] == s.bones.head) {
      const Eigen::Matrix4d m = s.nodes[std::size_t(s.bones.head)].world * s.skins[0].inverse_bind[j];
      EXPECT_LT((m - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff(), 1e-3) << m;
    }
  const GltfDriveMap d = map_tracker_outputs(s);
  EXPECT_EQ(d.mode, "arkit");
  EXPECT_EQ(d.arkit_shapes_found, 52);
  EXPECT_EQ(d.arkit[std::size_t(arkit_index("jawOpen"))].size(), 4u);  // head, teeth, both eyes
  EXPECT_EQ(d.undriven.size(), 60u);                                   // the 15 visemes on those 4 meshes
  const nlohmann::json r = gltf_scene_report(s, d);
  EXPECT_EQ(r["drive"]["arkit"]["jawOpen"][0], "EyeLeft/jawOpen");
  EXPECT_EQ(r["images"]["count"], 17);
}

TEST(GltfScene, VrmOneSamplesHaveTheirHumanoidAndBinaryExpressions) {
  TOONFACE_REQUIRE_DATA("avatars/vrm-samples/VRMC_vrm_expressions_isBinary_Overrides");
  const GltfScene s =
      load_gltf_scene(test::data_file("avatars/vrm-samples/VRMC_vrm_expressions_isBinary_Overrides/"
                                      "VRMC_vrm_expressions_isBinary_Overrides.vrm"));
  EXPECT_EQ(s.vrm, "1.0");
  EXPECT_EQ(s.bones.source, "VRMC_vrm");
  EXPECT_GE(s.bones.head, 0);
  EXPECT_EQ(s.look_at_type, "expression");
  const auto happy = std::find_if(s.expressions.begin(), s.expressions.end(),
                                  [](const VrmExpression& e) { return e.name == "happy"; });
  ASSERT_NE(happy, s.expressions.end());
  EXPECT_TRUE(happy->preset);
  EXPECT_TRUE(happy->is_binary);
  EXPECT_EQ(happy->override_blink, "blend");
  EXPECT_GT(happy->texture_transform_binds, 0);
  EXPECT_EQ(map_tracker_outputs(s).mode, "vrm");
}
