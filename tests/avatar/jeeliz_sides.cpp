// load_jeeliz_set() puts each left/right shape on the side its name says (the character's own: +x is
// its left). The jeeliz sets disagree for the brows: faceCustom11_v0's and the animals' morph_2
// ("eyeBrowLeftDown") moves the -x brow, the boy's the +x brow.
#include <avatar/arkit.h>
#include <avatar/rig.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "test_data.h"

namespace {

using namespace toonface;

/// Displacement-weighted mean x of a shape.
double side_of(const BlendshapeRig& rig, const std::string& name) {
  const int i = rig.expressions.find(name);
  EXPECT_GE(i, 0) << name;
  const Eigen::VectorXd w = rig.expressions.deltas[i].rowwise().norm();
  return w.dot(rig.neutral.positions.col(0)) / w.sum();
}

/// A flat 9 x 3 grid "head" facing +z (x in -4..4) whose morph k lifts the vertex at x_of[k].
void write_set(const std::string& dir, const std::vector<int>& x_of) {
  std::filesystem::create_directories(dir);
  auto write = [&](const std::string& file, int lifted) {
    std::ofstream out(dir + "/" + file);
    for (int y = 0; y < 3; ++y)
      for (int x = -4; x <= 4; ++x)
        out << "v " << x << " " << y << " " << (x == lifted && y == 1 ? 1 : 0) << "\n";
    if (file == "base.obj")
      for (int y = 0; y < 2; ++y)
        for (int x = 0; x < 8; ++x) {
          const int a = y * 9 + x + 1;
          out << "f " << a << " " << a + 1 << " " << a + 10 << " " << a + 9 << "\n";
        }
  };
  write("base.obj", 100);
  for (size_t k = 0; k < x_of.size(); ++k) write("morph_" + std::to_string(k) + ".obj", x_of[k]);
}

TEST(JeelizSides, ReversedPairsAreSwappedOthersKept) {
  const std::string dir = test::scratch_dir("jeeliz_sides") + "/set";
  // smileRight -x, smileLeft +x (right); brow pairs reversed (Left at -x); the rest in the middle.
  write_set(dir, {-3, 3, -2, 2, -1, 1, 0, 0, -4, 4, 0});
  const BlendshapeRig rig = load_jeeliz_set(dir);
  EXPECT_LT(side_of(rig, "smileRight"), 0);
  EXPECT_GT(side_of(rig, "smileLeft"), 0);
  EXPECT_DOUBLE_EQ(side_of(rig, "eyeBrowLeftDown"), 2);
  EXPECT_DOUBLE_EQ(side_of(rig, "eyeBrowRightDown"), -2);
  EXPECT_DOUBLE_EQ(side_of(rig, "eyeBrowLeftUp"), 1);
  EXPECT_DOUBLE_EQ(side_of(rig, "eyeBrowRightUp"), -1);
  EXPECT_DOUBLE_EQ(side_of(rig, "eyeLeftClose"), 4);
  EXPECT_TRUE(jeeliz_sides_swapped(rig).empty());
  EXPECT_EQ(rig.expressions.names, jeeliz_names());  // names stay in file order
}

TEST(JeelizSides, RealSetsMoveTheNamedSide) {
  TOONFACE_REQUIRE_DATA("meshes/jeeliz/faceCustom11_v0/base.obj");
  for (const char* set : {"boy", "faceCustom11_v0", "lapin", "lama", "kangaroo", "turtle"}) {
    const BlendshapeRig rig = load_jeeliz_set(test::data_file(std::string("meshes/jeeliz/") + set));
    EXPECT_TRUE(jeeliz_sides_swapped(rig).empty()) << set;
    const double middle = bounding_box(rig.neutral.positions).center().x();
    for (const char* left : {"smileLeft", "eyeBrowLeftDown", "eyeLeftClose"})
      EXPECT_GT(side_of(rig, left), middle) << set << " " << left;
    for (const char* right : {"smileRight", "eyeBrowRightDown", "eyeRightClose"})
      EXPECT_LT(side_of(rig, right), middle) << set << " " << right;
  }
}

}  // namespace

TEST(JeelizDrives, EveryDriveNamesAnArkitShapeAndEveryShapeIsDriven) {
  // The default avatar is a jeeliz set driven through this table: a name that is not ARKit's would
  // leave its shape still (once the boy's smile, brows and blinks never moved).
  std::vector<double> gain(jeeliz_names().size(), 0.0);
  for (const ArkitDrive& d : jeeliz_from_arkit()) {
    EXPECT_GE(arkit_index(d.arkit_name), 0) << d.arkit_name;
    ASSERT_GE(d.jeeliz_index, 0);
    ASSERT_LT(d.jeeliz_index, static_cast<int>(gain.size()));
    EXPECT_GT(d.gain, 0.0);
    gain[static_cast<std::size_t>(d.jeeliz_index)] += d.gain;
  }
  for (std::size_t i = 0; i < gain.size(); ++i) EXPECT_NEAR(gain[i], 1.0, 1e-12) << jeeliz_names()[i];
}
