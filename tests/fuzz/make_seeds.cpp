// Writes the binary seed inputs of the fuzz corpus (tests/fuzz/corpus/*/): small but valid files of
// each binary format, made by the project's own writers so that they follow the format exactly.
//   fuzz_make_seeds CORPUS_FOLDER    (writes pca/, asm/, ict/, ply/, glb/, avatar_json/, jpeg/ seeds below
//   it)
#include <avatar/avatar_format.h>
#include <avatar/mesh_io.h>
#include <avatar/pca_model.h>
#include <training/asm_training.h>

#include <turbojpeg.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "meshopt_glb.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

namespace fs = std::filesystem;
using namespace toonface;

namespace {

Mesh grid_mesh(int n) {
  Mesh m;
  m.positions.resize(n * n, 3);
  m.uvs.resize(n * n, 2);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      m.positions.row(y * n + x) << x, y, 0.1 * x * y;
      m.uvs.row(y * n + x) << x / double(n - 1), y / double(n - 1);
    }
  m.triangles.resize(2 * (n - 1) * (n - 1), 3);
  int t = 0;
  for (int y = 0; y + 1 < n; ++y)
    for (int x = 0; x + 1 < n; ++x) {
      int a = y * n + x;
      m.triangles.row(t++) << a, a + 1, a + n + 1;
      m.triangles.row(t++) << a, a + n + 1, a + n;
    }
  return m;
}

void write_pca(const fs::path& dir) {
  Mesh g = grid_mesh(3);
  std::vector<Points> heads;
  for (int i = 0; i < 3; ++i)
    heads.push_back(g.positions * (1.0 + 0.1 * i) + Points::Constant(9, 3, 0.01 * i * i));
  PcaModel model = build_pca(heads, 1.0);
  model.triangles = g.triangles;
  model.landmarks = {0, 4, 8};
  save_pca(model, (dir / "seed.tfpca").string());
}

// A tiny ASM: one coarse stage with a 1 x 1 grid, trained on synthetic faces (a drawn ellipse of dots).
void write_asm(const fs::path& dir) {
  std::mt19937 rng(1);
  std::normal_distribution<float> noise(0.f, 1.5f);
  std::vector<AsmTrainingFace> faces;
  for (int f = 0; f < 12; ++f) {
    AsmTrainingFace face;
    face.image = cv::Mat(160, 160, CV_8UC1, cv::Scalar(90));
    for (int k = 0; k < kNumLandmarks; ++k) {
      const float a = 6.2831853f * k / kNumLandmarks;
      face.landmarks(k, 0) = 80 + 40 * std::cos(a) + noise(rng);
      face.landmarks(k, 1) = 80 + (45 + 2 * f) * std::sin(a) + noise(rng);
      cv::circle(face.image, cv::Point(int(face.landmarks(k, 0)), int(face.landmarks(k, 1))), 2,
                 cv::Scalar(200), -1);
    }
    faces.push_back(face);
  }
  AsmTrainOptions options;
  options.starts_per_face = 2;
  options.threads = 1;
  options.verbose = false;
  AsmStage stage;
  stage.frame_iod = 16;
  stage.cell = 8;
  stage.grid = 1;
  options.stages = {stage};
  train_asm(faces, options).save((dir / "seed.tfasm").string());
  // The same with pose bins: a version 3 file.
  options.turn_stages = 1;
  options.turn_threshold = 0.05f;
  train_asm(faces, options).save((dir / "seed_turn.tfasm").string());
}

// An ICT head_skin_shapes.bin for fuzz_ict's fixed 9 x 9 grid: neutral + one identity + one expression.
void write_ict(const fs::path& dir) {
  const std::uint32_t header[3] = {1, 81, 2};
  std::ofstream out(dir / "seed.bin", std::ios::binary);
  out.write("ICTB", 4);
  out.write(reinterpret_cast<const char*>(header), sizeof header);
  for (const char* name : {"identity000", "jawOpen"}) {
    char buf[32] = {0};
    std::strncpy(buf, name, sizeof buf - 1);
    out.write(buf, 32);
  }
  for (int s = 0; s < 3; ++s)
    for (int v = 0; v < 81; ++v) {
      float p[3] = {float(v % 9), float(v / 9), s * 0.01f * v};
      out.write(reinterpret_cast<const char*>(p), sizeof p);
    }
}

// A tiny rig as avatar.glb (the glb seed) and its avatar.json (the avatar_json seed).
void write_avatar(const fs::path& corpus) {
  BlendshapeRig rig;
  rig.name = "seed";
  rig.neutral = grid_mesh(3);
  rig.neutral.features = {0, 4, 8};
  rig.expressions.names = {"jawOpen", "eyeBlink_L"};
  rig.expressions.deltas = {Points::Constant(9, 3, 0.1), Points::Constant(9, 3, -0.2)};
  const fs::path folder = corpus / "avatar_tmp";
  AvatarInfo info;
  info.source = "fuzz seed";
  info.parameters["method"] = "grbf";
  save_avatar(rig, folder.string(), info);
  fs::copy_file(folder / "avatar.glb", corpus / "glb" / "seed.glb", fs::copy_options::overwrite_existing);
  fs::copy_file(folder / "avatar.json", corpus / "avatar_json" / "seed.json",
                fs::copy_options::overwrite_existing);
  fs::remove_all(folder);
}

