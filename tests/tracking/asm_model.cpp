// The committed ASM model: loads, rejects damaged files, and fits real photos within a stated NME.
#include "test_data.h"
#include "tracking/asm.h"
#include "tracking/face_dataset.h"

#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <fstream>

using namespace toonface;

namespace {

std::vector<char> read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const std::string& path, const std::vector<char>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string load_error(const std::string& path) {
  try {
    ActiveShapeModel::load(path);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(AsmModel, CommittedModelLoads) {
  ActiveShapeModel m = ActiveShapeModel::load(default_asm_model_path());
  EXPECT_GE(m.pdm().num_modes(), 5);
  EXPECT_GE(m.stages().size(), 2u);
  EXPECT_LT(std::filesystem::file_size(default_asm_model_path()), 5u << 20)
      << "model should be a few MB at most";
}

TEST(AsmModel, DamagedFilesAreClearErrors) {
  std::string dir = test::scratch_dir("asm_bad");
  std::vector<char> good = read_bytes(default_asm_model_path());
  ASSERT_GT(good.size(), 1000u);

  EXPECT_NE(load_error(dir + "/missing.tfasm").find("not found"), std::string::npos);

  write_bytes(dir + "/empty.tfasm", {});
  EXPECT_NE(load_error(dir + "/empty.tfasm").find("not a toonface ASM model"), std::string::npos);

  std::vector<char> text = {'h', 'e', 'l', 'l', 'o', ' ', 'w', 'o', 'r', 'l', 'd', '\n'};
  write_bytes(dir + "/text.tfasm", text);
  EXPECT_NE(load_error(dir + "/text.tfasm").find("not a toonface ASM model"), std::string::npos);

  std::vector<char> truncated(good.begin(), good.begin() + good.size() / 2);
  write_bytes(dir + "/truncated.tfasm", truncated);
  EXPECT_NE(load_error(dir + "/truncated.tfasm").find("truncated"), std::string::npos);

  std::vector<char> flipped = good;
  flipped[flipped.size() / 2] ^= 0x10;
  write_bytes(dir + "/flipped.tfasm", flipped);
  EXPECT_NE(load_error(dir + "/flipped.tfasm").find("corrupt"), std::string::npos);

  std::vector<char> version = good;
  version[8] = 99;
  write_bytes(dir + "/version.tfasm", version);
  EXPECT_NE(load_error(dir + "/version.tfasm").find("version"), std::string::npos);
}

TEST(AsmModel, SaveLoadRoundTrip) {
  ActiveShapeModel m = ActiveShapeModel::load(default_asm_model_path());
  std::string path = test::scratch_dir("asm_rt") + "/m.tfasm";
  m.save(path);
  ActiveShapeModel r = ActiveShapeModel::load(path);
  EXPECT_EQ(read_bytes(path), read_bytes(default_asm_model_path()));
  EXPECT_EQ(r.stages().size(), m.stages().size());
}

TEST(AsmModel, BadImagesAreClearErrors) {
  ActiveShapeModel m = ActiveShapeModel::load(default_asm_model_path());
  EXPECT_THROW(m.fit(cv::Mat(), cv::Rect2f(0, 0, 50, 50)), std::invalid_argument);
  EXPECT_THROW(m.fit(cv::Mat(100, 100, CV_32F, cv::Scalar(0)), cv::Rect2f(0, 0, 50, 50)),
               std::invalid_argument);
  EXPECT_THROW(m.fit(cv::Mat(100, 100, CV_8U, cv::Scalar(0)), cv::Rect2f(0, 0, 0, 0)), std::invalid_argument);
  // A blank image is no face: the fit must not be trusted.
  FitResult r = m.fit(cv::Mat(200, 200, CV_8U, cv::Scalar(128)), cv::Rect2f(50, 50, 100, 100));
  EXPECT_TRUE(r.landmarks.allFinite());
  EXPECT_LT(r.quality, m.lost_quality());
}

// Held-out photos (never trained on): every 10th of HELEN-train and AFW by sorted name. Started from the
// landmark-derived box in the detector's convention (the ground-truth protocol), the fit's mean NME over
// 12 of them must be below 0.06 and at most 2 may fail (NME > 0.08); the whole held-out set measures
// about 0.047 with 6% failures (docs/notes-tracking.md).
TEST(AsmModel, FitsHeldOutRealPhotos) {
  TOONFACE_REQUIRE_DATA("faces/300w/helen-train");
  ActiveShapeModel m = ActiveShapeModel::load(default_asm_model_path());
  auto held = select_faces({test::data_file("faces/300w/helen-train"), test::data_file("faces/300w/afw")},
                           FaceSplit::holdout);
  ASSERT_GE(held.size(), 20u);
  double sum = 0;
  int n = 0, failures = 0;
  for (size_t i = 0; i < held.size(); i += held.size() / 12) {
    cv::Mat image = cv::imread(held[i].image);
    ASSERT_FALSE(image.empty()) << held[i].image;
    Landmarks truth = read_pts(held[i].pts);
    FitResult r = m.fit(image, detector_like_box(truth));
    float e = nme(r.landmarks, truth);
    failures += e > 0.08f;
    EXPECT_LT(e, 0.25f) << held[i].name << ": landmarks off the face";
    sum += e;
    ++n;
  }
  EXPECT_LT(sum / n, 0.06) << "mean NME over " << n << " held-out photos";
  EXPECT_LE(failures, 2) << "of " << n << " held-out photos";
}
