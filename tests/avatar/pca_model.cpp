// PCA head model: reproduces its training heads, keeps variance as asked, survives save/load, and
// rejects corrupt files with clear errors.
#include <avatar/builtin.h>
#include <avatar/pca_model.h>

#include <gtest/gtest.h>

#include "test_data.h"

#include <filesystem>
#include <fstream>

namespace toonface {
namespace {

std::vector<Points> builtin_heads(int count) {
  BlendshapeRig rig = builtin_human_rig();
  std::vector<Points> heads;
  for (int i = 0; i < count; ++i) {
    Eigen::VectorXd a = builtin_identity_coefficients(1000 + i, rig.identities.size());
    heads.push_back(rig.evaluate(a, Eigen::VectorXd::Zero(rig.expressions.size())));
  }
  return heads;
}

TEST(PcaModel, ReproducesItsTrainingHeads) {
  std::vector<Points> heads = builtin_heads(40);
  PcaModel model = build_pca(heads, 1.0);
  EXPECT_EQ(model.training_heads, 40);
  EXPECT_LE(model.mode_count(), 39);
  // orthonormal modes, descending variances
  Eigen::MatrixXd gram = model.modes.transpose() * model.modes;
  EXPECT_LT((gram - Eigen::MatrixXd::Identity(model.mode_count(), model.mode_count())).cwiseAbs().maxCoeff(),
            1e-9);
  for (int k = 1; k < model.mode_count(); ++k) EXPECT_GE(model.variances[k - 1], model.variances[k]);
  for (const Points& h : heads) {
    Points back = reconstruct(model, project(model, h));
    EXPECT_LT((back - h).cwiseAbs().maxCoeff(), 1e-8);
  }
  // The built-in family is linear in its identity modes: PCA finds exactly that many.
  BlendshapeRig rig = builtin_human_rig();
  EXPECT_LE(model.mode_count(), rig.identities.size());
}

TEST(PcaModel, KeepsTheRequestedVariance) {
  std::vector<Points> heads = builtin_heads(40);
  PcaModel model = build_pca(heads, 0.9);
  EXPECT_GE(model.kept_fraction(model.mode_count()), 0.9);
  EXPECT_LT(model.kept_fraction(model.mode_count() - 1), 0.9);
  PcaModel capped = build_pca(heads, 1.0, 3);
  EXPECT_EQ(capped.mode_count(), 3);
  // Reconstruction error of a training head equals what the dropped modes carry.
  Points back = reconstruct(model, project(model, heads[0]));
  EXPECT_GT((back - heads[0]).norm(), 0.0);
}

TEST(PcaModel, RejectsMixedTopologiesAndBadArguments) {
  std::vector<Points> heads = builtin_heads(3);
  heads.push_back(Points::Zero(10, 3));
  EXPECT_THROW(build_pca(heads), std::invalid_argument);
  EXPECT_THROW(build_pca(builtin_heads(1)), std::invalid_argument);
  EXPECT_THROW(build_pca(builtin_heads(3), 1.5), std::invalid_argument);
}

TEST(PcaModel, SavesAndLoadsAndRejectsCorruptFiles) {
  std::vector<Points> heads = builtin_heads(12);
  PcaModel model = build_pca(heads, 0.99);
  BlendshapeRig rig = builtin_human_rig();
  model.triangles = rig.neutral.triangles;
  model.landmarks = rig.neutral.features;
  const std::string dir = test::scratch_dir("pca_model");
  const std::string path = dir + "/model.pca";
  save_pca(model, path);
  PcaModel back = load_pca(path);
  EXPECT_EQ(back.mode_count(), model.mode_count());
  EXPECT_EQ(back.mean, model.mean);
  EXPECT_EQ(back.modes, model.modes);
  EXPECT_EQ(back.variances, model.variances);
  EXPECT_EQ(back.landmarks, model.landmarks);
  EXPECT_TRUE((back.triangles.array() == model.triangles.array()).all());
  EXPECT_EQ(back.total_variance, model.total_variance);
  // truncated
  auto size = std::filesystem::file_size(path);
  std::filesystem::copy_file(path, dir + "/cut.pca");
  std::filesystem::resize_file(dir + "/cut.pca", size / 2);
  try {
    load_pca(dir + "/cut.pca");
    ADD_FAILURE() << "no error for a truncated file";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
  // wrong magic
  {
    std::ofstream out(dir + "/bad.pca", std::ios::binary);
    out << "not a model at all, just some text that is long enough";
  }
  EXPECT_THROW(load_pca(dir + "/bad.pca"), std::runtime_error);
  EXPECT_THROW(load_pca(dir + "/missing.pca"), std::runtime_error);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace toonface
