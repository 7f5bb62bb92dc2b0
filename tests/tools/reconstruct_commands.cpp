// build-pca, eval-reconstruct and build-avatar on a fresh machine (TOONFACE_DATA = an empty folder:
// the built-in head model and cartoon), and their clear errors on bad input.
#include <avatar/builtin.h>
#include <avatar/mesh_io.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "run_command.h"
#include "test_data.h"

#include <cmath>
#include <filesystem>
#include <fstream>

namespace {

namespace fs = std::filesystem;

using toonface::test::CommandResult;
using toonface::test::expect_error;

// Runs the binary with TOONFACE_DATA pointing to an empty folder (no ../shared either: the flag wins).
CommandResult run(const std::string& args, const std::string& empty_data) {
  return toonface::test::run_toonface(args, "TOONFACE_DATA=" + empty_data);
}

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

// A photo of a face we know: the built-in head's landmarks projected into a 400x400 grey image.
void synthetic_photo(const std::string& dir) {
  const toonface::BlendshapeRig rig = toonface::builtin_human_rig(3);
  cv::Mat image(400, 400, CV_8UC3, cv::Scalar(120, 120, 120));
  cv::imwrite(dir + "/photo.png", image);
  std::ofstream pts(dir + "/photo.pts");
  pts << "version: 1\nn_points: 68\n{\n";
  // Orthographic-ish: x right, y down, 200 px across the jaw, centred.
  const double width = (rig.neutral.positions.row(rig.neutral.features[16]) -
                        rig.neutral.positions.row(rig.neutral.features[0]))
                           .norm();
  const double s = 200.0 / width;
  for (int v : rig.neutral.features)
    pts << 200 + s * rig.neutral.positions(v, 0) << " " << 220 - s * rig.neutral.positions(v, 1) << "\n";
  pts << "}\n";
}

}  // namespace

TEST(ReconstructCommands, BuildPcaAndEvalReconstructWithBuiltinAssets) {
  const std::string dir = toonface::test::scratch_dir("recon_builtin");
  const std::string empty = dir + "/empty";
  fs::create_directories(empty);
  CommandResult pca =
      run("build-pca --from-rig builtin --n 30 -o " + dir + "/m.pca --report " + dir + "/pca.json", empty);
  ASSERT_EQ(pca.code, 0) << pca.output;
  EXPECT_GT(read_json(dir + "/pca.json")["modes"].get<int>(), 0);
  CommandResult eval =
      run("eval-reconstruct --model builtin --n 8 --heads 40 --report " + dir + "/r.json", empty);
  ASSERT_EQ(eval.code, 0) << eval.output;
  nlohmann::json r = read_json(dir + "/r.json");
  for (const char* key : {"vertex_rms_mm", "mean_face_rms_mm", "landmark_reprojection_px", "ms_per_fit"}) {
    ASSERT_TRUE(r.contains(key)) << key;
    EXPECT_TRUE(std::isfinite(r[key].get<double>())) << key;
  }
  // Sanity (not the bar, which is for ICT): the fit did not run away from the face.
  EXPECT_LT(r["vertex_rms_mm"].get<double>(), 2.0 * r["mean_face_rms_mm"].get<double>());
  EXPECT_LT(r["landmark_reprojection_px"].get<double>(), 3.0);
  // A saved model can be evaluated too.
  CommandResult saved = run(
      "eval-reconstruct --model builtin --n 2 --pca " + dir + "/m.pca --report " + dir + "/r2.json", empty);
  EXPECT_EQ(saved.code, 0) << saved.output;
  expect_error(run("eval-reconstruct --model ict --n 2 --report " + dir + "/r3.json", empty),
               "ICT-FaceKit not found");
}

TEST(ReconstructCommands, BuildAvatarWithBuiltinAssets) {
  const std::string dir = toonface::test::scratch_dir("avatar_builtin");
  const std::string empty = dir + "/empty";
  fs::create_directories(empty);
  synthetic_photo(dir);
  CommandResult r = run("build-avatar --photo " + dir + "/photo.png --landmarks " + dir +
                            "/photo.pts --alpha 0.75 -o " + dir + "/out",
                        empty);
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* file :
       {"avatar.glb", "avatar.json", "build_avatar.json", "avatar.obj", "avatar_landmarks.txt",
        "reconstruction.obj", "remesh.obj", "photo_landmarks.png", "blends.png", "figure.png", "texture.png"})
    EXPECT_TRUE(fs::exists(dir + "/out/" + file)) << file;
  nlohmann::json info = read_json(dir + "/out/build_avatar.json");
  EXPECT_EQ(info["cartoon"], "builtin-cartoon");
  EXPECT_EQ(info["head_model"], "builtin-human");
  EXPECT_DOUBLE_EQ(info["alpha"].get<double>(), 0.75);
  const toonface::Mesh avatar = toonface::read_mesh(dir + "/out/avatar.obj");
  const toonface::BlendshapeRig cartoon = toonface::builtin_cartoon_rig();
  EXPECT_EQ(avatar.triangle_count(), cartoon.neutral.triangle_count());
  EXPECT_TRUE(avatar.has_uvs());
}

TEST(ReconstructCommands, BuildAvatarBadInput) {
  const std::string dir = toonface::test::scratch_dir("avatar_bad");
  const std::string empty = dir + "/empty";
  fs::create_directories(empty);
  std::ofstream(dir + "/junk.jpg") << "not an image";
  expect_error(run("build-avatar --photo " + dir + "/junk.jpg -o " + dir + "/out", empty),
               "cannot read image");
  expect_error(run("build-avatar --photo " + dir + "/missing.png -o " + dir + "/out", empty),
               "cannot read image");
  cv::imwrite(dir + "/blank.png", cv::Mat(240, 320, CV_8UC3, cv::Scalar(200, 200, 200)));
  expect_error(run("build-avatar --photo " + dir + "/blank.png -o " + dir + "/out", empty), "no face found");
  // A cartoon mesh nobody annotated.
  std::ofstream(dir + "/blob.obj")
      << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 1 4 3\n";
  expect_error(
      run("build-avatar --photo " + dir + "/blank.png --cartoon " + dir + "/blob.obj -o " + dir + "/out",
          empty),
      "no 68-point landmarks");
  expect_error(run("build-avatar --photo " + dir + "/blank.png --alpha 2 -o " + dir + "/out", empty),
               "alpha");
}

TEST(ReconstructCommands, BuildAvatarTakesTheLargestOfSeveralFaces) {
  TOONFACE_REQUIRE_DATA("faces/extra/dlib-examples/bald_guys.jpg");
  const std::string dir = toonface::test::scratch_dir("avatar_many");
  const std::string photo = toonface::test::data_file("faces/extra/dlib-examples/bald_guys.jpg");
  CommandResult r =
      run("build-avatar --photo " + photo + " --model builtin --cartoon builtin -o " + dir + "/out",
          dir + "/none");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("using the largest"), std::string::npos) << r.output;
}
