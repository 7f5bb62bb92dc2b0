// The built-in cartoon head: determinism, clean geometry, parts, UVs and texture, landmarks and
// expressions with the human rig's names.
#include <avatar/builtin.h>
#include <avatar/mesh_check.h>
#include <avatar/mesh_io.h>

#include <gtest/gtest.h>

#include <cstring>
#include <set>

namespace toonface {
namespace {

const BlendshapeRig& rig() {
  static const BlendshapeRig r = builtin_cartoon_rig();
  return r;
}

Eigen::VectorXd weights(const std::string& name) {
  Eigen::VectorXd w = Eigen::VectorXd::Zero(rig().expressions.size());
  int k = rig().expressions.find(name);
  EXPECT_GE(k, 0) << name;
  if (k >= 0) w[k] = 1.0;
  return w;
}

double distance(const Points& p, int a, int b) { return (p.row(a) - p.row(b)).norm(); }

// Recorded once the geometry was final; update deliberately, with new pictures.
constexpr const char* kPinnedChecksum = "f2bfd2c3513b878b";

TEST(BuiltinCartoon, GenerationIsDeterministicAndPinned) {
  BlendshapeRig again = builtin_cartoon_rig();
  ASSERT_EQ(again.neutral.positions.rows(), rig().neutral.positions.rows());
  EXPECT_EQ(0, std::memcmp(again.neutral.positions.data(), rig().neutral.positions.data(),
                           sizeof(double) * rig().neutral.positions.size()));
  EXPECT_EQ(again.texture.rgba, rig().texture.rgba);
  EXPECT_EQ(positions_checksum(rig().neutral.positions), kPinnedChecksum);
}

TEST(BuiltinCartoon, IsACleanBoundedManifoldWithSeparateEyes) {
  validate(rig());
  EXPECT_EQ(rig().name, "builtin-cartoon");
  MeshReport r = check_mesh(rig().neutral.positions, rig().neutral.triangles);
  EXPECT_EQ(r.nonmanifold_edges, 0);
  EXPECT_EQ(r.misoriented_edges, 0);
  EXPECT_EQ(r.degenerate_triangles, 0);
  EXPECT_EQ(r.unused_vertices, 0);
  EXPECT_EQ(r.intersecting_pairs, 0);
  EXPECT_GT(r.boundary_edges, 0);  // the mouth slit and a small hole under the chin
  int components = 0;
  connected_components(rig().neutral, &components);
  EXPECT_EQ(components, 3);  // head and two eyeballs
  for (int i = 0; i < rig().expressions.size(); ++i) {
    Points p = rig().neutral.positions + rig().expressions.deltas[i];
    EXPECT_EQ(check_mesh(p, rig().neutral.triangles).intersecting_pairs, 0) << rig().expressions.names[i];
  }
}

TEST(BuiltinCartoon, HasADifferentTopologyFromTheHumanFamily) {
  BlendshapeRig human = builtin_human_rig();
  EXPECT_NE(human.vertex_count(), rig().vertex_count());
  EXPECT_TRUE(rig().identities.names.empty());
}

TEST(BuiltinCartoon, HasUvsAndATexture) {
  ASSERT_TRUE(rig().neutral.has_uvs());
  EXPECT_GE(rig().neutral.uvs.minCoeff(), 0.0);
  EXPECT_LE(rig().neutral.uvs.maxCoeff(), 1.0);
  ASSERT_FALSE(rig().texture.empty());
  EXPECT_EQ(rig().texture.rgba.size(), static_cast<size_t>(rig().texture.width * rig().texture.height * 4));
  // not a flat colour: skin, hair, eyes
  std::set<std::uint32_t> colours;
  for (size_t i = 0; i < rig().texture.rgba.size(); i += 4 * 97)
    colours.insert(rig().texture.rgba[i] << 16 | rig().texture.rgba[i + 1] << 8 | rig().texture.rgba[i + 2]);
  EXPECT_GT(colours.size(), 5u);
}

TEST(BuiltinCartoon, LandmarksAndExpressions) {
  const auto& f = rig().neutral.features;
  ASSERT_EQ(f.size(), 68u);
  check_landmarks(f, rig().vertex_count(), "builtin-cartoon");
  EXPECT_EQ(std::set<int>(f.begin(), f.end()).size(), 68u);
  const Points& p0 = rig().neutral.positions;
  for (int k : {0, 17, 36, 39, 48}) EXPECT_LT(p0(f[k], 0), -0.3) << k;
  for (int k : {16, 26, 42, 45, 54}) EXPECT_GT(p0(f[k], 0), 0.3) << k;
  EXPECT_GT(p0(f[37], 1), p0(f[30], 1));
  EXPECT_GT(p0(f[30], 1), p0(f[62], 1));
  EXPECT_GT(p0(f[62], 1), p0(f[8], 1));
  EXPECT_EQ(rig().expressions.names, builtin_expression_names());
  Points open = rig().evaluate(weights("jawOpen"));
  EXPECT_GT(distance(open, f[62], f[66]), 1.5);
  Points blink = rig().evaluate(weights("eyeBlink_R"));
  EXPECT_LT(distance(blink, f[37], f[41]), 0.25 * distance(p0, f[37], f[41]));
  Points smile = rig().evaluate(weights("mouthSmile_L"));
  EXPECT_GT(smile(f[54], 1) - p0(f[54], 1), 0.4);
}

}  // namespace
}  // namespace toonface
