#include <avatar/mesh.h>
#include <avatar/mesh_io.h>
#include <avatar/rig.h>

#include <fstream>

#include "test_data.h"

using namespace toonface;

namespace {
std::string write_text(const std::string& dir, const std::string& name, const std::string& text) {
  std::string path = dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}
}  // namespace

TEST(MeshIo, QuadsAreTriangulatedAndUvsKept) {
  Mesh m =
      parse_obj("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3 4/4\n");
  EXPECT_EQ(m.vertex_count(), 4);
  EXPECT_EQ(m.triangle_count(), 2);
  ASSERT_TRUE(m.has_uvs());
  EXPECT_DOUBLE_EQ(m.uvs(2, 0), 1.0);
  EXPECT_EQ(m.triangles.row(1), Eigen::RowVector3i(0, 2, 3));
}

TEST(MeshIo, NegativeIndicesAreRelative) {
  Mesh m = parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n");
  EXPECT_EQ(m.triangles.row(0), Eigen::RowVector3i(0, 1, 2));
}

TEST(MeshIo, BadObjInputsThrowClearErrors) {
  EXPECT_THROW(parse_obj("v 0 0 0\nv 1 0 0\nf 1 2 7\n"), std::runtime_error);
  EXPECT_THROW(parse_obj("v 0 nan 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"), std::runtime_error);
  EXPECT_THROW(parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\n"), std::runtime_error);  // no faces
  EXPECT_THROW(parse_obj("v 0 0\nf 1 1 1\n"), std::runtime_error);
  EXPECT_THROW(parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n"), std::runtime_error);
  EXPECT_THROW(parse_obj(""), std::runtime_error);
  try {
    parse_obj("v 0 0 0\nv 1 0 0\nf 1 2 7\n", "bad.obj");
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.obj:3"), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_mesh("/nonexistent/mesh.obj"), std::runtime_error);
  EXPECT_THROW(read_mesh("/tmp"), std::runtime_error);
}

TEST(MeshIo, ObjAndPlyRoundTrip) {
  std::string dir = test::scratch_dir("mesh_io");
  Mesh m =
      parse_obj("v 0 0 0\nv 1 0 0\nv 1 1 0.5\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3 4/4\n");
  for (const char* ext : {".obj", ".ply"}) {
    write_mesh(m, dir + "/m" + ext);
    Mesh r = read_mesh(dir + "/m" + ext);
    EXPECT_EQ(r.triangles, m.triangles) << ext;
    EXPECT_TRUE(r.positions.isApprox(m.positions, 1e-6)) << ext;
    EXPECT_TRUE(r.uvs.isApprox(m.uvs, 1e-6)) << ext;
  }
  EXPECT_THROW(write_mesh(m, "/nonexistent/dir/m.obj"), std::runtime_error);
}

TEST(MeshIo, LandmarkFiles) {
  std::string dir = test::scratch_dir("landmarks");
  write_landmarks({5, 3, 9}, dir + "/a.txt", "three points");
  EXPECT_EQ(read_landmarks(dir + "/a.txt"), (std::vector<int>{5, 3, 9}));
  EXPECT_EQ(read_landmarks(write_text(dir, "b.txt", "0 12\n1 40\n")), (std::vector<int>{12, 40}));
  EXPECT_THROW(read_landmarks(write_text(dir, "c.txt", "12\nabc\n")), std::runtime_error);
  EXPECT_THROW(read_landmarks(write_text(dir, "d.txt", "-4\n")), std::runtime_error);
  EXPECT_THROW(check_landmarks({1, 2, 2}, 10, "x"), std::invalid_argument);
  EXPECT_THROW(check_landmarks({1, 20}, 10, "x"), std::invalid_argument);
  EXPECT_NO_THROW(check_landmarks({1, 2, 3}, 10, "x"));
}

TEST(Mesh, WeldMergesDuplicatesAndComponentsCount) {
  // Two triangles sharing an edge but with duplicated vertices, plus a separate triangle.
  Mesh m = parse_obj(
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 5 5 5\nv 6 5 5\nv 5 6 5\n"
      "f 1 2 3\nf 4 6 5\nf 7 8 9\n");
  int count = 0;
  connected_components(m, &count);
  EXPECT_EQ(count, 3);
  std::vector<int> map;
  Mesh w = weld(m, 1e-7, &map);
  EXPECT_EQ(w.vertex_count(), 7);
  EXPECT_EQ(map[3], map[1]);
  std::vector<int> comp = connected_components(w, &count);
  EXPECT_EQ(count, 2);
  EXPECT_EQ(comp[map[0]], 0);  // the larger component comes first
  EXPECT_EQ(comp[map[6]], 1);
}

TEST(Mesh, ValidateAndHash) {
  Mesh m = parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  EXPECT_NO_THROW(validate(m));
  Mesh bad = m;
  bad.triangles(0, 2) = 9;
  EXPECT_THROW(validate(bad), std::invalid_argument);
  Mesh moved = m;
  moved.positions(0, 0) += 0.1;
  EXPECT_NE(position_hash(m.positions), position_hash(moved.positions));
  EXPECT_EQ(position_hash(m.positions), position_hash(Points(m.positions)));
}

TEST(RealAssets, IctPackLoads) {
  TOONFACE_REQUIRE_DATA("meshes/ict-facekit/head_skin_shapes.bin");
  BlendshapeRig rig = load_ict_pack(test::data_file("meshes/ict-facekit"));
  EXPECT_EQ(rig.vertex_count(), 11248);
  EXPECT_EQ(rig.identities.size(), 100);
  EXPECT_EQ(rig.expressions.size(), 57);
  EXPECT_GE(rig.expressions.find("jawOpen"), 0);
  EXPECT_EQ(rig.neutral.features.size(), 68u);
  EXPECT_GT(rig.expressions.deltas[rig.expressions.find("jawOpen")].norm(), 1.0);
}

TEST(RealAssets, JeelizBoyLoads) {
  TOONFACE_REQUIRE_DATA("meshes/jeeliz/boy/base.obj");
  BlendshapeRig rig = load_jeeliz_set(test::data_file("meshes/jeeliz/boy"));
  EXPECT_EQ(rig.vertex_count(), 13087);
  EXPECT_EQ(rig.neutral.triangle_count(), 21094);
  EXPECT_EQ(rig.expressions.size(), 11);
  EXPECT_TRUE(rig.neutral.has_uvs());
  EXPECT_FALSE(rig.texture.empty());
  int count = 0;
  connected_components(weld(rig.neutral), &count);
  EXPECT_EQ(count, 16);
}

TEST(RealAssets, JeelizAnimalsAndFaceCustomLoad) {
  for (const char* set : {"faceCustom11_v0", "lapin", "lama", "kangaroo", "turtle"}) {
    std::string rel = std::string("meshes/jeeliz/") + set + "/base.obj";
    if (test::data_file(rel).empty()) GTEST_SKIP() << "needs ../shared/data/" << rel;
    BlendshapeRig rig = load_jeeliz_set(test::data_file(std::string("meshes/jeeliz/") + set));
    EXPECT_EQ(rig.expressions.size(), 11) << set;
  }
}