// The grid of tests/common/meshopt_glb.h with EXT_meshopt_compression: every mode, two filters.
void write_meshopt(const fs::path& corpus) {
  const std::vector<std::uint8_t> bytes = test::meshopt_grid_glb(test::meshopt_grid(4), true).bytes();
  std::ofstream(corpus / "glb" / "meshopt_grid.glb", std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}

// Small JPEGs of the kinds cameras and MJPEG files carry (4:2:0, 4:2:2, 4:4:4, grey, progressive,
// restart markers, no Huffman tables as in UVC MJPEG, padding after the end marker, a cut one).
void write_jpeg(const fs::path& dir) {
  cv::Mat image(48, 64, CV_8UC3);
  for (int y = 0; y < image.rows; ++y)
    for (int x = 0; x < image.cols; ++x) image.at<cv::Vec3b>(y, x) = cv::Vec3b(4 * x, 5 * y, (x * y) % 256);
  cv::circle(image, {32, 24}, 12, cv::Scalar(255, 255, 255), cv::FILLED);
  auto save = [&](const std::string& name, const cv::Mat& img, std::vector<int> params) {
    std::vector<unsigned char> bytes;
    params.insert(params.end(), {cv::IMWRITE_JPEG_QUALITY, 75});
    cv::imencode(".jpg", img, bytes, params);
    std::ofstream(dir / name, std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    return bytes;
  };
  auto write = [&](const std::string& name, const std::vector<unsigned char>& bytes) {
    std::ofstream(dir / name, std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  };
  std::vector<unsigned char> plain = save("seed_420.jpg", image, {});
  save("seed_progressive.jpg", image, {cv::IMWRITE_JPEG_PROGRESSIVE, 1});
  save("seed_restart.jpg", image, {cv::IMWRITE_JPEG_RST_INTERVAL, 2});
  cv::Mat grey, odd;
  cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  save("seed_grey.jpg", grey, {});
  cv::resize(image, odd, {17, 13});
  save("seed_17x13.jpg", odd, {});
  // Other chroma subsamplings (OpenCV 4.6's writer only does 4:2:0).
  tjhandle handle = tjInitCompress();
  for (auto [name, subsampling] :
       {std::pair{"seed_422.jpg", TJSAMP_422}, std::pair{"seed_444.jpg", TJSAMP_444},
        std::pair{"seed_440.jpg", TJSAMP_440}}) {
    unsigned char* buffer = nullptr;
    unsigned long size = 0;
    if (tjCompress2(handle, image.data, image.cols, int(image.step), image.rows, TJPF_BGR, &buffer, &size,
                    subsampling, 75, 0) == 0)
      write(name, std::vector<unsigned char>(buffer, buffer + size));
    tjFree(buffer);
  }
  tjDestroy(handle);
  // UVC MJPEG frames leave out the Huffman tables (DHT, FF C4): the decoder must use the standard ones.
  std::vector<unsigned char> no_dht;
  for (std::size_t i = 0; i < plain.size();) {
    if (i + 3 < plain.size() && plain[i] == 0xFF && plain[i + 1] == 0xC4) {
      i += 2 + (plain[i + 2] << 8 | plain[i + 3]);
      continue;
    }
    if (i + 1 < plain.size() && plain[i] == 0xFF && plain[i + 1] == 0xDA) {  // start of scan: the rest as is
      no_dht.insert(no_dht.end(), plain.begin() + std::ptrdiff_t(i), plain.end());
      break;
    }
    no_dht.push_back(plain[i++]);
  }
  write("seed_no_dht.jpg", no_dht);
  std::vector<unsigned char> padded = plain;
  padded.resize(plain.size() + 64, 0);
  write("seed_padded.jpg", padded);
  write("seed_cut.jpg",
        std::vector<unsigned char>(plain.begin(), plain.begin() + std::ptrdiff_t(plain.size() / 2)));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_make_seeds CORPUS_FOLDER\n");
    return 2;
  }
  const fs::path root(argv[1]);
  for (const char* sub : {"pca", "asm", "ict", "ply", "glb", "avatar_json", "jpeg"})
    fs::create_directories(root / sub);
  write_pca(root / "pca");
  write_asm(root / "asm");
  write_ict(root / "ict");
  write_mesh(grid_mesh(3), (root / "ply" / "seed_binary.ply").string());
  write_avatar(root);
  write_meshopt(root);
  write_jpeg(root / "jpeg");
  std::printf("seeds written under %s\n", root.c_str());
  return 0;
}
