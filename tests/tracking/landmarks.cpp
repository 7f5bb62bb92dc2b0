// Landmark files, NME, mirroring and boxes.
#include "tracking/landmarks.h"
#include "test_data.h"
#include "tracking/face_dataset.h"

#include <fstream>
#include <set>

using namespace toonface;

namespace {
Landmarks grid_shape() {
  Landmarks s;
  for (int k = 0; k < kNumLandmarks; ++k) s.row(k) << 10.f + 3.f * (k % 9), 20.f + 4.f * (k / 9);
  return s;
}
}  // namespace

TEST(Landmarks, PtsRoundTrip) {
  std::string dir = test::scratch_dir("pts");
  Landmarks s = grid_shape();
  write_pts(dir + "/a.pts", s);
  Landmarks r = read_pts(dir + "/a.pts");
  EXPECT_LT((r - s).cwiseAbs().maxCoeff(), 1e-4f);
}

TEST(Landmarks, PtsWrongCountIsAClearError) {
  std::string dir = test::scratch_dir("pts_bad");
  {
    std::ofstream out(dir + "/short.pts");
    out << "version: 1\nn_points: 5\n{\n1 2\n3 4\n5 6\n7 8\n9 10\n}\n";
  }
  try {
    read_pts(dir + "/short.pts");
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("5 points, expected 68"), std::string::npos) << e.what();
  }
  {
    std::ofstream out(dir + "/garbage.pts");
    out << "version: 1\nn_points: 68\n{\n1 two\n}\n";
  }
  EXPECT_THROW(read_pts(dir + "/garbage.pts"), std::runtime_error);
  {
    std::ofstream out(dir + "/open.pts");
    out << "version: 1\nn_points: 68\n{\n1 2\n";
  }
  EXPECT_THROW(read_pts(dir + "/open.pts"), std::runtime_error);
  EXPECT_THROW(read_pts(dir + "/missing.pts"), std::runtime_error);
}

TEST(Landmarks, MirrorIsAnInvolutionAndSwapsEyes) {
  const auto& m = mirror_index();
  for (int k = 0; k < kNumLandmarks; ++k) EXPECT_EQ(m[m[k]], k);
  EXPECT_EQ(m[36], 45);
  EXPECT_EQ(m[0], 16);
  EXPECT_EQ(m[30], 30);
  EXPECT_EQ(m[48], 54);
  Landmarks s = grid_shape();
  Landmarks back = mirror_landmarks(mirror_landmarks(s, 100), 100);
  EXPECT_LT((back - s).cwiseAbs().maxCoeff(), 1e-5f);
}

TEST(Landmarks, MirroredRealShapeKeepsLeftAndRight) {
  TOONFACE_REQUIRE_DATA("faces/300w/afw");
  auto faces = list_face_files(test::data_file("faces/300w/afw"));
  Landmarks s = read_pts(faces.front().pts);
  Landmarks m = mirror_landmarks(s, 400);
  // The subject's right eye corner (36) stays left of the left one (45) in the image.
  EXPECT_LT(s(36, 0), s(45, 0));
  EXPECT_LT(m(36, 0), m(45, 0));
  EXPECT_NEAR(interocular_distance(m), interocular_distance(s), 1e-3f);
}

TEST(Landmarks, NmeAndBoxes) {
  Landmarks s = grid_shape();
  s.row(36) << 0, 0;
  s.row(45) << 40, 0;
  Landmarks moved = s;
  moved.col(0).array() += 2.f;
  EXPECT_NEAR(nme(moved, s), 2.f / 40.f, 1e-6f);
  cv::Rect2f b = landmark_box(s);
  cv::Rect2f d = detector_like_box(s);
  EXPECT_NEAR(d.width, 1.02f * std::sqrt(b.width * b.height), 1e-3f);
  EXPECT_LT(d.y + 0.5f * d.height, b.y + 0.5f * b.height);
  EXPECT_NEAR(box_iou(b, b), 1.f, 1e-6f);
}

