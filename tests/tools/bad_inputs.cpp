// Bad input to `toonface remesh` (issue 2): each case must end with exactly one line
// `toonface: error: ...` naming what is wrong, exit code 1, and never a signal (crash, abort).
// Every case starts from a valid command (checked to succeed) and breaks one thing.
#include "run_command.h"
#include "test_data.h"

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

namespace {

using toonface::test::CommandResult;

CommandResult run(const std::string& args) {
  return toonface::test::run_shell(std::string(TOONFACE_BIN) + " " + args);
}

/// A 6 x 6 vertex grid, gently curved, as OBJ text; \p extra is appended.
std::string grid_obj(double bend, const std::string& extra = "") {
  std::ostringstream s;
  const int n = 6;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) s << "v " << x << " " << y << " " << bend * (x - 2.5) * (x - 2.5) << "\n";
  for (int y = 0; y + 1 < n; ++y)
    for (int x = 0; x + 1 < n; ++x) {
      const int a = y * n + x + 1;
      s << "f " << a << " " << a + 1 << " " << a + n + 1 << "\nf " << a << " " << a + n + 1 << " " << a + n
        << "\n";
    }
  s << extra;
  return s.str();
}

class RemeshBadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = toonface::test::scratch_dir(
        "bad_inputs_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    write("source.obj", grid_obj(0.05));  // curved: coplanar features make the RBF singular
    write("target.obj", grid_obj(0.1));
    write("source.txt", "0\n5\n30\n35\n14\n");
    write("target.txt", "0\n5\n30\n35\n15\n");
  }
  std::string path(const std::string& name) const { return dir_ + "/" + name; }
  void write(const std::string& name, const std::string& text) const { std::ofstream(path(name)) << text; }
  /// remesh with the named files (defaults: the valid ones).
  CommandResult remesh(const std::string& source = "source.obj", const std::string& target = "target.obj",
                       const std::string& source_landmarks = "source.txt",
                       const std::string& target_landmarks = "target.txt") const {
    return run("remesh " + path(source) + " " + path(target) + " -o " + path("out.obj") +
               " --source-landmarks " + path(source_landmarks) + " --target-landmarks " +
               path(target_landmarks));
  }
  std::string dir_;
};

/// The whole output is one line `toonface: error: ...` containing every one of \p needles; exit 1.
void expect_clear_error(const CommandResult& r, std::initializer_list<std::string> needles) {
  EXPECT_FALSE(r.signaled) << "killed by a signal:\n" << r.output;
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_EQ(r.output.rfind("toonface: error: ", 0), 0u) << r.output;
  ASSERT_FALSE(r.output.empty());
  EXPECT_EQ(r.output.find('\n'), r.output.size() - 1) << "more than one line:\n" << r.output;
  for (const std::string& n : needles)
    EXPECT_NE(r.output.find(n), std::string::npos) << n << "\n" << r.output;
}

}  // namespace

TEST_F(RemeshBadInput, ValidInputsSucceed) {
  // The control: the files every other case breaks one of are fine as they are.
  const CommandResult r = remesh();
  EXPECT_FALSE(r.signaled) << r.output;
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(std::ifstream(path("out.obj")).good());
}

TEST_F(RemeshBadInput, MissingFile) {
  expect_clear_error(remesh("nowhere.obj"), {"nowhere.obj", "no such file"});
  expect_clear_error(remesh("source.obj", "target.obj", "source.txt", "nowhere.txt"), {"nowhere.txt"});
}

TEST_F(RemeshBadInput, UnreadableFile) {
  // A folder where a mesh file is expected.
  std::filesystem::create_directories(path("folder.obj"));
  expect_clear_error(remesh("source.obj", "folder.obj"), {"folder.obj"});
  // A landmark "file" that is a folder.
  std::filesystem::create_directories(path("folder.txt"));
  expect_clear_error(remesh("source.obj", "target.obj", "folder.txt"), {"folder.txt"});
}

TEST_F(RemeshBadInput, FileWithoutReadPermission) {
  if (::geteuid() == 0) GTEST_SKIP() << "running as root: permissions do not stop reading";
  write("locked.obj", grid_obj(0.1));
  ::chmod(path("locked.obj").c_str(), 0);
  expect_clear_error(remesh("source.obj", "locked.obj"), {"locked.obj"});
}

TEST_F(RemeshBadInput, ObjIndexOutOfRange) {
  write("bad.obj", grid_obj(0.1, "f 1 2 37\n"));
  expect_clear_error(remesh("source.obj", "bad.obj"), {"bad.obj", "out of range"});
  write("zero.obj", grid_obj(0.1, "f 0 1 2\n"));  // OBJ indices start at 1
  expect_clear_error(remesh("zero.obj"), {"zero.obj"});
  write("negative.obj", grid_obj(0.1, "f -40 1 2\n"));
  expect_clear_error(remesh("negative.obj"), {"negative.obj", "out of range"});
}

