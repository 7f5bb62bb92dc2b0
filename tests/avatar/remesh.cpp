#include <avatar/mesh_io.h>
#include <avatar/remesh.h>

#include <random>

#include "test_data.h"
#include "test_meshes.h"

using namespace toonface;
using toonface::test::farthest_features;

namespace {
std::vector<int> spread_features(int vertex_count, int m, unsigned seed = 3) {
  std::vector<int> f;
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> pick(0, vertex_count - 1);
  while (static_cast<int>(f.size()) < m) {
    int v = pick(rng);
    if (std::find(f.begin(), f.end(), v) == f.end()) f.push_back(v);
  }
  return f;
}

// An ellipsoid with a bump: a target of another shape (same topology as the sphere, but we only
// use its surface).
Mesh bumpy_ellipsoid(int levels) {
  Mesh m = test::icosphere(levels);
  for (int v = 0; v < m.vertex_count(); ++v) {
    Eigen::Vector3d p = m.positions.row(v);
    p = Eigen::Vector3d(1.4 * p.x(), 0.9 * p.y(), 1.1 * p.z()) *
        (1.0 + 0.1 * std::exp(-8 * (p - Eigen::Vector3d(0, 0, 1)).squaredNorm()));
    m.positions.row(v) = p.transpose();
  }
  return m;
}
}  // namespace

TEST(RbfDeformation, InterpolatesFeaturesExactly) {
  Mesh s = test::icosphere(3);
  std::vector<int> f = spread_features(s.vertex_count(), 20);
  Points target(20, 3);
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0, 0.1);
  for (int k = 0; k < 20; ++k)
    target.row(k) = 1.3 * s.positions.row(f[k]) + Eigen::RowVector3d(noise(rng), noise(rng), noise(rng));
  for (RbfDistance d : {RbfDistance::geodesic, RbfDistance::euclidean})
    for (RbfKernel kernel : {RbfKernel::inverse_multiquadric, RbfKernel::multiquadric}) {
      RbfOptions options;
      options.distance = d;
      options.kernel = kernel;
      RbfDeformation rbf(s.positions, s.triangles, f, options);
      Points out = rbf.deform(target);
      for (int k = 0; k < 20; ++k) EXPECT_LT((out.row(f[k]) - target.row(k)).norm(), 1e-9);
    }
}

TEST(RbfDeformation, AffineTermReproducesSimilarityTransforms) {
  Mesh s = test::icosphere(3);
  std::vector<int> f = spread_features(s.vertex_count(), 12);
  Eigen::Matrix3d R = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  auto transform = [&](const Eigen::RowVector3d& p) {
    return Eigen::RowVector3d((2.0 * R * p.transpose()).transpose() + Eigen::RowVector3d(1, 2, 3));
  };
  Points target(12, 3);
  for (int k = 0; k < 12; ++k) target.row(k) = transform(s.positions.row(f[k]));
  RbfDeformation rbf(s.positions, s.triangles, f);
  Points out = rbf.deform(target);
  for (int v = 0; v < s.vertex_count(); ++v)
    EXPECT_LT((out.row(v) - transform(s.positions.row(v))).norm(), 1e-8);
}

TEST(RbfDeformation, BadFeaturesThrow) {
  Mesh s = test::icosphere(2);
  EXPECT_THROW(RbfDeformation(s.positions, s.triangles, {1, 2, 3}), std::invalid_argument);
  EXPECT_THROW(RbfDeformation(s.positions, s.triangles, {1, 2, 3, 4, 4, 5}), std::invalid_argument);
  EXPECT_THROW(RbfDeformation(s.positions, s.triangles, {1, 2, 3, 4, 5, 99999}), std::invalid_argument);
  RbfDeformation ok(s.positions, s.triangles, {1, 2, 3, 4, 5, 30});
  EXPECT_THROW(ok.deform(Points::Zero(3, 3)), std::invalid_argument);
}

