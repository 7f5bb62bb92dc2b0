// EXT_meshopt_compression in the users' avatar loader: a glb encoded here with libmeshoptimizer's own
// encoders loads as its plain twin, gltfpack's -cc output of the Ready Player Me avatar (the real writer)
// loads as the original, and broken compressed views give one-line errors naming the bufferView.
#include <avatar/gltf_pose.h>
#include <avatar/gltf_scene.h>

#include "meshopt_glb.h"
#include "run_command.h"
#include "test_data.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>

using namespace toonface;
namespace fs = std::filesystem;

namespace {

std::string load_error(const std::vector<std::uint8_t>& bytes) {
  try {
    load_gltf_scene(bytes, "test.glb", "");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

std::string load_error_of(const std::string& path) {
  try {
    load_gltf_scene(path);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

// A triangle list as sorted triples, each rotated to start at its smallest corner (the index codec may
// rotate a triangle's corners; the winding stays).
std::vector<std::array<int, 3>> canonical(const Triangles& t) {
  std::vector<std::array<int, 3>> out;
  for (Eigen::Index r = 0; r < t.rows(); ++r) {
    std::array<int, 3> a = {t(r, 0), t(r, 1), t(r, 2)};
    std::rotate(a.begin(), std::min_element(a.begin(), a.end()), a.end());
    out.push_back(a);
  }
  std::sort(out.begin(), out.end());
  return out;
}

// The largest distance from a point of one set to the nearest point of the other (both ways).
double hausdorff(const Points& a, const Points& b) {
  const auto one_way = [](const Points& p, const Points& q) {
    double worst = 0;
    for (Eigen::Index i = 0; i < p.rows(); ++i)
      worst = std::max(worst, (q.rowwise() - p.row(i)).rowwise().squaredNorm().minCoeff());
    return std::sqrt(worst);
  };
  return std::max(one_way(a, b), one_way(b, a));
}

}  // namespace

TEST(GltfMeshopt, EncodedWithLibmeshoptimizerLoadsAsThePlainFile) {
  const test::MeshoptGrid grid = test::meshopt_grid(7);
  const GltfScene plain = load_gltf_scene(test::meshopt_grid_glb(grid, false).bytes(), "plain.glb", "");
  const std::vector<std::uint8_t> packed = test::meshopt_grid_glb(grid, true).bytes();
  const GltfScene s = load_gltf_scene(packed, "meshopt.glb", "");
  EXPECT_EQ(s.extensions_required.front(), "EXT_meshopt_compression");
  ASSERT_EQ(s.primitives.size(), 2u);
  ASSERT_EQ(plain.primitives.size(), 2u);
  for (std::size_t p = 0; p < 2; ++p) {
    const GltfPrimitive &a = plain.primitives[p], &b = s.primitives[p];
    ASSERT_EQ(b.positions.rows(), a.positions.rows());
    EXPECT_EQ(a.positions, b.positions) << "ATTRIBUTES without a filter are lossless";
    ASSERT_EQ(b.normals.rows(), a.normals.rows());
    // 8-bit octahedral normals: close to the float ones (an 8-bit step is 0.008), and still unit vectors.
    EXPECT_LT((a.normals - b.normals).cwiseAbs().maxCoeff(), 0.03);
    EXPECT_LT((b.normals.rowwise().norm().array() - 1).abs().maxCoeff(), 0.03);
    ASSERT_EQ(b.targets.size(), 1u);
    // Exponential with a 15-bit mantissa per vector: relative to the largest delta.
    const double largest = a.targets[0].positions.cwiseAbs().maxCoeff();
    EXPECT_GT(largest, 0);
    EXPECT_LT((a.targets[0].positions - b.targets[0].positions).cwiseAbs().maxCoeff(), largest * 1e-3);
  }
  // TRIANGLES keeps every triangle and its winding; INDICES (the strip) is exact.
  EXPECT_EQ(canonical(s.primitives[0].triangles), canonical(plain.primitives[0].triangles));
  EXPECT_EQ(s.primitives[0].triangles.rows(), 2 * 6 * 6);
  ASSERT_EQ(s.primitives[1].triangles.rows(), plain.primitives[1].triangles.rows());
  EXPECT_EQ(s.primitives[1].triangles, plain.primitives[1].triangles);
  EXPECT_EQ(s.meshes[0].target_names, std::vector<std::string>{"jawOpen"});

  // The same as .gltf JSON with the compressed BIN as a data: URI buffer and the fallback without a uri.
  test::MeshoptGlb g = test::meshopt_grid_glb(grid, true);
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string b64;
  for (std::size_t i = 0; i < g.bin.size(); i += 3) {
    const std::uint32_t v = (std::uint32_t(g.bin[i]) << 16) |
                            (i + 1 < g.bin.size() ? std::uint32_t(g.bin[i + 1]) << 8 : 0) |
                            (i + 2 < g.bin.size() ? g.bin[i + 2] : 0);
    for (int c = 0; c < 4; ++c)
      b64 += c < 2 || i + std::size_t(c) - 1 < g.bin.size() ? k[(v >> (18 - 6 * c)) & 63] : '=';
  }
  g.gltf["buffers"][0]["uri"] = "data:application/octet-stream;base64," + b64;
  const std::string text = g.gltf.dump();
  const GltfScene j =
      load_gltf_scene(std::vector<std::uint8_t>(text.begin(), text.end()), "meshopt.gltf", "");
  ASSERT_EQ(j.primitives.size(), 2u);
  EXPECT_EQ(j.primitives[0].positions, s.primitives[0].positions);
  EXPECT_EQ(canonical(j.primitives[0].triangles), canonical(s.primitives[0].triangles));
}

TEST(GltfMeshopt, BrokenCompressedViewsGiveOneLineErrorsNamingTheView) {
  const test::MeshoptGrid grid = test::meshopt_grid(5);
  const auto broken = [&](int view, const char* key, const nlohmann::json& value) {
    test::MeshoptGlb g = test::meshopt_grid_glb(grid, true);
    g.gltf["bufferViews"][view]["extensions"]["EXT_meshopt_compression"][key] = value;
    return load_error(g.bytes());
  };
  const auto expect_error = [](const std::string& e, int view, const std::string& why) {
    EXPECT_NE(e.find("test.glb: bufferView " + std::to_string(view) + " (EXT_meshopt_compression)"),
              std::string::npos)
        << e;
    EXPECT_NE(e.find(why), std::string::npos) << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  };
  const test::MeshoptGlb good = test::meshopt_grid_glb(grid, true);
  const std::size_t length0 =
      good.gltf["bufferViews"][0]["extensions"]["EXT_meshopt_compression"]["byteLength"];
  // A truncated stream (its last 8 bytes cut) and one running past the end of the BIN chunk.
  expect_error(broken(0, "byteLength", length0 - 8), 0, "meshopt_decodeVertexBuffer failed");
  expect_error(broken(0, "byteLength", length0 + 100000), 0, "run past the end of buffer 0");
  // Wrong modes: positions (stride 12) as TRIANGLES; the triangle list decoded as an index sequence
  // (another bitstream, refused); a mode that does not exist.
  expect_error(broken(0, "mode", "TRIANGLES"), 0, "byteStride 12 for TRIANGLES");
  expect_error(broken(3, "mode", "INDICES"), 3, "meshopt_decodeIndexSequence failed");
  expect_error(broken(0, "mode", "VERTICES"), 0, "unknown mode 'VERTICES'");
  expect_error(broken(1, "filter", "QUATERNION"), 1, "byteStride 4 for QUATERNION");
  expect_error(broken(1, "filter", "COLOR"), 1, "unknown filter 'COLOR'");
  expect_error(broken(3, "filter", "OCTAHEDRAL"), 3, "filter OCTAHEDRAL for TRIANGLES");
  expect_error(broken(3, "count", 7), 3, "count 7 for TRIANGLES");
  // Sizes: count * byteStride overflowing, more than the codecs can expand to, another byteLength.
  expect_error(broken(0, "count", std::uint64_t{1} << 62), 0, "is too large");
  expect_error(broken(0, "count", 1000000), 0, "cannot come from");
  expect_error(broken(0, "count", 24), 0, "is not count * byteStride");
  expect_error(broken(0, "byteStride", 2), 0, "byteStride 2 for ATTRIBUTES");
  expect_error(broken(0, "buffer", 1), 0, "its compressed data is in fallback buffer 1");
  expect_error(broken(0, "buffer", 7), 0, "no buffer 7");
  expect_error(broken(0, "byteOffset", -4), 0, "byteOffset is not a non-negative integer");
  {
    test::MeshoptGlb g = test::meshopt_grid_glb(grid, true);
    g.gltf["bufferViews"][2].erase("extensions");  // a plain view in the fallback buffer
    EXPECT_NE(load_error(g.bytes()).find("test.glb: bufferView 2 is in fallback buffer 1 but not compressed"),
              std::string::npos);
  }

  // Every truncation of the file and every byte of the BIN chunk flipped: an error or a scene, never
  // a crash (the decoders check their input; the accessors and indices are checked after them).
  const std::vector<std::uint8_t> bytes = good.bytes();
  int errors = 0;
  for (std::size_t n = 0; n < bytes.size(); n += 7)
    errors +=
        !load_error(std::vector<std::uint8_t>(bytes.begin(), bytes.begin() + std::ptrdiff_t(n))).empty();
  EXPECT_GT(errors, 0);
  const std::size_t bin = bytes.size() - good.bin.size();
  for (std::size_t i = bin; i < bytes.size(); ++i) {
    std::vector<std::uint8_t> flipped = bytes;
    flipped[i] ^= 0x5a;
    (void)load_error(flipped);
  }
}

TEST(GltfMeshopt, GltfpackCompressedReadyPlayerMeLoadsAsTheOriginal) {
  TOONFACE_REQUIRE_DATA("avatars/rpm-brunette-t.glb");
  const char* env = std::getenv("TOONFACE_GLTFPACK");
  const std::string cli = env ? env : test::source_file("build/gltfpack/node_modules/gltfpack/cli.js");
  if (!fs::exists(cli)) GTEST_SKIP() << "needs gltfpack at " << cli << " (tools/setup installs it)";
  if (test::run_shell("node --version").code != 0) GTEST_SKIP() << "needs node (tools/setup installs it)";
  const std::string original = test::data_file("avatars/rpm-brunette-t.glb");
  const std::string dir = test::scratch_dir("gltfpack");
  const GltfScene a = load_gltf_scene(original);

  // -cc: meshopt compression; -kn, -km: keep named nodes (the bones and the meshes' names) and materials.
  // Positions are quantized (14 bits over the avatar's 1.8 m: well under 1 mm) unless -noq.
  for (const std::string flags : {"-cc -kn -km", "-cc -kn -km -noq"}) {
    SCOPED_TRACE(flags);
    const std::string out = dir + "/packed.glb";
    const test::CommandResult r =
        test::run_shell("node '" + cli + "' " + flags + " -i '" + original + "' -o '" + out + "'");
    ASSERT_EQ(r.code, 0) << r.output;
    const GltfScene b = load_gltf_scene(out);
    EXPECT_NE(
        std::find(b.extensions_required.begin(), b.extensions_required.end(), "EXT_meshopt_compression"),
        b.extensions_required.end());
    ASSERT_EQ(b.meshes.size(), a.meshes.size());
    ASSERT_EQ(b.primitives.size(), a.primitives.size());
    EXPECT_EQ(b.skins.size(), a.skins.size());
    EXPECT_EQ(b.bones.head >= 0, a.bones.head >= 0);

    // gltfpack drops the meshes' names but keeps the named node above each: match meshes by name.
    const auto mesh_name = [](const GltfScene& s, const GltfPrimitive& p) {
      const GltfNode& n = s.nodes[std::size_t(p.node)];
      if (!s.meshes[std::size_t(p.mesh)].name.empty()) return s.meshes[std::size_t(p.mesh)].name;
      if (!n.name.empty() || n.parent < 0) return n.name;
      return s.nodes[std::size_t(n.parent)].name;
    };
    // The rest pose, and one with every morph target of each mesh at weight 0.5 (the deltas decoded).
    GltfPoser pa(a), pb(b);
    const Eigen::Matrix3d still = Eigen::Matrix3d::Identity();
    for (int posed = 0; posed < 2; ++posed) {
      std::vector<Eigen::VectorXd> wa, wb;
      for (const GltfMesh& m : a.meshes)
        wa.push_back(Eigen::VectorXd::Constant(Eigen::Index(m.target_names.size()), 0.5 * posed));
      for (const GltfMesh& m : b.meshes)
        wb.push_back(Eigen::VectorXd::Constant(Eigen::Index(m.target_names.size()), 0.5 * posed));
      pa.pose(wa, still);
      pb.pose(wb, still);
      std::map<std::string, std::size_t> index_b;
      for (std::size_t p = 0; p < b.primitives.size(); ++p) index_b[mesh_name(b, b.primitives[p])] = p;
      ASSERT_EQ(index_b.size(), b.primitives.size()) << "one primitive per named mesh";
      for (std::size_t p = 0; p < a.primitives.size(); ++p) {
        const std::string name = mesh_name(a, a.primitives[p]);
        SCOPED_TRACE(name + (posed ? " (targets at 0.5)" : " (rest)"));
        ASSERT_EQ(index_b.count(name), 1u);
        const std::size_t q = index_b[name];
        const GltfPrimitive &pa_ = a.primitives[p], &pb_ = b.primitives[q];
        EXPECT_EQ(b.meshes[std::size_t(pb_.mesh)].target_names, a.meshes[std::size_t(pa_.mesh)].target_names);
        // gltfpack welds vertices that became equal: a few fewer, never more; every triangle kept.
        EXPECT_LE(pb_.positions.rows(), pa_.positions.rows());
        EXPECT_GE(pb_.positions.rows(), pa_.positions.rows() * 99 / 100);
        EXPECT_EQ(pb_.triangles.rows(), pa_.triangles.rows());
        EXPECT_EQ(pb_.targets.size(), pa_.targets.size());
        const Points& xa = pa.positions()[p];
        const Points& xb = pb.positions()[q];
        EXPECT_LT((xa.colwise().minCoeff() - xb.colwise().minCoeff()).cwiseAbs().maxCoeff(), 1e-3);
        EXPECT_LT((xa.colwise().maxCoeff() - xb.colwise().maxCoeff()).cwiseAbs().maxCoeff(), 1e-3);
        EXPECT_LT(hausdorff(xa, xb), 1e-3);
      }
    }
  }
  // -cz writes KHR_meshopt_compression, whose vertex codec (version 1) Debian's libmeshoptimizer does not
  // decode: refused by name, with the way out.
  const test::CommandResult r =
      test::run_shell("node '" + cli + "' -cz -i '" + original + "' -o '" + dir + "/khr.glb'");
  ASSERT_EQ(r.code, 0) << r.output;
  const std::string e = load_error_of(dir + "/khr.glb");
  EXPECT_NE(e.find("needs the glTF extension KHR_meshopt_compression"), std::string::npos) << e;
  EXPECT_NE(e.find("gltfpack -cc"), std::string::npos) << e;
  fs::remove_all(dir);
}
