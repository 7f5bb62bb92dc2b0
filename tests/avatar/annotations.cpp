// The project's committed landmark annotations (avatar/annotations/*.txt): each is 68 distinct vertex
// indices of its mesh, on one welded part (what remeshing needs), and known_landmarks() finds it for
// the real asset by position hash.
#include <avatar/annotations.h>
#include <avatar/mesh_io.h>

#include <filesystem>
#include <set>

#include "test_data.h"

namespace {

namespace fs = std::filesystem;
using namespace toonface;

const std::string kFolder = test::source_file("avatar/annotations");

/// jeeliz-NAME.txt annotates ../shared/data/meshes/jeeliz/NAME/base.obj.
std::string asset_of(const Annotation& a) {
  const std::string stem = fs::path(a.path).stem().string();
  if (stem.rfind("jeeliz-", 0) == 0) return "meshes/jeeliz/" + stem.substr(7) + "/base.obj";
  return {};
}

TEST(Annotations, EveryJeelizHeadIsAnnotated) {
  std::set<std::string> names;
  for (const Annotation& a : read_annotations(kFolder)) names.insert(fs::path(a.path).stem().string());
  for (const char* head : {"boy", "faceCustom11_v0", "kangaroo", "lama", "lapin", "turtle"})
    EXPECT_TRUE(names.count(std::string("jeeliz-") + head))
        << "no avatar/annotations/jeeliz-" << head << ".txt";
}

TEST(Annotations, SixtyEightDistinctIndicesEach) {
  const std::vector<Annotation> all = read_annotations(kFolder);
  ASSERT_FALSE(all.empty());
  for (const Annotation& a : all) {
    EXPECT_EQ(a.landmarks.size(), 68u) << a.path;
    EXPECT_EQ(std::set<int>(a.landmarks.begin(), a.landmarks.end()).size(), a.landmarks.size()) << a.path;
    for (int v : a.landmarks) EXPECT_GE(v, 0) << a.path;
    EXPECT_EQ(a.hash.size(), 16u) << a.path;
  }
}

TEST(Annotations, KnownLandmarksFindEachForTheRealAsset) {
  TOONFACE_REQUIRE_DATA("meshes/jeeliz/boy/base.obj");
  for (const Annotation& a : read_annotations(kFolder)) {
    const std::string asset = asset_of(a);
    ASSERT_FALSE(asset.empty()) << a.path << " names no known asset";
    const std::string path = test::data_file(asset);
    ASSERT_FALSE(path.empty()) << "missing asset " << asset << " for " << a.path;
    const Mesh mesh = read_mesh(path);
    EXPECT_EQ(position_hash(mesh.positions), a.hash) << a.path;
    auto found = known_landmarks(mesh, path, kFolder);
    ASSERT_TRUE(found.has_value()) << a.path;
    EXPECT_EQ(*found, a.landmarks) << a.path;
    for (int v : a.landmarks) EXPECT_LT(v, mesh.vertex_count()) << a.path;

    // Remeshing welds the source and needs every landmark on the part of landmark 0, none merged.
    std::vector<int> to_welded;
    const Mesh welded = weld(mesh, 1e-6, &to_welded);
    const std::vector<int> comp = connected_components(welded);
    std::set<int> distinct;
    for (int v : a.landmarks) {
      distinct.insert(to_welded[v]);
      EXPECT_EQ(comp[to_welded[v]], comp[to_welded[a.landmarks[0]]]) << a.path << ": vertex " << v;
    }
    EXPECT_EQ(distinct.size(), 68u) << a.path << ": landmarks merge when welded";
  }
}

// The heads look along +z: the inner-face points (brows, nose, eyes, mouth: 17-67) are not in the back
// quarter of the head's depth (the lama's brow ends, on the sides of its long head, are at 31%). A point
// cast through an open eye socket (faceCustom11 has no eyeballs) landed on the inside of the back of the
// head (at 1-6%), which a front-view picture of the landmarks does not show.
TEST(Annotations, InnerFacePointsAreNotOnTheBackOfTheHead) {
  TOONFACE_REQUIRE_DATA("meshes/jeeliz/boy/base.obj");
  for (const Annotation& a : read_annotations(kFolder)) {
    const std::string path = test::data_file(asset_of(a));
    ASSERT_FALSE(path.empty()) << a.path;
    const Mesh mesh = read_mesh(path);
    const BoundingBox box = bounding_box(mesh.positions);
    for (int k = 17; k < 68; ++k)
      EXPECT_GT(mesh.positions(a.landmarks[k], 2), box.min.z() + 0.25 * (box.max.z() - box.min.z()))
          << a.path << ": landmark " << k << " (vertex " << a.landmarks[k] << ") is on the back of the head";
  }
}

TEST(Annotations, KnownLandmarksIgnoresAnotherMesh) {
  TOONFACE_REQUIRE_DATA("meshes/jeeliz/boy/base.obj");
  Mesh mesh = read_mesh(test::data_file("meshes/jeeliz/boy/base.obj"));
  mesh.positions.row(0).x() += 0.5;  // one vertex moved: another mesh
  EXPECT_FALSE(known_landmarks(mesh, "", kFolder).has_value());
}

}  // namespace