TEST(MeshOptimization, LowersEnergyMonotonicallyAtFixedBeta) {
  Mesh s = test::icosphere(3);
  Mesh t = bumpy_ellipsoid(4);
  std::vector<int> f = spread_features(s.vertex_count(), 10);
  Points tf(10, 3);
  for (int k = 0; k < 10; ++k) tf.row(k) = t.positions.row(f[k]);
  RbfDeformation rbf(s.positions, s.triangles, f);
  Points X = rbf.deform(tf);
  OptimizationOptions opt;
  opt.beta_start = opt.beta_end = 0.01;  // a fixed beta: E must go down every iteration
  opt.max_iterations = 8;
  opt.tolerance = 0;
  opt.max_distance = 1e9;  // no correspondence is dropped, so E is comparable across iterations
  opt.max_normal_angle_deg = 180;
  auto steps = optimize_mesh(X, s.triangles, f, tf, t, opt);
  ASSERT_EQ(steps.size(), 8u);
  for (size_t i = 0; i < steps.size(); ++i) {
    EXPECT_LE(steps[i].energy_after, steps[i].energy_before * (1 + 1e-9)) << i;
    if (i > 0) EXPECT_LE(steps[i].energy_before, steps[i - 1].energy_after * (1 + 1e-9)) << i;
  }
  EXPECT_LT(steps.back().energy_after, 0.5 * steps.front().energy_before);
}

TEST(Remesh, MeshOntoItselfIsTheIdentity) {
  Mesh s = test::icosphere(3);
  std::vector<int> f = spread_features(s.vertex_count(), 15);
  RemeshResult r = compatible_remesh(s, f, s, f);
  EXPECT_EQ(r.result.triangles, s.triangles);
  EXPECT_LT((r.result.positions - s.positions).rowwise().norm().maxCoeff(), 1e-6);
  EXPECT_LT((r.grbf.positions - s.positions).rowwise().norm().maxCoeff(), 1e-9);
}

TEST(Remesh, SphereOntoBumpyEllipsoidFitsTheTarget) {
  Mesh s = test::icosphere(3);
  Mesh t = bumpy_ellipsoid(4);
  // Features: the same directions on both (the target is a deformed sphere of another resolution).
  Mesh s4 = test::icosphere(4);
  std::vector<int> fs = farthest_features(s, 20), ft;
  for (int v : fs) ft.push_back(v);  // icosphere(3)'s vertices are the first of icosphere(4)'s
  RemeshResult r = compatible_remesh(s, fs, t, ft);
  const double diag = bounding_box(t.positions).diagonal();
  SurfaceDistance grbf = surface_distance(r.grbf, t, 20000);
  SurfaceDistance opt = surface_distance(r.result, t, 20000);
  EXPECT_LT(opt.rms_a_to_b, grbf.rms_a_to_b);
  EXPECT_LT(opt.rms_a_to_b / diag, 0.003);
  EXPECT_LT(opt.rms_b_to_a / diag, 0.003);
  EXPECT_EQ(flipped_triangles(r.grbf.positions, r.result.positions, s.triangles), 0);
  EXPECT_EQ(r.result.triangles, s.triangles);
}

TEST(Remesh, BadLandmarksGiveClearErrors) {
  Mesh s = test::icosphere(2);
  std::vector<int> f = {1, 2, 3, 4, 5, 6};
  EXPECT_THROW(compatible_remesh(s, f, s, {1, 2, 3, 4, 5}), std::invalid_argument);
  EXPECT_THROW(compatible_remesh(s, {1, 2, 3, 4, 5, 5}, s, f), std::invalid_argument);
  EXPECT_THROW(compatible_remesh(s, {1, 2, 3, 4, 5, 9999}, s, f), std::invalid_argument);
  Mesh no_faces = s;
  no_faces.triangles.resize(0, 3);
  EXPECT_THROW(compatible_remesh(no_faces, f, s, f), std::invalid_argument);
}

TEST(Remesh, TriangleQualityAndFlips) {
  Points P(3, 3);
  P << 0, 0, 0, 1, 0, 0, 0.5, std::sqrt(3.0) / 2, 0;
  Triangles T(1, 3);
  T << 0, 1, 2;
  EXPECT_NEAR(triangle_quality(P, T)[0], 1.0, 1e-12);
  Points Q = P;
  Q.row(2) << 0.5, -0.5, 0;
  EXPECT_EQ(flipped_triangles(P, Q, T), 1);
}