TEST(FaceDataset, HoldoutIsEveryTenthBySortedName) {
  TOONFACE_REQUIRE_DATA("faces/300w/afw");
  std::string dir = test::data_file("faces/300w/afw");
  auto all = select_faces({dir}, FaceSplit::all);
  auto train = select_faces({dir}, FaceSplit::train);
  auto held = select_faces({dir}, FaceSplit::holdout);
  EXPECT_EQ(train.size() + held.size(), all.size());
  ASSERT_GE(all.size(), 10u);
  EXPECT_EQ(held.front().name, all[9].name);
  for (const auto& h : held)
    for (const auto& t : train) ASSERT_NE(h.name, t.name);
  EXPECT_THROW(list_face_files("/nonexistent/folder"), std::runtime_error);
}

// The validation split is carved from the training faces (indices 4, 14, 24...), never overlaps the
// held-out ones, and is exactly what train-asm --holdout-every 5 leaves out besides them.
TEST(FaceDataset, ValidationIsCarvedFromTheTrainingFaces) {
  TOONFACE_REQUIRE_DATA("faces/300w/afw");
  std::string dir = test::data_file("faces/300w/afw");
  auto all = select_faces({dir}, FaceSplit::all);
  auto train = select_faces({dir}, FaceSplit::train);
  auto held = select_faces({dir}, FaceSplit::holdout);
  auto val = select_faces({dir}, FaceSplit::validation);
  auto train5 = select_faces({dir}, FaceSplit::train, 5);
  ASSERT_GE(all.size(), 20u);
  EXPECT_EQ(val.front().name, all[4].name);
  EXPECT_EQ(val[1].name, all[14].name);
  EXPECT_EQ(val.size(), (all.size() + 5) / 10);
  auto names = [](const std::vector<FaceFile>& v) {
    std::set<std::string> s;
    for (const auto& f : v) s.insert(f.name);
    return s;
  };
  std::set<std::string> t = names(train), h = names(held), v = names(val), t5 = names(train5);
  for (const auto& n : v) {
    EXPECT_TRUE(t.count(n)) << n << " is not a training face";
    EXPECT_FALSE(h.count(n)) << n << " is held out";
    EXPECT_FALSE(t5.count(n)) << n << " is trained on by --holdout-every 5";
  }
  EXPECT_EQ(t5.size() + v.size() + h.size(), all.size());
  EXPECT_THROW(select_faces({dir}, FaceSplit::validation, 5), std::invalid_argument);
}

// Other validation folds (train-asm --validation-fold R): fold R is the training faces at index R mod 10,
// training_minus_validation is the rest of the training faces, and fold 4 is the default validation split
// (so train-asm --validation-fold 4 trains on what --holdout-every 5 does).
TEST(FaceDataset, ValidationFoldsPartitionTheTrainingFaces) {
  TOONFACE_REQUIRE_DATA("faces/300w/afw");
  std::string dir = test::data_file("faces/300w/afw");
  auto all = select_faces({dir}, FaceSplit::all);
  auto train = select_faces({dir}, FaceSplit::train);
  auto names = [](const std::vector<FaceFile>& v) {
    std::vector<std::string> s;
    for (const auto& f : v) s.push_back(f.name);
    return s;
  };
  EXPECT_EQ(names(select_faces({dir}, FaceSplit::validation, 10, 4)),
            names(select_faces({dir}, FaceSplit::validation)));
  EXPECT_EQ(names(select_faces({dir}, FaceSplit::training_minus_validation, 10, 4)),
            names(select_faces({dir}, FaceSplit::train, 5)));
  size_t total = 0;
  for (int r = 0; r <= 8; ++r) {
    auto fold = select_faces({dir}, FaceSplit::validation, 10, r);
    auto rest = select_faces({dir}, FaceSplit::training_minus_validation, 10, r);
    ASSERT_FALSE(fold.empty());
    EXPECT_EQ(fold.front().name, all[r].name);
    EXPECT_EQ(fold.size() + rest.size(), train.size()) << "fold " << r;
    total += fold.size();
  }
  EXPECT_EQ(total, train.size()) << "the 9 folds cover every training face once";
  EXPECT_THROW(select_faces({dir}, FaceSplit::validation, 10, 9), std::invalid_argument);
  EXPECT_THROW(select_faces({dir}, FaceSplit::training_minus_validation, 10, 9), std::invalid_argument);
}
