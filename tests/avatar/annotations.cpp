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

TEST(Annotations, KnownLandmarksIgnoresAnotherMesh) {
  TOONFACE_REQUIRE_DATA("meshes/jeeliz/boy/base.obj");
  Mesh mesh = read_mesh(test::data_file("meshes/jeeliz/boy/base.obj"));
  mesh.positions.row(0).x() += 0.5;  // one vertex moved: another mesh
  EXPECT_FALSE(known_landmarks(mesh, "", kFolder).has_value());
}

}  // namespace
