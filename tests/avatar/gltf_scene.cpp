// load_gltf_scene() on real avatars (Ready Player Me glb, VRM 1.0 samples) and on small glTF files
// written here (sparse morph targets, quantized attributes, strips, broken files), the drive map and
// the ARKit spellings.
#include <avatar/gltf_drive.h>
#include <avatar/gltf_images.h>
#include <avatar/gltf_pose.h>
#include <avatar/gltf_report.h>
#include <avatar/gltf_scene.h>

#include "test_data.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>

#include <opencv2/imgcodecs.hpp>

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
  EXPECT_EQ(d.mode,
            GltfDriveMode::pose);  // 2 ARKit shapes are not perfect sync, and there are no VRM presets
}

TEST(GltfScene, BrokenFilesGiveOneLineErrorsNamingThePart) {
  {
    QuadFile f;
    f.gltf["extensionsRequired"] = {"KHR_draco_mesh_compression"};
    EXPECT_NE(load_error(f.bytes()).find("KHR_draco_mesh_compression"), std::string::npos);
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
    f.gltf["images"] = {{{"bufferView", 4}, {"mimeType", "image/png"}}};
    f.gltf["bufferViews"][4]["byteOffset"] = 80;  // 80 + 12 is past the 88-byte buffer
    EXPECT_NE(load_error(f.bytes()).find("image 0's bufferView"), std::string::npos) << load_error(f.bytes());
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
  EXPECT_EQ(d.mode, GltfDriveMode::arkit);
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
  EXPECT_EQ(happy->texture_transforms.size(), 2u);
  EXPECT_EQ(map_tracker_outputs(s).mode, GltfDriveMode::vrm);
}

TEST(GltfPoser, ReadyPlayerMeRestPoseTurnedHeadAndOpenJaw) {
  TOONFACE_REQUIRE_DATA("avatars/rpm-brunette-t.glb");
  const GltfScene s = load_gltf_scene(test::data_file("avatars/rpm-brunette-t.glb"));
  GltfPoser poser(s);
  std::size_t head = 0, feet = 0;
  for (std::size_t k = 0; k < s.primitives.size(); ++k) {
    if (s.meshes[std::size_t(s.primitives[k].mesh)].name == "Wolf3D_Head") head = k;
    if (s.meshes[std::size_t(s.primitives[k].mesh)].name == "Wolf3D_Outfit_Footwear") feet = k;
  }
  // At rest, skinning gives back the stored vertices within millimetres (RPM's rest pose differs from
  // its bind pose by a few: 6 mm at most; matrices read transposed would be off by metres).
  const Points rest_head = poser.positions()[head], rest_feet = poser.positions()[feet];
  EXPECT_LT((rest_head - s.primitives[head].positions).cwiseAbs().maxCoeff(), 0.01);
  Eigen::Index nose = 0, chin = 0;
  rest_head.col(2).maxCoeff(&nose);  // the nose tip is the head's most forward (+Z) point
  const Eigen::AlignedBox3d box = poser.head_box();
  ASSERT_FALSE(box.isEmpty());
  EXPECT_TRUE(box.contains(rest_head.row(nose).transpose()));
  EXPECT_GT(box.sizes().y(), 0.18);  // a head: about 0.25 m tall
  EXPECT_LT(box.sizes().y(), 0.40);

  // Yaw 30 degrees: the nose goes to the viewer's right (+X) by about sin(30) x its distance to the
  // neck's axis; the feet do not move.
  poser.pose({}, gltf_head_rotation(0.5236, 0, 0));
  EXPECT_GT(poser.positions()[head](nose, 0) - rest_head(nose, 0), 0.03);
  EXPECT_LT((poser.positions()[feet] - rest_feet).cwiseAbs().maxCoeff(), 1e-9);
  // Pitch down: the nose goes down.
  poser.pose({}, gltf_head_rotation(0, 0.35, 0));
  EXPECT_LT(poser.positions()[head](nose, 1) - rest_head(nose, 1), -0.02);

  // jawOpen 1 on every mesh that has it: the chin (lowest point in front) goes down.
  const int jaw = [&] {
    const auto& names = s.meshes[std::size_t(s.primitives[head].mesh)].target_names;
    return int(std::find(names.begin(), names.end(), "jawOpen") - names.begin());
  }();
  std::vector<Eigen::VectorXd> weights(s.meshes.size());
  for (std::size_t m = 0; m < s.meshes.size(); ++m) {
    weights[m] = Eigen::VectorXd::Zero(Eigen::Index(s.meshes[m].target_names.size()));
    if (weights[m].size() > jaw) weights[m][jaw] = 1.0;
  }
  Eigen::VectorXd front = rest_head.col(1);
  for (Eigen::Index v = 0; v < front.size(); ++v)
    if (rest_head(v, 2) < rest_head(nose, 2) - 0.05) front[v] = 1e9;  // only the face's front
  front.minCoeff(&chin);
  poser.pose(weights, Eigen::Matrix3d::Identity());
  EXPECT_LT(poser.positions()[head](chin, 1) - rest_head(chin, 1), -0.01);
}

TEST(GltfDrive, MorphWeightsFollowArkitNamesOrTheVrmPresets) {
  // A VRM 0.x seed of the fuzz corpus: presets A (jawOpen target, weight 100) and Blink_L (the same
  // target, weight 60), Joy without binds.
  const GltfScene s = load_gltf_scene(test::source_file("tests/fuzz/corpus/glb/vrm0_skinned.vrm"));
  const GltfDriveMap map = map_tracker_outputs(s);
  ASSERT_EQ(map.mode, GltfDriveMode::vrm);
  ArkitWeights a{};
  a[std::size_t(arkit_index("eyeBlinkLeft"))] = 1.0;  // a wink: Blink 0, Blink_L 1
  std::vector<Eigen::VectorXd> w = morph_weights(s, map, a);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NEAR(w[0][0], 0.6, 1e-12);
  a[std::size_t(arkit_index("jawOpen"))] = 1.0;  // and the mouth open: A 1, the sum clamped
  EXPECT_DOUBLE_EQ(morph_weights(s, map, a)[0][0], 1.0);

  TOONFACE_REQUIRE_DATA("avatars/rpm-brunette-t.glb");
  const GltfScene rpm = load_gltf_scene(test::data_file("avatars/rpm-brunette-t.glb"));
  const GltfDriveMap d = map_tracker_outputs(rpm);
  ArkitWeights b{};
  b[std::size_t(arkit_index("jawOpen"))] = 0.7;
  const std::vector<Eigen::VectorXd> rw = morph_weights(rpm, d, b);
  int set = 0;
  for (std::size_t m = 0; m < rpm.meshes.size(); ++m)
    for (Eigen::Index t = 0; t < rw[m].size(); ++t)
      if (rw[m][t] != 0.0) {
        EXPECT_EQ(rpm.meshes[m].target_names[std::size_t(t)], "jawOpen");
        EXPECT_DOUBLE_EQ(rw[m][t], 0.7);
        ++set;
      }
  EXPECT_EQ(set, 4);  // head, teeth, both eyes
}

TEST(GltfImages, DecodesTheAvatarsJpegsAndPngsAWebpAndRefusesJunk) {
  // WebP (lossless, written by ffmpeg's libwebp) from a known 16 x 8 pattern: the same pixels back.
  const std::string dir = ::testing::TempDir();
  cv::Mat pattern(8, 16, CV_8UC3);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 16; ++x) pattern.at<cv::Vec3b>(y, x) = cv::Vec3b(uchar(16 * x), uchar(32 * y), 200);
  ASSERT_TRUE(cv::imwrite(dir + "/pattern.png", pattern));
  ASSERT_EQ(std::system(("ffmpeg -loglevel error -y -i " + dir + "/pattern.png -c:v libwebp -lossless 1 " +
                         dir + "/pattern.webp")
                            .c_str()),
            0);
  std::ifstream in(dir + "/pattern.webp", std::ios::binary);
  GltfImage webp;
  webp.name = "pattern";
  webp.bytes.assign(std::istreambuf_iterator<char>(in), {});
  const Image decoded = decode_gltf_image(webp);
  ASSERT_EQ(decoded.width, 16);
  ASSERT_EQ(decoded.height, 8);
  const std::uint8_t* px = decoded.rgba.data() + 4 * (3 * 16 + 5);  // x 5, y 3: RGBA of BGR (80, 96, 200)
  EXPECT_EQ(px[0], 200);
  EXPECT_EQ(px[1], 96);
  EXPECT_EQ(px[2], 80);
  EXPECT_EQ(px[3], 255);

  GltfImage junk;
  junk.name = "junk";
  junk.bytes = {'R', 'I', 'F', 'F', 0, 0, 0, 0, 'W', 'E', 'B', 'P', 1, 2, 3};
  EXPECT_THROW(decode_gltf_image(junk), std::runtime_error);
  junk.bytes = {1, 2, 3, 4};
  try {
    decode_gltf_image(junk);
    ADD_FAILURE() << "junk decoded";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("image 'junk'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(decode_gltf_image(GltfImage{}), std::runtime_error);

  TOONFACE_REQUIRE_DATA("avatars/rpm-brunette-t.glb");
  const GltfScene rpm = load_gltf_scene(test::data_file("avatars/rpm-brunette-t.glb"));
  int large = 0;  // RPM also has 2 x 2 and 8 x 8 flat-colour textures
  for (const GltfImage& im : rpm.images) {
    const Image rgba = decode_gltf_image(im);
    EXPECT_GT(rgba.width, 0) << im.name;
    EXPECT_EQ(rgba.rgba.size(), std::size_t(rgba.width) * rgba.height * 4) << im.name;
    large += rgba.width >= 512;
  }
  EXPECT_GE(large, 10);
}

TEST(GltfPoser, ATPosesArmsAreLoweredAndItsHeadStays) {
  TOONFACE_REQUIRE_DATA("avatars/rpm-brunette-t.glb");
  const GltfScene s = load_gltf_scene(test::data_file("avatars/rpm-brunette-t.glb"));
  ASSERT_GE(s.bones.left_upper_arm, 0);
  ASSERT_GE(s.bones.right_upper_arm, 0);
  const GltfPoser t_pose(s), lowered(s, 0.5, 70);
  auto hand = [&](const GltfPoser& p, const char* name) -> Eigen::Vector3d {
    for (std::size_t i = 0; i < s.nodes.size(); ++i)
      if (s.nodes[i].name == name) return p.node_worlds()[i].topRightCorner<3, 1>();
    ADD_FAILURE() << "no node " << name;
    return Eigen::Vector3d::Zero();
  };
  for (const char* name : {"LeftHand", "RightHand"}) {
    const Eigen::Vector3d a = hand(t_pose, name), b = hand(lowered, name);
    const Eigen::Vector3d shoulder =
        s.nodes[size_t(name[0] == 'L' ? s.bones.left_upper_arm : s.bones.right_upper_arm)]
            .world.topRightCorner<3, 1>();
    // 70 degrees below the shoulder, the arm's length kept, on the same side.
    const Eigen::Vector3d d = b - shoulder;
    EXPECT_NEAR(std::atan2(-d.y(), std::abs(d.x())) * 180 / M_PI, 70, 3) << name;
    EXPECT_NEAR(d.norm(), (a - shoulder).norm(), 1e-6) << name;
    EXPECT_GT(d.x() * (a - shoulder).x(), 0) << name;
  }
  EXPECT_LT((t_pose.node_worlds()[size_t(s.bones.head)] - lowered.node_worlds()[size_t(s.bones.head)]).norm(),
            1e-9);
}
