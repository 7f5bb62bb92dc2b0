// Personalization (paper Eq. 11-12): the cartoon remeshed onto a head keeps its UVs and landmarks,
// the blend is exactly the cartoon at a = 0 and the remesh at a = 1, bad input is refused.
#include <avatar/builtin.h>
#include <avatar/personalize.h>

#include <gtest/gtest.h>

#include <cmath>

namespace toonface {
namespace {

TEST(Personalize, SimilarityFitRecoversAKnownTransform) {
  Points from = Points::Random(30, 3);
  Similarity truth;
  truth.scale = 2.5;
  truth.rotation = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  truth.translation = {1, -2, 3};
  const Similarity fit = fit_similarity(from, truth.apply(from));
  EXPECT_NEAR(fit.scale, 2.5, 1e-12);
  EXPECT_LT((fit.rotation - truth.rotation).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((fit.translation - truth.translation).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_THROW(fit_similarity(from, from.topRows(10)), std::invalid_argument);
}

TEST(Personalize, BlendIsTheCartoonAtZeroAndTheRemeshAtOne) {
  const BlendshapeRig cartoon = builtin_cartoon_rig();
  const BlendshapeRig human = builtin_human_rig(5);
  RemeshOptions options;
  options.optimize = false;  // the G-RBF stage is enough to test blending and keeps the test fast
  const Personalization p = personalize(cartoon.neutral, human.neutral, options);
  ASSERT_EQ(p.remesh.vertex_count(), cartoon.neutral.vertex_count());
  EXPECT_EQ(p.remesh.triangles, cartoon.neutral.triangles);
  EXPECT_EQ(p.remesh.uvs, cartoon.neutral.uvs);
  EXPECT_EQ(p.remesh.features, cartoon.neutral.features);
  EXPECT_GT((p.remesh.positions - cartoon.neutral.positions).norm(), 0.0);
  // The head was moved into the cartoon's frame: the remesh's shell landmarks are the aligned head's.
  int exact = 0;
  for (size_t k = 0; k < cartoon.neutral.features.size(); ++k)
    exact += (p.remesh.positions.row(cartoon.neutral.features[k]) -
              p.head.positions.row(human.neutral.features[k]))
                 .norm() < 1e-6;
  EXPECT_GE(exact, 50);  // the built-in cartoon's eye points sit on its separate eyeballs
  const Mesh at0 = blend_avatar(p.cartoon, p.remesh, 0.0);
  const Mesh at1 = blend_avatar(p.cartoon, p.remesh, 1.0);
  EXPECT_TRUE(at0.positions == cartoon.neutral.positions);  // bit for bit
  EXPECT_TRUE(at1.positions == p.remesh.positions);
  const Mesh half = blend_avatar(p.cartoon, p.remesh, 0.5);
  EXPECT_LT((half.positions - 0.5 * (cartoon.neutral.positions + p.remesh.positions)).cwiseAbs().maxCoeff(),
            1e-12);
  EXPECT_EQ(half.uvs, cartoon.neutral.uvs);
}

TEST(Personalize, RejectsBadInput) {
  const BlendshapeRig cartoon = builtin_cartoon_rig();
  Mesh no_features = cartoon.neutral;
  no_features.features.clear();
  EXPECT_THROW(personalize(no_features, cartoon.neutral), std::invalid_argument);
  Mesh fewer = cartoon.neutral;
  fewer.features.resize(10);
  EXPECT_THROW(personalize(cartoon.neutral, fewer), std::invalid_argument);
  EXPECT_THROW(blend_avatar(cartoon.neutral, cartoon.neutral, 1.5), std::invalid_argument);
  EXPECT_THROW(blend_avatar(cartoon.neutral, cartoon.neutral, std::nan("")), std::invalid_argument);
  Mesh small = cartoon.neutral;
  small.positions.conservativeResize(10, 3);
  EXPECT_THROW(blend_avatar(cartoon.neutral, small, 0.5), std::invalid_argument);
}

}  // namespace
}  // namespace toonface
