#include <avatar/avatar_format.h>
#include <avatar/mesh_io.h>

#include <filesystem>
#include <fstream>

#include "test_data.h"
#include "test_meshes.h"

using namespace toonface;
namespace fs = std::filesystem;

namespace {

BlendshapeRig textured_rig() {
  BlendshapeRig rig;
  rig.name = "ball";
  rig.neutral = test::icosphere(2);
  const int n = rig.neutral.vertex_count();
  rig.neutral.uvs.resize(n, 2);
  for (int v = 0; v < n; ++v)
    rig.neutral.uvs.row(v) << 0.5 + 0.4 * rig.neutral.positions(v, 0),
        0.5 + 0.4 * rig.neutral.positions(v, 1);
  rig.neutral.features = {0, 5, 9, 17, 33};
  for (const char* name : {"eyeBlink_L", "browInnerUp_L", "browInnerUp_R", "smileRight"}) {
    Points d = Points::Random(n, 3) * 0.05;
    rig.expressions.names.push_back(name);
    rig.expressions.deltas.push_back(d);
  }
  rig.texture.width = 8;
  rig.texture.height = 4;
  for (int p = 0; p < 32; ++p)
    for (int c = 0; c < 4; ++c)
      rig.texture.rgba.push_back(static_cast<std::uint8_t>(c == 3 ? 255 : 7 * p + 50 * c));
  return rig;
}

}  // namespace

TEST(AvatarFormat, ExportNamesAreArkitWhereUnique) {
  const BlendshapeRig rig = textured_rig();
  const std::vector<std::string> names = export_shape_names(rig.expressions);
  EXPECT_EQ(names,
            (std::vector<std::string>{"eyeBlinkLeft", "browInnerUp_L", "browInnerUp_R", "smileRight"}));
}

TEST(AvatarFormat, GltfRoundTripKeepsVerticesMorphsUvsTextureLandmarks) {
  const BlendshapeRig rig = textured_rig();
  const std::string dir = test::scratch_dir("avatar_format") + "/avatar";
  AvatarInfo info;
  info.source = "test";
  info.parameters["method"] = "grbf";
  save_avatar(rig, dir, info, {.write_obj = true});
  ASSERT_TRUE(fs::is_regular_file(dir + "/avatar.glb"));
  ASSERT_TRUE(is_avatar_folder(dir));
  AvatarInfo back_info;
  const BlendshapeRig back = load_avatar(dir, &back_info);
  EXPECT_EQ(back_info.source, "test");
  EXPECT_EQ(back_info.parameters.at("method"), "grbf");
  ASSERT_EQ(back.vertex_count(), rig.vertex_count());
  EXPECT_EQ(back.neutral.triangles, rig.neutral.triangles);
  EXPECT_LT((back.neutral.positions - rig.neutral.positions).cwiseAbs().maxCoeff(), 1e-6);  // float32
  ASSERT_TRUE(back.neutral.has_uvs());
  EXPECT_LT((back.neutral.uvs - rig.neutral.uvs).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_EQ(back.neutral.features, rig.neutral.features);
  ASSERT_EQ(back.expressions.size(), rig.expressions.size());
  EXPECT_EQ(back.expressions.names, export_shape_names(rig.expressions));
  for (int i = 0; i < rig.expressions.size(); ++i)
    EXPECT_LT((back.expressions.deltas[i] - rig.expressions.deltas[i]).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_EQ(back.texture.width, 8);
  EXPECT_EQ(back.texture.height, 4);
  EXPECT_EQ(back.texture.rgba, rig.texture.rgba);
  // OBJ per blendshape on request.
  const Mesh smile = read_mesh(dir + "/obj/smileRight.obj");
  EXPECT_LT((smile.positions - (rig.neutral.positions + rig.expressions.deltas[3])).cwiseAbs().maxCoeff(),
            1e-5);
  EXPECT_TRUE(fs::is_regular_file(dir + "/obj/neutral.obj"));
}

TEST(AvatarFormat, BadFilesGiveClearErrors) {
  const std::string dir = test::scratch_dir("avatar_format_bad");
  EXPECT_THROW(load_avatar(dir + "/missing"), std::runtime_error);
  EXPECT_FALSE(is_avatar_folder(dir));
  std::ofstream(dir + "/avatar.json") << "{ not json";
  EXPECT_THROW(load_avatar(dir), std::runtime_error);
  std::ofstream(dir + "/avatar.json") << R"({"format": "something else"})";
  EXPECT_THROW(load_avatar(dir), std::runtime_error);
  std::ofstream(dir + "/avatar.json") << R"({"format": "toonface-avatar", "mesh": "avatar.glb"})";
  std::ofstream(dir + "/avatar.glb") << "glTF but not really";
  EXPECT_THROW(load_avatar(dir), std::runtime_error);
  EXPECT_THROW(read_glb(dir + "/nothing.glb"), std::runtime_error);
  BlendshapeRig bad = textured_rig();
  bad.expressions.deltas[0] = Points::Zero(3, 3);
  EXPECT_THROW(save_avatar(bad, dir + "/out"), std::invalid_argument);
}

TEST(AvatarFormat, BoyRoundTrip) {
  TOONFACE_REQUIRE_DATA("meshes/jeeliz/boy/base.obj");
  const BlendshapeRig boy = load_jeeliz_set(test::data_file("meshes/jeeliz/boy"));
  const std::string dir = test::scratch_dir("avatar_format_boy");
  save_avatar(boy, dir);
  const BlendshapeRig back = load_avatar(dir);
  ASSERT_EQ(back.vertex_count(), boy.vertex_count());
  ASSERT_EQ(back.expressions.size(), 11);
  const double diag = bounding_box(boy.neutral.positions).diagonal();
  EXPECT_LT((back.neutral.positions - boy.neutral.positions).cwiseAbs().maxCoeff(), 1e-6 * diag);
  for (int i = 0; i < 11; ++i)
    EXPECT_LT((back.expressions.deltas[i] - boy.expressions.deltas[i]).cwiseAbs().maxCoeff(), 1e-6 * diag);
  EXPECT_EQ(back.texture.width, boy.texture.width);
  EXPECT_EQ(back.texture.rgba, boy.texture.rgba);
}
