#include <avatar/geodesic_heat.h>
#include <avatar/mesh_io.h>

#include <cmath>

#include "test_data.h"
#include "test_meshes.h"

using namespace toonface;

namespace {
// Errors relative to the largest exact distance: the mean over vertices and the worst vertex.
struct ErrorStats {
  double mean_relative = 0;
  double max_relative = 0;
};
ErrorStats compare(const Eigen::VectorXd& d, const Eigen::VectorXd& exact) {
  ErrorStats s;
  double maxd = exact.maxCoeff();
  for (Eigen::Index i = 0; i < d.size(); ++i) {
    s.mean_relative += std::abs(d[i] - exact[i]) / maxd;
    s.max_relative = std::max(s.max_relative, std::abs(d[i] - exact[i]) / maxd);
  }
  s.mean_relative /= static_cast<double>(d.size());
  return s;
}
}  // namespace

TEST(HeatGeodesic, PlaneWithinTwoPercent) {
  Mesh m = test::grid_mesh(60);
  HeatGeodesicSolver solver(m.positions, m.triangles);
  const int centre = 30 * 61 + 30;
  Eigen::VectorXd d = solver.compute_distance({centre});
  Eigen::VectorXd exact(m.vertex_count());
  for (int v = 0; v < m.vertex_count(); ++v) exact[v] = (m.positions.row(v) - m.positions.row(centre)).norm();
  ErrorStats s = compare(d, exact);
  EXPECT_LT(s.mean_relative, 0.02);
  EXPECT_LT(s.max_relative, 0.02);
  EXPECT_EQ(d[centre], 0.0);
}

TEST(HeatGeodesic, SphereWithinTwoPercent) {
  const double radius = 2.0;
  Mesh m = test::icosphere(5, radius);
  HeatGeodesicSolver solver(m.positions, m.triangles);
  Eigen::VectorXd d = solver.compute_distance({0});
  Eigen::Vector3d s0 = m.positions.row(0).normalized();
  Eigen::VectorXd exact(m.vertex_count());
  for (int v = 0; v < m.vertex_count(); ++v)
    exact[v] = radius * std::acos(std::clamp(s0.dot(m.positions.row(v).normalized()), -1.0, 1.0));
  ErrorStats s = compare(d, exact);
  EXPECT_LT(s.mean_relative, 0.02);
  EXPECT_LT(s.max_relative, 0.02);
}

TEST(HeatGeodesic, BatchedColumnsMatchSingleSolves) {
  Mesh m = test::icosphere(3);
  HeatGeodesicSolver solver(m.positions, m.triangles);
  Eigen::MatrixXd all = solver.compute_distances({0, 7, 100});
  EXPECT_TRUE(all.col(1).isApprox(solver.compute_distance({7}), 1e-12));
  // Multiple sources: the distance to the nearest one, within the method's error.
  Eigen::VectorXd both = solver.compute_distance({0, 7});
  Eigen::VectorXd nearest = all.col(0).cwiseMin(all.col(1));
  EXPECT_LT((both - nearest).cwiseAbs().maxCoeff(), 0.05 * nearest.maxCoeff());
}

TEST(HeatGeodesic, UnreachableComponentsAreInfiniteNotNan) {
  Mesh a = test::grid_mesh(10), b = test::grid_mesh(10);
  Mesh m;
  m.positions.resize(a.vertex_count() * 2, 3);
  m.positions << a.positions, (b.positions.rowwise() + Eigen::RowVector3d(5, 0, 0));
  m.triangles.resize(a.triangle_count() * 2, 3);
  m.triangles << a.triangles, (b.triangles.array() + a.vertex_count()).matrix();
  HeatGeodesicSolver solver(m.positions, m.triangles);
  Eigen::VectorXd d = solver.compute_distance({0});
  EXPECT_FALSE(d.hasNaN());
  EXPECT_TRUE(d.head(a.vertex_count()).allFinite());
  for (int v = a.vertex_count(); v < m.vertex_count(); ++v) EXPECT_TRUE(std::isinf(d[v]));
  // Along the boundary of this coarse (10 x 10) grid the distance is still within 6% of Euclidean.
  EXPECT_NEAR(d[10], 1.0, 0.06);
}

TEST(HeatGeodesic, BadSourcesThrow) {
  Mesh m = test::grid_mesh(4);
  HeatGeodesicSolver solver(m.positions, m.triangles);
  EXPECT_THROW(solver.compute_distance({}), std::invalid_argument);
  EXPECT_THROW(solver.compute_distance({-1}), std::invalid_argument);
  EXPECT_THROW(solver.compute_distance({1000}), std::invalid_argument);
}

TEST(HeatGeodesic, WeldedBoyShellIsSmoothAndFinite) {
  TOONFACE_REQUIRE_DATA("meshes/jeeliz/boy/base.obj");
  Mesh welded = weld(read_mesh(test::data_file("meshes/jeeliz/boy/base.obj")));
  std::vector<int> comp = connected_components(welded), shell;
  for (int v = 0; v < welded.vertex_count(); ++v)
    if (comp[v] == 0) shell.push_back(v);
  Mesh boy = submesh(welded, shell);
  HeatGeodesicSolver solver(boy.positions, boy.triangles);
  Eigen::VectorXd d = solver.compute_distance({0});
  EXPECT_FALSE(d.hasNaN());
  // Geodesic distance is never much shorter than the straight line. The boy's shell has many obtuse,
  // non-Delaunay triangles (negative cotan weights) where the heat method under-estimates: allow 25%.
  EXPECT_TRUE(d.allFinite());
  for (int v = 0; v < boy.vertex_count(); ++v)
    if (std::isfinite(d[v]))
      EXPECT_GE(d[v], 0.75 * (boy.positions.row(v) - boy.positions.row(0)).norm() - 1e-3);
}
