// A user's glTF file with morph targets put on its face mesh (avatar/gltf_face.h, avatar/gltf_edit.h): the
// face is the mesh on the head bone; a target written for a world displacement moves the skinned rest
// vertices by exactly that displacement; everything else of the file stays (JSON members, extensions,
// the binary chunk byte for byte); .gltf files with external buffers and images become one .glb; meshopt
// files keep their compressed views; broken input gives one line naming the file.
#include <avatar/avatar_format.h>
#include <avatar/gltf_drive.h>
#include <avatar/gltf_edit.h>
#include <avatar/gltf_face.h>
#include <avatar/gltf_pose.h>
#include <avatar/gltf_scene.h>

#include "file_bytes.h"
#include "meshopt_glb.h"
#include "test_data.h"

#include <gtest/gtest.h>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>

using namespace toonface;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

// Appends floats or ints to bin (4-byte aligned), returns the bufferView index.
template <class T>
int add_view(json& gltf, std::vector<std::uint8_t>& bin, const std::vector<T>& data) {
  while (bin.size() % 4) bin.push_back(0);
  gltf["bufferViews"].push_back(
      {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", data.size() * sizeof(T)}});
  const auto* p = reinterpret_cast<const std::uint8_t*>(data.data());
  bin.insert(bin.end(), p, p + data.size() * sizeof(T));
  return int(gltf["bufferViews"].size()) - 1;
}

int add_accessor(json& gltf, int view, int component, std::size_t count, const char* type) {
  gltf["accessors"].push_back(
      {{"bufferView", view}, {"componentType", component}, {"count", count}, {"type", type}});
  return int(gltf["accessors"].size()) - 1;
}

// An n x n grid mesh skinned to skin slots (a, b) with weights (1 - w, w), as a glTF mesh.
void add_grid_mesh(json& gltf, std::vector<std::uint8_t>& bin, const char* name, int n, double size,
                   double y0, int a, int b, float w) {
  std::vector<float> pos, uv, weights;
  std::vector<std::uint16_t> joints;
  std::vector<std::uint32_t> idx;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      pos.insert(pos.end(), {float(size * x / (n - 1) - size / 2), float(y0 + size * y / (n - 1)),
                             float(0.02 * std::sin(x + y))});
      uv.insert(uv.end(), {float(x) / float(n - 1), float(y) / float(n - 1)});
      joints.insert(joints.end(), {std::uint16_t(a), std::uint16_t(b), 0, 0});
      weights.insert(weights.end(), {1.0f - w, w, 0.0f, 0.0f});
    }
  for (int y = 0; y + 1 < n; ++y)
    for (int x = 0; x + 1 < n; ++x) {
      const std::uint32_t i = std::uint32_t(y * n + x), j = i + 1, k = i + std::uint32_t(n), l = k + 1;
      idx.insert(idx.end(), {i, j, l, i, l, k});
    }
  const std::size_t count = std::size_t(n * n);
  const int p = add_accessor(gltf, add_view(gltf, bin, pos), 5126, count, "VEC3");
  gltf["accessors"][std::size_t(p)]["min"] = {-size / 2, y0, -0.02};
  gltf["accessors"][std::size_t(p)]["max"] = {size / 2, y0 + size, 0.02};
  json attributes = {{"POSITION", p},
                     {"TEXCOORD_0", add_accessor(gltf, add_view(gltf, bin, uv), 5126, count, "VEC2")},
                     {"JOINTS_0", add_accessor(gltf, add_view(gltf, bin, joints), 5123, count, "VEC4")},
                     {"WEIGHTS_0", add_accessor(gltf, add_view(gltf, bin, weights), 5126, count, "VEC4")}};
  const int indices = add_accessor(gltf, add_view(gltf, bin, idx), 5125, idx.size(), "SCALAR");
  gltf["meshes"].push_back(
      {{"name", name},
       {"primitives", {{{"attributes", attributes}, {"indices", indices}, {"material", 0}}}}});
}

// A small avatar: Root (turned, scaled, moved) > Head bone > HairBone (turned); mesh 0 "Face" (6 x 6) skinned
// mostly to Head, mesh 1 "Hair" (8 x 8) to HairBone; inverse bind matrices that are not the joints' inverse
// worlds (so the rest pose is not the stored vertices); a material with an embedded PNG; extensions and
// members tinygltf does not model.
struct TestAvatar {
  json gltf;
  std::vector<std::uint8_t> bin;
  std::vector<std::uint8_t> png;
  std::vector<std::uint8_t> bytes() const { return test::glb_bytes(gltf, bin); }
};

TestAvatar test_avatar() {
  TestAvatar t;
  json& g = t.gltf;
  g = {{"asset", {{"version", "2.0"}, {"generator", "toonface gltf_edit test"}}},
       {"extensionsUsed", {"VRMC_vrm"}},
       {"extensions", {{"VRMC_vrm", {{"specVersion", "1.0"}, {"meta", {{"references", json::array()}}}}}}},
       {"x-unknown", {{"kept", true}}},
       {"scene", 0},
       {"scenes", {{{"nodes", {0}}}}},
       {"bufferViews", json::array()},
       {"accessors", json::array()},
       {"meshes", json::array()}};
  add_grid_mesh(g, t.bin, "Face", 6, 0.2, 1.5, 0, 1, 0.25f);
  add_grid_mesh(g, t.bin, "Hair", 8, 0.3, 1.6, 1, 1, 0.0f);
  const Eigen::Quaterniond root(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY()));
  const Eigen::Quaterniond hair(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()));
  g["nodes"] = {{{"name", "Root"},
                 {"translation", {0.1, -0.2, 0.3}},
                 {"rotation", {root.x(), root.y(), root.z(), root.w()}},
                 {"scale", {0.5, 0.5, 0.5}},
                 {"children", {1, 3, 4}}},
                {{"name", "Head"}, {"translation", {0, 1.4, 0}}, {"children", {2}}},
                {{"name", "HairBone"},
                 {"translation", {0, 0.1, 0}},
                 {"rotation", {hair.x(), hair.y(), hair.z(), hair.w()}}},
                {{"name", "FaceNode"}, {"mesh", 0}, {"skin", 0}, {"weights", json::array()}},
                {{"name", "HairNode"}, {"mesh", 1}, {"skin", 0}}};
  // Inverse bind matrices: identity for Head, a shift for HairBone (column-major).
  std::vector<float> ibm = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0,     0, 1,
                            1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -0.1f, 0, 1};
  g["skins"] = {{{"joints", {1, 2}},
                 {"inverseBindMatrices", add_accessor(g, add_view(g, t.bin, ibm), 5126, 2, "MAT4")}}};
  // A 1 x 1 PNG (skin colour), embedded.
  t.png = {0x89, 0x50, 0x4E, 0x47, 0x0D, 0x0A, 0x1A, 0x0A, 0x00, 0x00, 0x00, 0x0D, 0x49, 0x48,
           0x44, 0x52, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x01, 0x08, 0x02, 0x00, 0x00,
           0x00, 0x90, 0x77, 0x53, 0xDE, 0x00, 0x00, 0x00, 0x0C, 0x49, 0x44, 0x41, 0x54, 0x08,
           0xD7, 0x63, 0xF8, 0xDF, 0xA0, 0x0F, 0x00, 0x04, 0xF8, 0x02, 0x4F, 0x4F, 0x5C, 0x8B,
           0x0D, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4E, 0x44, 0xAE, 0x42, 0x60, 0x82};
  g["images"] = {{{"name", "skin"}, {"mimeType", "image/png"}, {"bufferView", add_view(g, t.bin, t.png)}}};
  g["textures"] = {{{"source", 0}}};
  g["materials"] = {{{"name", "skin"},
                     {"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}, {"texCoord", 0}}}}},
                     {"extras", {{"note", "kept"}}}}};
  while (t.bin.size() % 4) t.bin.push_back(0);
  g["buffers"] = {{{"byteLength", t.bin.size()}}};
  return t;
}