TEST_F(RemeshBadInput, PlyIndexOutOfRange) {
  write("bad.ply",
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
        "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n");
  expect_clear_error(remesh("source.obj", "bad.ply"), {"bad.ply", "out of range"});
}

TEST_F(RemeshBadInput, ObjNanOrInfiniteCoordinates) {
  std::string text = grid_obj(0.1);
  write("nan.obj", "v 0 nan 0\n" + text.substr(text.find('\n') + 1));
  expect_clear_error(remesh("source.obj", "nan.obj"), {"nan.obj", "NaN"});
  write("inf.obj", "v 0 0 inf\n" + text.substr(text.find('\n') + 1));
  expect_clear_error(remesh("inf.obj"), {"inf.obj", "NaN or infinite"});
  write("huge.obj", "v 0 0 1e999\n" + text.substr(text.find('\n') + 1));  // overflows to infinity
  expect_clear_error(remesh("huge.obj"), {"huge.obj", "NaN or infinite"});
}

TEST_F(RemeshBadInput, LandmarkFilesOfDifferentLengths) {
  write("four.txt", "0\n5\n30\n35\n");
  expect_clear_error(remesh("source.obj", "target.obj", "source.txt", "four.txt"),
                     {"differ in length", "5", "4"});
}

TEST_F(RemeshBadInput, LandmarkIndexOutOfRange) {
  write("big.txt", "0\n5\n30\n35\n36\n");  // the grid has vertices 0..35
  expect_clear_error(remesh("source.obj", "target.obj", "source.txt", "big.txt"),
                     {"target landmarks", "36", "out of range"});
  write("negative.txt", "0\n-5\n30\n35\n14\n");
  expect_clear_error(remesh("source.obj", "target.obj", "negative.txt"), {"negative.txt", "-5"});
  write("overflow.txt", "0\n5\n30\n35\n99999999999999999999\n");
  expect_clear_error(remesh("source.obj", "target.obj", "overflow.txt"), {"overflow.txt"});
}

TEST_F(RemeshBadInput, DuplicatedLandmarks) {
  write("dup.txt", "0\n5\n30\n5\n14\n");
  expect_clear_error(remesh("source.obj", "target.obj", "dup.txt"), {"source landmarks", "repeats vertex 5"});
}

TEST_F(RemeshBadInput, MalformedOrEmptyLandmarkFile) {
  write("words.txt", "0\n5\nthirty\n35\n14\n");
  expect_clear_error(remesh("source.obj", "target.obj", "words.txt"), {"words.txt:3", "thirty"});
  write("empty.txt", "# nothing but a comment\n");
  expect_clear_error(remesh("source.obj", "target.obj", "source.txt", "empty.txt"),
                     {"empty.txt", "no landmarks"});
}

TEST_F(RemeshBadInput, MeshWithNoFaces) {
  write("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  expect_clear_error(remesh("points.obj"), {"points.obj", "no faces"});
  write("points.ply",
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
        "end_header\n0 0 0\n1 0 0\n0 1 0\n");
  expect_clear_error(remesh("source.obj", "points.ply"), {"points.ply", "no faces"});
  write("empty.obj", "");
  expect_clear_error(remesh("empty.obj"), {"empty.obj"});
}

TEST_F(RemeshBadInput, NotAMesh) {
  write("mesh.stl", "solid x\nendsolid x\n");
  expect_clear_error(remesh("mesh.stl"), {"mesh.stl", "unknown mesh format"});
  write("garbage.ply", "ply\nthis is not a header\n");
  expect_clear_error(remesh("source.obj", "garbage.ply"), {"garbage.ply"});
}

TEST_F(RemeshBadInput, DegenerateTrianglesAndIsolatedVerticesDoNotCrash) {
  // Fault injection (issue 9): a target with a zero-area triangle (a repeated and a collinear one) and
  // a vertex no face uses. Either a result or a clear error is fine; a signal or a garbled exit is not.
  write("degenerate.obj", grid_obj(0.1, "v 100 100 100\nf 1 1 2\nf 1 2 3\n"));
  const CommandResult r = remesh("source.obj", "degenerate.obj");
  EXPECT_FALSE(r.signaled) << r.output;
  if (r.code == 0) {
    EXPECT_TRUE(std::ifstream(path("out.obj")).good());
  } else {
    expect_clear_error(r, {});
  }
}
