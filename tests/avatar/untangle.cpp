// Local untangling (avatar/untangle.h): turned triangles are removed, the fit kept, the rest untouched;
// on the real boy -> ICT remesh (issue 2) no triangle is left flipped.
#include <avatar/annotations.h>
#include <avatar/laplacian.h>
#include <avatar/mesh_io.h>
#include <avatar/remesh.h>
#include <avatar/untangle.h>

#include <gtest/gtest.h>

#include "test_data.h"
#include "test_meshes.h"

using namespace toonface;

namespace {

// A grid whose vertex v is pushed 1.6 cells along x, across its neighbour: the triangles around it fold.
Mesh folded_grid(int n, int v, Points* reference) {
  Mesh m = test::grid_mesh(n);
  *reference = m.positions;
  m.positions(v, 0) += 1.6 / n;
  return m;
}

}  // namespace

TEST(Untangle, RemovesAFoldOnAPlaneAndStaysOnIt) {
  const int n = 12, v = 6 * 13 + 6;  // the middle vertex
  Points reference;
  Mesh m = folded_grid(n, v, &reference);
  const Mesh target = test::grid_mesh(2 * n);  // the same plane, finer
  const size_t turned = turned_triangles(reference, m.positions, m.triangles).size();
  ASSERT_GT(turned, 0u);
  Points X = m.positions;
  const UntangleReport r = untangle_mesh(X, reference, m.triangles, {}, target);
  EXPECT_EQ(r.flipped_before, static_cast<int>(turned));
  EXPECT_EQ(r.flipped_after, 0);
  EXPECT_TRUE(turned_triangles(reference, X, m.triangles).empty());
  EXPECT_EQ(flipped_triangles(reference, X, m.triangles), 0);
  EXPECT_GT(r.moved_vertices, 0);
  for (int k = 0; k < X.rows(); ++k) {
    EXPECT_NEAR(X(k, 2), 0.0, 1e-12) << k;  // every term pulls within the plane
    // Vertices far from the fold (outside any region) do not move at all.
    const double far = (m.positions.row(k) - m.positions.row(v)).norm();
    if (far > 6.0 / n) EXPECT_EQ((X.row(k) - m.positions.row(k)).norm(), 0.0) << k;
  }
}

TEST(Untangle, KeepsFixedVerticesAndLeavesAnUnfoldedMeshAlone) {
  const int n = 12, v = 6 * 13 + 6;
  Points reference;
  Mesh m = folded_grid(n, v, &reference);
  const Mesh target = test::grid_mesh(2 * n);
  // The pushed vertex is fixed: its neighbours must make room around it.
  Points X = m.positions;
  const UntangleReport r = untangle_mesh(X, reference, m.triangles, {v}, target);
  EXPECT_EQ(r.flipped_after, 0);
  EXPECT_EQ((X.row(v) - m.positions.row(v)).norm(), 0.0);

  // Nothing turned: nothing moves, bit for bit.
  Points Y = reference;
  const UntangleReport none = untangle_mesh(Y, reference, m.triangles, {}, target);
  EXPECT_EQ(none.flipped_before, 0);
  EXPECT_EQ(none.rounds, 0);
  EXPECT_TRUE(Y == reference);
}

TEST(Untangle, LeavesAWholeTurnedSheetAlone) {
  // Mirrored in x, every triangle is turned: one sheet of the whole area, not a local fold.
  const Mesh m = test::grid_mesh(8);
  Points X = m.positions;
  X.col(0) = 1.0 - X.col(0).array();
  const Points start = X;
  const UntangleReport r = untangle_mesh(X, m.positions, m.triangles, {}, test::grid_mesh(16));
  EXPECT_EQ(r.flipped_before, m.triangle_count());
  EXPECT_EQ(r.flipped_after, m.triangle_count());
  EXPECT_EQ(r.sheets_left, 1);
  EXPECT_TRUE(X == start);
}

TEST(Untangle, RemovesAFoldOnASphereKeepingTheFit) {
  Mesh s = test::icosphere(3);
  const Mesh target = test::icosphere(4);
  const Points reference = s.positions;
  // Slide a vertex along the sphere past its neighbours (2.5 mean edge lengths).
  const Eigen::Vector3d p = s.positions.row(0), tangent = p.cross(Eigen::Vector3d(0.3, 1, 0.2)).normalized();
  const double edge = mean_edge_length(s.positions, s.triangles);
  s.positions.row(0) = (p + 2.5 * edge * tangent).normalized().transpose();
  ASSERT_GT(turned_triangles(reference, s.positions, s.triangles).size(), 0u);
  Points X = s.positions;
  const UntangleReport r = untangle_mesh(X, reference, s.triangles, {}, target);
  EXPECT_EQ(r.flipped_after, 0);
  EXPECT_TRUE(turned_triangles(reference, X, s.triangles).empty());
  for (int k = 0; k < X.rows(); ++k) EXPECT_NEAR(X.row(k).norm(), 1.0, 0.02) << k;  // on the sphere's facets
  EXPECT_THROW(untangle_mesh(X, Points::Zero(3, 3), s.triangles, {}, target), std::invalid_argument);
}

// Issue 2's bar: boy -> ICT head skin with 0 flipped triangles, the fit bars kept.
TEST(Untangle, BoyOntoIctHasNoFlippedTriangles) {
  TOONFACE_REQUIRE_DATA("meshes/jeeliz/boy/base.obj");
  TOONFACE_REQUIRE_DATA("meshes/ict-facekit/head_skin.obj");
  const std::string boy_path = test::data_file("meshes/jeeliz/boy/base.obj");
  const std::string ict_path = test::data_file("meshes/ict-facekit/head_skin.obj");
  const Mesh boy = read_mesh(boy_path), ict = read_mesh(ict_path);
  const std::string folder = test::source_file("avatar/annotations");
  const auto lb = known_landmarks(boy, boy_path, folder), li = known_landmarks(ict, ict_path, folder);
  ASSERT_TRUE(lb && li);
  const RemeshResult r = compatible_remesh(boy, *lb, ict, *li);
  const Mesh result = submesh(r.result, r.shell), grbf = submesh(r.grbf, r.shell);
  EXPECT_GT(r.untangle.flipped_before, 0);  // the optimization alone folds ears and lips
  EXPECT_EQ(r.untangle.flipped_after, 0);
  EXPECT_EQ(flipped_triangles(grbf.positions, result.positions, result.triangles), 0);
  const double diag = bounding_box(ict.positions).diagonal();
  const SurfaceDistance d = surface_distance(result, r.target_shell, 30000);
  EXPECT_LT(d.rms_a_to_b / diag, 0.003);
  EXPECT_LT(d.rms_b_to_a / diag, 0.003);
  EXPECT_LT(d.hausdorff / diag, 0.02);
  for (size_t k = 0; k < lb->size(); ++k)
    EXPECT_LT((r.result.positions.row((*lb)[k]) - ict.positions.row((*li)[k])).norm() / diag, 0.002) << k;
}