json json_of(const std::vector<std::uint8_t>& glb) {
  std::uint32_t length = 0;
  std::memcpy(&length, glb.data() + 12, 4);
  return json::parse(glb.begin() + 20, glb.begin() + 20 + length);
}

std::vector<std::uint8_t> bin_of(const std::vector<std::uint8_t>& glb) {
  std::uint32_t length = 0, bin_length = 0;
  std::memcpy(&length, glb.data() + 12, 4);
  std::memcpy(&bin_length, glb.data() + 20 + length, 4);
  return {glb.begin() + 28 + length, glb.begin() + 28 + length + bin_length};
}

// A smooth world displacement of every face vertex.
Points wave(const GltfFace& face, double amount) {
  Points d(face.rest.vertex_count(), 3);
  for (int v = 0; v < d.rows(); ++v)
    d.row(v) << amount * std::sin(3 * v), -amount * (v % 5) / 5.0, 0.5 * amount * std::cos(v);
  return d;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

const auto& read_bytes = test::read_file_bytes;
const auto& write_bytes = test::write_file_bytes;

}  // namespace

TEST(GltfFace, IsTheMeshOnTheHeadBoneOrTheOneNamed) {
  const TestAvatar t = test_avatar();
  const GltfScene scene = load_gltf_scene(t.bytes(), "avatar.glb", "");
  ASSERT_EQ(scene.bones.head, 1);
  const GltfFace face = find_gltf_face(scene);
  EXPECT_EQ(face.name, "Face");
  EXPECT_EQ(face.rest.vertex_count(), 36);
  EXPECT_EQ(face.rest.triangle_count(), 50);
  EXPECT_NE(face.reason.find("head bone 'Head' (36 of its 36)"), std::string::npos) << face.reason;
  EXPECT_EQ(find_gltf_face(scene, "Hair").name, "Hair");
  EXPECT_EQ(find_gltf_face(scene, "mesh 1").name, "Hair");
  EXPECT_EQ(error_of([&] { find_gltf_face(scene, "Beard"); }),
            "avatar.glb: no mesh named 'Beard' (meshes: Face, Hair)");
  // The rest pose is the poser's, not the stored vertices (the root turns, scales and moves them).
  const GltfPoser poser(scene);
  ASSERT_EQ(face.primitives.size(), 1u);
  const std::size_t k = std::size_t(face.primitives[0]);  // the scene lists the hair first (depth first)
  EXPECT_EQ(scene.primitives[k].mesh, 0);
  EXPECT_LT((face.rest.positions - poser.positions()[k]).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_GT((face.rest.positions - scene.primitives[k].positions).norm(), 0.1);

  // A head bone that nothing follows: no face, and the message says how to name one.
  TestAvatar other = test_avatar();
  other.gltf["nodes"][1]["name"] = "Spine";
  other.gltf["nodes"][2]["name"] = "Head";
  other.gltf["nodes"][2]["children"] = {5};
  other.gltf["nodes"].push_back({{"name", "Top"}});
  const GltfScene scene2 = load_gltf_scene(other.bytes(), "other.glb", "");
  EXPECT_EQ(scene2.nodes[std::size_t(scene2.bones.head)].name, "Head");
  EXPECT_EQ(find_gltf_face(scene2).name, "Hair");  // the hair rides on that bone now
  other.gltf["meshes"][1]["primitives"][0]["attributes"].erase("JOINTS_0");
  other.gltf["meshes"][1]["primitives"][0]["attributes"].erase("WEIGHTS_0");
  const GltfScene scene3 = load_gltf_scene(other.bytes(), "other.glb", "");
  EXPECT_EQ(error_of([&] { find_gltf_face(scene3); }),
            "other.glb: no face mesh found: no mesh follows the head bone 'Head'; name the face with "
            "--target-mesh NAME (meshes: Face, Hair)");
}

TEST(GltfEdit, TargetsMoveTheSkinnedRestVerticesByTheWorldDisplacements) {
  const TestAvatar t = test_avatar();
  const GltfScene scene = load_gltf_scene(t.bytes(), "avatar.glb", "");
  const GltfFace face = find_gltf_face(scene);
  const Points jaw = wave(face, 0.01), blink = wave(face, -0.004);
  const GltfEditResult out = write_gltf_targets(
      t.bytes(), "avatar.glb", "", face_target_edit(scene, face, {"jawOpen", "eyeBlinkLeft"}, {jaw, blink}));
  EXPECT_EQ(out.added, 2);
  EXPECT_EQ(out.replaced, 0);
  const GltfScene edited = load_gltf_scene(out.bytes, "edited.glb", "");
  ASSERT_EQ(edited.meshes[0].target_names, (std::vector<std::string>{"jawOpen", "eyeBlinkLeft"}));
  EXPECT_TRUE(edited.meshes[1].target_names.empty());
  GltfPoser poser(edited);
  const std::size_t p = std::size_t(face.primitives[0]);
  const Points rest = poser.positions()[p];
  for (int k = 0; k < 2; ++k) {
    Eigen::VectorXd w = Eigen::VectorXd::Zero(2);
    w[k] = 1.0;
    poser.pose({w}, Eigen::Matrix3d::Identity());
    const Points moved = poser.positions()[p] - rest;
    EXPECT_LT((moved - (k == 0 ? jaw : blink)).cwiseAbs().maxCoeff(), 1e-6) << k;
  }
  // Driven as ARKit shapes: two of them are not enough for "arkit" (ten are), but each reaches its target.
  const GltfDriveMap map = map_tracker_outputs(edited);
  EXPECT_EQ(map.arkit_shapes_found, 2);
  // The edit as three.js reads it: mesh weights and the instancing node's weights grew with the targets.
  const json j = json_of(out.bytes);
  EXPECT_EQ(j["nodes"][3]["weights"], json::array({0.0, 0.0}));
  EXPECT_EQ(j["meshes"][0]["extras"]["targetNames"], json::array({"jawOpen", "eyeBlinkLeft"}));
}

TEST(GltfEdit, KeepsEverythingElseOfTheFile) {
  const TestAvatar t = test_avatar();
  const GltfScene scene = load_gltf_scene(t.bytes(), "avatar.glb", "");
  const GltfFace face = find_gltf_face(scene);
  Points zero = Points::Zero(face.rest.vertex_count(), 3);
  const GltfEditResult out =
      write_gltf_targets(t.bytes(), "avatar.glb", "",
                         face_target_edit(scene, face, {"jawOpen", "mouthClose"}, {wave(face, 0.01), zero}));
  // The binary chunk comes first, unchanged.
  const std::vector<std::uint8_t> bin = bin_of(out.bytes);
  EXPECT_EQ(out.kept_binary, t.bin.size());
  ASSERT_GT(bin.size(), t.bin.size());
  EXPECT_TRUE(std::equal(t.bin.begin(), t.bin.end(), bin.begin()));
  // The JSON is the input's but for the targets and what they need.
  json j = json_of(out.bytes), in = t.gltf;
  EXPECT_EQ(j["accessors"].size(), in["accessors"].size() + 2);
  EXPECT_EQ(j["bufferViews"].size(), in["bufferViews"].size() + 1);  // the zero target needs no data
  const json zero_target =
      j["accessors"][j["meshes"][0]["primitives"][0]["targets"][1]["POSITION"].get<int>()];
  EXPECT_FALSE(zero_target.contains("bufferView"));
  EXPECT_EQ(zero_target["count"], 36);
  EXPECT_EQ(j["buffers"][0]["byteLength"], bin.size());
  for (json* d : {&j, &in}) {
    json& m = (*d)["meshes"][0];
    m["primitives"][0].erase("targets");
    m.erase("extras");
    (*d)["nodes"][3].erase("weights");
    (*d)["accessors"].erase((*d)["accessors"].begin() + std::ptrdiff_t(t.gltf["accessors"].size()),
                            (*d)["accessors"].end());
    (*d)["bufferViews"].erase((*d)["bufferViews"].begin() + std::ptrdiff_t(in["bufferViews"].size()),
                              (*d)["bufferViews"].end());
    (*d)["buffers"][0].erase("byteLength");
  }
  EXPECT_EQ(j, in) << j.dump().substr(0, 400);
  // Key order too: the output's members come in the input's order.
  const auto keys = [](const std::vector<std::uint8_t>& glb) {
    std::uint32_t length = 0;
    std::memcpy(&length, glb.data() + 12, 4);
    std::vector<std::string> out;
    const auto parsed = nlohmann::ordered_json::parse(glb.begin() + 20, glb.begin() + 20 + length);
    for (const auto& [k, v] : parsed.items()) out.push_back(k);
    return out;
  };
  EXPECT_EQ(keys(out.bytes), keys(t.bytes()));
  const std::string dumped = json_of(out.bytes).dump();
  EXPECT_NE(dumped.find("\"references\":[]"), std::string::npos);  // tinygltf 2.7 drops empty arrays

  // A second edit with a name the mesh has replaces that target, keeping its index.
  const GltfScene edited = load_gltf_scene(out.bytes, "edited.glb", "");
  const GltfEditResult again =
      write_gltf_targets(out.bytes, "edited.glb", "",
                         face_target_edit(edited, find_gltf_face(edited), {"mouthClose", "jawLeft"},
                                          {wave(face, 0.002), wave(face, 0.003)}));
  EXPECT_EQ(again.replaced, 1);
  EXPECT_EQ(again.added, 1);
  const GltfScene twice = load_gltf_scene(again.bytes, "twice.glb", "");
  EXPECT_EQ(twice.meshes[0].target_names, (std::vector<std::string>{"jawOpen", "mouthClose", "jawLeft"}));
  const std::size_t p = std::size_t(face.primitives[0]);
  EXPECT_TRUE(twice.primitives[p].targets[0].positions.isApprox(edited.primitives[p].targets[0].positions));
  EXPECT_TRUE(edited.primitives[p].targets[1].positions.isZero(0.0));
  EXPECT_GT(twice.primitives[p].targets[1].positions.norm(), 0.0);
}

TEST(GltfEdit, GltfWithExternalBufferAndImageBecomesOneGlb) {
  const std::string dir = test::scratch_dir("gltf_edit_external");
  TestAvatar t = test_avatar();
  // The buffer in a file, the image in a PNG file beside it (names needing percent-decoding).
  const std::vector<std::uint8_t> png = t.png;
  write_bytes(dir + "/skin tex.png", png);
  write_bytes(dir + "/avatar.bin", t.bin);
  t.gltf["buffers"][0]["uri"] = "avatar.bin";
  t.gltf["images"][0] = {{"name", "skin"}, {"uri", "skin%20tex.png"}};
  {
    std::ofstream out(dir + "/avatar.gltf");
    out << t.gltf.dump(2);
  }
  const GltfScene scene = load_gltf_scene(dir + "/avatar.gltf");
  const GltfFace face = find_gltf_face(scene);
  const GltfEditResult out = write_gltf_targets(
      dir + "/avatar.gltf", dir + "/out.glb", face_target_edit(scene, face, {"jawOpen"}, {wave(face, 0.01)}));
  EXPECT_EQ(out.kept_binary, 0u);
  ASSERT_EQ(out.notes.size(), 2u);
  EXPECT_EQ(out.notes[0], "1 buffer(s) with a URI embedded in the binary chunk");
  EXPECT_EQ(out.notes[1], "1 image file(s) embedded");
  const GltfScene glb = load_gltf_scene(dir + "/out.glb");
  ASSERT_EQ(glb.images.size(), 1u);
  EXPECT_EQ(glb.images[0].bytes, png);
  EXPECT_EQ(glb.images[0].mime_type, "image/png");
  ASSERT_EQ(glb.primitives.size(), scene.primitives.size());
  for (std::size_t k = 0; k < glb.primitives.size(); ++k)
    EXPECT_EQ(glb.primitives[k].positions, scene.primitives[k].positions) << k;
  EXPECT_EQ(glb.meshes[0].target_names, std::vector<std::string>{"jawOpen"});
  // Without a folder to look in, a file URI is an error naming the file.
  EXPECT_EQ(error_of([&] {
              write_gltf_targets(read_bytes(dir + "/avatar.gltf"), "avatar.gltf", "",
                                 face_target_edit(scene, face, {"jawOpen"}, {wave(face, 0.01)}));
            }),
            "avatar.gltf: buffer 0: refers to the file 'avatar.bin', and no folder is given to find it in");
}

TEST(GltfEdit, MeshoptFileKeepsItsCompressedViews) {
  const test::MeshoptGlb plain = test::meshopt_grid_glb(test::meshopt_grid(7), false);
  const test::MeshoptGlb packed = test::meshopt_grid_glb(test::meshopt_grid(7), true);
  const GltfScene scene = load_gltf_scene(packed.bytes(), "packed.glb", "");
  const GltfFace face = find_gltf_face(scene);
  ASSERT_EQ(face.primitives.size(), 2u);  // the list and the strip share their vertices
  const Points d = Points::Constant(face.rest.vertex_count(), 3, 0.001);
  const GltfEditResult out = write_gltf_targets(packed.bytes(), "packed.glb", "",
                                                face_target_edit(scene, face, {"mouthClose"}, {d}));
  const json j = json_of(out.bytes);
  EXPECT_EQ(j["buffers"][1], packed.gltf["buffers"][1]);  // the fallback buffer, as it was
  EXPECT_EQ(j["bufferViews"][0], packed.gltf["bufferViews"][0]);
  // One displacement accessor shared by both primitives (same POSITION accessor).
  EXPECT_EQ(j["meshes"][0]["primitives"][0]["targets"][1], j["meshes"][0]["primitives"][1]["targets"][1]);
  const GltfScene edited = load_gltf_scene(out.bytes, "edited.glb", "");
  const GltfScene reference = load_gltf_scene(plain.bytes(), "plain.glb", "");
  ASSERT_EQ(edited.meshes[0].target_names, (std::vector<std::string>{"jawOpen", "mouthClose"}));
  EXPECT_LT((edited.primitives[0].targets[0].positions - reference.primitives[0].targets[0].positions)
                .cwiseAbs()
                .maxCoeff(),
            1e-3);
  EXPECT_LT((edited.primitives[1].targets[1].positions.array() - 0.001).abs().maxCoeff(), 1e-9);
}

TEST(GltfEdit, BrokenInputGivesOneLineNamingTheFile) {
  const TestAvatar t = test_avatar();
  const GltfScene scene = load_gltf_scene(t.bytes(), "avatar.glb", "");
  const GltfFace face = find_gltf_face(scene);
  const GltfTargetEdit edit = face_target_edit(scene, face, {"jawOpen"}, {wave(face, 0.01)});
  std::vector<std::uint8_t> bytes = t.bytes();
  EXPECT_EQ(error_of([&] {
              write_gltf_targets({bytes.begin(), bytes.begin() + 30}, "cut.glb", "", edit);
            }),
            "cut.glb: the first chunk is not a whole JSON chunk");
  EXPECT_EQ(error_of([&] {
              write_gltf_targets(std::vector<std::uint8_t>{'{', 'x'}, "bad.gltf", "", edit);
            }),
            "bad.gltf: its JSON is malformed");
  GltfTargetEdit wrong = edit;
  wrong.mesh = 7;
  EXPECT_EQ(error_of([&] { write_gltf_targets(bytes, "avatar.glb", "", wrong); }),
            "avatar.glb: mesh 7 does not exist");
  wrong = edit;
  wrong.deltas[0][0] = Points::Ones(3, 3);
  EXPECT_EQ(error_of([&] { write_gltf_targets(bytes, "avatar.glb", "", wrong); }),
            "avatar.glb: mesh 0 primitive 0 target 'jawOpen': 3 displacements for 36 vertices");
  wrong.deltas[0] = {Points(), Points()};
  EXPECT_EQ(error_of([&] { write_gltf_targets(bytes, "avatar.glb", "", wrong); }),
            "avatar.glb: morph target 'jawOpen': 2 primitives' displacements for the 1 of mesh 0");
  GltfScene made = scene;  // a scene not from the loader does not say where its primitives are in the file
  for (GltfPrimitive& p : made.primitives) p.primitive = -1;
  EXPECT_NE(error_of([&] {
              face_target_edit(made, face, {"jawOpen"}, {wave(face, 0.01)});
            }).find("a primitive of mesh 'Face' does not say where it is in the file"),
            std::string::npos);
  // An animation of the face's morph weights would no longer fit a changed target count.
  const GltfEditResult once = write_gltf_targets(bytes, "avatar.glb", "", edit);
  json j = json_of(once.bytes);
  j["animations"] = {{{"name", "talk"},
                      {"channels", {{{"sampler", 0}, {"target", {{"node", 3}, {"path", "weights"}}}}}},
                      {"samplers", json::array()}}};
  const std::vector<std::uint8_t> with_animation = test::glb_bytes(j, bin_of(once.bytes));
  const GltfScene scene2 = load_gltf_scene(with_animation, "talk.glb", "");
  EXPECT_EQ(
      error_of([&] {
        write_gltf_targets(with_animation, "talk.glb", "",
                           face_target_edit(scene2, find_gltf_face(scene2), {"jawLeft"}, {wave(face, 0.01)}));
      }),
      "talk.glb: animation 'talk' animates the morph weights of mesh 0, whose target count would change: "
      "remove the animation first");
  // Replacing its one target keeps the count: fine.
  EXPECT_EQ(
      write_gltf_targets(with_animation, "talk.glb", "",
                         face_target_edit(scene2, find_gltf_face(scene2), {"jawOpen"}, {wave(face, 0.02)}))
          .replaced,
      1);
}

TEST(GltfAvatarFolder, SavesTheFileWithTheRigAndLoadsBackAsBoth) {
  const std::string dir = test::scratch_dir("gltf_avatar_folder");
  const TestAvatar t = test_avatar();
  write_bytes(dir + "/head.vrm", t.bytes());
  const GltfScene scene = load_gltf_scene(dir + "/head.vrm");
  const GltfFace face = find_gltf_face(scene);
  BlendshapeRig rig;
  rig.name = "ict->head";
  rig.neutral = face.rest;
  rig.neutral.features = {0, 7, 14, 21};
  rig.expressions.names = {"browInnerUp_L", "jawOpen", "browInnerUp_R"};
  rig.expressions.deltas = {wave(face, 0.001), wave(face, 0.01), wave(face, 0.002)};
  save_gltf_avatar(rig, scene, face, dir + "/head.vrm", dir + "/out", {"cloned", "test", {}});
  EXPECT_EQ(gltf_avatar_file(dir + "/out"), dir + "/out/avatar.vrm");  // a VRM stays a VRM
  EXPECT_EQ(gltf_avatar_file(dir), "");
  const GltfAvatarFace entry = gltf_avatar_face(dir + "/out");
  EXPECT_EQ(entry.mesh, 0);
  EXPECT_EQ(entry.landmarks, rig.neutral.features);
  // As a glTF: ICT's two halves of browInnerUp are one ARKit target.
  const GltfScene played = load_gltf_scene(dir + "/out/avatar.vrm");
  EXPECT_EQ(played.meshes[0].target_names, (std::vector<std::string>{"browInnerUp", "jawOpen"}));
  EXPECT_EQ(json_of(read_bytes(dir + "/out/avatar.vrm"))["extensions"], t.gltf["extensions"]);
  // As a rig: the face at rest with the targets as world displacements.
  AvatarInfo info;
  const BlendshapeRig back = load_avatar(dir + "/out", &info);
  EXPECT_EQ(info.name, "cloned");
  EXPECT_EQ(back.neutral.features, rig.neutral.features);
  EXPECT_TRUE(back.neutral.positions.isApprox(face.rest.positions));
  ASSERT_EQ(back.expressions.size(), 2);
  EXPECT_LT((back.expressions.deltas[0] - wave(face, 0.003)).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((back.expressions.deltas[1] - wave(face, 0.01)).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(GltfEdit, ReadyPlayerMeKeepsItsBinaryImagesAndMaterials) {
  TOONFACE_REQUIRE_DATA("avatars/rpm-brunette-t.glb");
  const std::string path = test::data_file("avatars/rpm-brunette-t.glb");
  const std::vector<std::uint8_t> bytes = read_bytes(path);
  const GltfScene scene = load_gltf_scene(path);
  const GltfFace face = find_gltf_face(scene);
  EXPECT_EQ(face.name, "Wolf3D_Head");
  // RPM's own jawOpen, read back as a world displacement, written as a new target and as a replacement.
  const BlendshapeRig rig = gltf_face_rig(scene, face);
  ASSERT_EQ(rig.expressions.size(), 67);
  EXPECT_FALSE(rig.texture.empty());
  const Points& jaw = rig.expressions.deltas[std::size_t(rig.expressions.find("jawOpen"))];
  const GltfEditResult out = write_gltf_targets(
      bytes, path, "", face_target_edit(scene, face, {"jawOpenCopy", "jawOpen"}, {jaw, 0.5 * jaw}));
  EXPECT_EQ(out.added, 1);
  EXPECT_EQ(out.replaced, 1);
  const std::vector<std::uint8_t> bin_in = bin_of(bytes), bin_out = bin_of(out.bytes);
  EXPECT_EQ(out.kept_binary, bin_in.size());
  EXPECT_TRUE(std::equal(bin_in.begin(), bin_in.end(), bin_out.begin()));
  const GltfScene edited = load_gltf_scene(out.bytes, "edited.glb", "");
  EXPECT_EQ(edited.materials.size(), scene.materials.size());
  ASSERT_EQ(edited.images.size(), scene.images.size());
  for (std::size_t i = 0; i < scene.images.size(); ++i)
    EXPECT_EQ(edited.images[i].bytes, scene.images[i].bytes);
  const GltfPrimitive& head = edited.primitives[std::size_t(face.primitives[0])];
  const int copy = int(edited.meshes[std::size_t(face.mesh)].target_names.size()) - 1;
  const int k = int(std::find(scene.meshes[std::size_t(face.mesh)].target_names.begin(),
                              scene.meshes[std::size_t(face.mesh)].target_names.end(), "jawOpen") -
                    scene.meshes[std::size_t(face.mesh)].target_names.begin());
  const Points& original =
      scene.primitives[std::size_t(face.primitives[0])].targets[std::size_t(k)].positions;
  EXPECT_LT((head.targets[std::size_t(copy)].positions - original).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((head.targets[std::size_t(k)].positions - 0.5 * original).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_EQ(map_tracker_outputs(edited).mode, GltfDriveMode::arkit);
}

TEST(GltfEdit, VrmSamplesKeepTheirExtensionsAndBinaryChunk) {
  TOONFACE_REQUIRE_DATA("avatars/vrm-samples/VRMC_vrm_expressions_isBinary_Overrides");
  for (const char* name :
       {"VRMC_vrm_expressions_isBinary_Overrides", "VRMC_vrm_expressions_isBinary_Overridden",
        "VRMC_materials_mtoon_UV_Animation_Test"}) {
    const std::string path =
        test::data_file(std::string("avatars/vrm-samples/") + name + "/" + name + ".vrm");
    const std::vector<std::uint8_t> bytes = read_bytes(path);
    const GltfScene scene = load_gltf_scene(path);
    // The MToon sample's three quads do not follow its head bone: no face unless one is named.
    const bool mtoon = std::string(name).find("mtoon") != std::string::npos;
    if (mtoon)
      EXPECT_NE(
          error_of([&] { find_gltf_face(scene); }).find("no face mesh found: no mesh follows the head bone"),
          std::string::npos);
    const GltfFace face = find_gltf_face(scene, mtoon ? "ScrollX" : "");
    const GltfEditResult out =
        write_gltf_targets(bytes, path, "", face_target_edit(scene, face, {"jawOpen"}, {wave(face, 0.01)}));
    const std::vector<std::uint8_t> bin_in = bin_of(bytes), bin_out = bin_of(out.bytes);
    EXPECT_TRUE(std::equal(bin_in.begin(), bin_in.end(), bin_out.begin())) << name;
    const json in = json_of(bytes), j = json_of(out.bytes);
    EXPECT_EQ(j["extensions"], in["extensions"]) << name;
    EXPECT_EQ(j["materials"], in["materials"]) << name;
    EXPECT_EQ(j["images"], in["images"]) << name;
    EXPECT_EQ(j["nodes"].size(), in["nodes"].size()) << name;
    const GltfScene edited = load_gltf_scene(out.bytes, name, "");
    EXPECT_EQ(edited.expressions.size(), scene.expressions.size()) << name;
    EXPECT_EQ(edited.vrm, "1.0");
    const std::vector<std::string>& names = edited.meshes[std::size_t(face.mesh)].target_names;
    EXPECT_EQ(names.back(), "jawOpen") << name;
  }
}
