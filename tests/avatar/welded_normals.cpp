// WeldedNormals: one normal per weld group (a seam's copies of a vertex agree), unit length, the
// area-weighted average of the group's faces, and clear errors for a bad weld map or triangle.
#include <avatar/welded_normals.h>

#include <gtest/gtest.h>

using namespace toonface;

namespace {

// A tent: two faces meeting at the ridge x = 0 at 90 degrees, the ridge's vertices split as by a UV seam
// (vertices 4 and 5 are copies of 0 and 1).
struct Tent {
  PointsF positions;
  Triangles triangles;
  std::vector<int> weld{0, 1, 2, 3, 0, 1};
  Tent() {
    positions.resize(6, 3);
    positions << 0, 0, 1, 0, 1, 1, -1, 0, 0, 1, 0, 0, 0, 0, 1, 0, 1, 1;
    triangles.resize(2, 3);
    triangles << 0, 1, 2, 3, 5, 4;  // left face uses 0 1, right face their copies 4 5
  }
};

}  // namespace

TEST(WeldedNormals, SeamCopiesShareTheAverageOfTheirFaces) {
  Tent t;
  const WeldedNormals normals(t.triangles, t.weld);
  PointsF n;
  normals.compute(t.positions, n);
  ASSERT_EQ(n.rows(), 6);
  for (int v = 0; v < 6; ++v) EXPECT_NEAR(n.row(v).norm(), 1.0f, 1e-6f) << v;
  // The ridge gets the mean of the two faces' normals (equal areas): straight up the z axis.
  for (int v : {0, 1, 4, 5}) {
    EXPECT_NEAR(n(v, 0), 0.0f, 1e-6f) << v;
    EXPECT_NEAR(n(v, 2), 1.0f, 1e-6f) << v;
  }
  EXPECT_EQ(n.row(0), n.row(4));  // bit for bit
  EXPECT_EQ(n.row(1), n.row(5));
  // The outer vertices keep their own face's normal, tilted 45 degrees to their side.
  EXPECT_NEAR(n(2, 0), -std::sqrt(0.5f), 1e-6f);
  EXPECT_NEAR(n(3, 0), std::sqrt(0.5f), 1e-6f);
}

TEST(WeldedNormals, TheSamePositionsGiveTheSameBitsAndNoAllocation) {
  Tent t;
  const WeldedNormals normals(t.triangles, t.weld);
  PointsF a, b;
  normals.compute(t.positions, a);
  const float* storage = a.data();
  normals.compute(t.positions, a);  // already the right size: reused
  EXPECT_EQ(a.data(), storage);
  normals.compute(t.positions, b);
  EXPECT_EQ(a, b);
}

TEST(WeldedNormals, BadWeldMapsAndTrianglesAreErrors) {
  Tent t;
  EXPECT_THROW(WeldedNormals(t.triangles, {0, 1, 2, 3, 5, 1}),
               std::invalid_argument);  // 4 -> 5: later vertex
  EXPECT_THROW(WeldedNormals(t.triangles, {0, 0, 2, 3, 1, 1}), std::invalid_argument);  // 4 -> 1, not first
  Triangles outside(1, 3);
  outside << 0, 1, 6;
  EXPECT_THROW(WeldedNormals(outside, t.weld), std::invalid_argument);
}
