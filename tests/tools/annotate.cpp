// `toonface annotate --anchors`: the committed anchor files reproduce the committed annotations
// exactly (the annotation is made by one command), and bad anchor files get a clear one-line error.
#include "run_command.h"
#include "test_data.h"

#include <sys/wait.h>
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace {

using toonface::test::CommandResult;

CommandResult run(const std::string& args) {
  return toonface::test::run_shell(std::string(TOONFACE_BIN) + " " + args);
}

/// The non-comment lines of a landmark file.
std::string indices_of(const std::string& path) {
  std::ifstream in(path);
  std::string line, out;
  while (std::getline(in, line))
    if (!line.empty() && line[0] != '#') out += line + "\n";
  return out;
}

TEST(Annotate, AnchorFilesReproduceTheCommittedAnnotations) {
  TOONFACE_REQUIRE_DATA("meshes/jeeliz/turtle/base.obj");
  const std::string dir = toonface::test::scratch_dir("annotate_reproduce");
  for (const char* head : {"faceCustom11_v0", "kangaroo", "lama", "lapin", "turtle"}) {
    const std::string name = std::string("jeeliz-") + head + ".txt";
    const CommandResult r =
        run("annotate " + toonface::test::data_file(std::string("meshes/jeeliz/") + head) + " --anchors " +
            toonface::test::source_file("avatar/annotations/anchors/" + name) + " -o " + dir + "/" + name);
    ASSERT_EQ(r.code, 0) << r.output;
    const std::string made = indices_of(dir + "/" + name);
    EXPECT_EQ(std::count(made.begin(), made.end(), '\n'), 68) << head;
    EXPECT_EQ(made, indices_of(toonface::test::source_file("avatar/annotations/" + name))) << head;
  }
}

class AnnotateBadAnchors : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = toonface::test::scratch_dir("annotate_bad");
    // A small square of 2 x 2 quads, facing +z.
    std::ofstream obj(dir_ + "/square.obj");
    for (int y = 0; y < 3; ++y)
      for (int x = 0; x < 3; ++x) obj << "v " << x << " " << y << " 0\n";
    obj << "f 1 2 5 4\nf 2 3 6 5\nf 4 5 8 7\nf 5 6 9 8\n";
  }
  CommandResult annotate_with(const std::string& anchors) {
    std::ofstream(dir_ + "/anchors.txt") << anchors;
    return run("annotate " + dir_ + "/square.obj --anchors " + dir_ + "/anchors.txt --size 128 -o " + dir_ +
               "/out.txt");
  }
  std::string dir_;
};

TEST_F(AnnotateBadAnchors, MissingFile) {
  const CommandResult r = run("annotate " + dir_ + "/square.obj --size 128 --anchors " + dir_ +
                              "/none.txt -o " + dir_ + "/out.txt");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("toonface: error: cannot read anchor file"), std::string::npos) << r.output;
}

TEST_F(AnnotateBadAnchors, IndexOutOfRange) {
  const CommandResult r = annotate_with("size 640\n0 10 10\n8 20 30\n70 40 10\n");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("landmark index 70 is not in 0..67"), std::string::npos) << r.output;
}

TEST_F(AnnotateBadAnchors, DuplicateIndex) {
  const CommandResult r = annotate_with("size 640\n0 10 10\n8 20 30\n8 40 10\n");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("landmark 8 is given twice"), std::string::npos) << r.output;
}

TEST_F(AnnotateBadAnchors, TooFewOrCollinear) {
  CommandResult r = annotate_with("size 640\n0 10 10\n8 20 30\n");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("at least 3"), std::string::npos) << r.output;
  // A template with all points on one line: no warp can be fitted.
  std::ofstream line(dir_ + "/line.txt");
  for (int k = 0; k < 68; ++k) line << k << " " << k << "\n";
  line.close();
  std::ofstream(dir_ + "/anchors.txt") << "size 640\n0 10 10\n8 20 30\n16 40 10\n";
  r = run("annotate " + dir_ + "/square.obj --anchors " + dir_ + "/anchors.txt --template " + dir_ +
          "/line.txt --size 128 -o " + dir_ + "/out.txt");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("degenerate"), std::string::npos) << r.output;
}

TEST_F(AnnotateBadAnchors, NoSizeOrGarbage) {
  CommandResult r = annotate_with("0 10 10\n8 20 30\n16 40 10\n");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("no `size N` line"), std::string::npos) << r.output;
  r = annotate_with("size 640\n0 10 ten\n");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("line 2"), std::string::npos) << r.output;
}

}  // namespace
