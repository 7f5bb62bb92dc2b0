// The ASM start-ranker and stage options of train-asm, train-asm-ranker and eval-landmarks on bad
// input: a clear one-line error and a non-zero exit, never a crash.
#include "run_command.h"
#include "test_data.h"
#include "tracking/asm.h"

#include <fstream>

namespace {

using toonface::test::CommandResult;
using toonface::test::expect_error;

CommandResult run(const std::string& args) { return toonface::test::run_toonface(args); }

// A candidate CSV header as eval-landmarks --candidates writes it.
std::string candidate_header() {
  std::string h = "name,detected,scale,dx,dy,rotation,nme,quality,quality_raw_direct,quality_raw_mirrored";
  for (const char* side : {"direct", "mirrored"})
    for (const char* part : {"jaw", "brows", "nose", "eyes", "mouth"})
      h += std::string(",part_") + part + "_" + side;
  h += ",disagreement,last_step_direct,last_step_mirrored,prev_step_direct,prev_step_mirrored,"
       "shape_norm_direct,shape_norm_mirrored,clamped_direct,clamped_mirrored,log_scale,offset_x,offset_y,"
       "roll";
  for (int i = 0; i < toonface::kNumLandmarks; ++i) h += ",x" + std::to_string(i) + ",y" + std::to_string(i);
  return h;
}

// One candidate line for face `name` and start `start` ("1,0,0,0"), every signal 0.5, `bad` replacing the
// quality field.
std::string candidate_line(const std::string& name, const std::string& start, const std::string& quality) {
  std::string l = name + ",1," + start + ",0.05," + quality;
  for (int k = 0; k < 2 + 10 + 13; ++k) l += ",0.5";
  for (int i = 0; i < toonface::kNumLandmarks; ++i)
    l += "," + std::to_string(100 + i) + "," + std::to_string(i);
  return l;
}

}  // namespace

TEST(AsmRankerCommands, BadCandidateFilesAreClearErrors) {
  std::string dir = toonface::test::scratch_dir("ranker_cmd");
  const std::string model = toonface::default_asm_model_path();
  const std::string out = " --model " + model + " -o " + dir + "/out.tfasm";
  expect_error(run("train-asm-ranker " + dir + "/missing.csv" + out), "cannot read candidates");
  std::ofstream(dir + "/no_column.csv") << "name,scale,dx,dy,rotation\na,1,0,0,0\n";
  expect_error(run("train-asm-ranker " + dir + "/no_column.csv" + out), "has no column");
  {
    std::ofstream f(dir + "/bad_number.csv");
    f << candidate_header() << "\n" << candidate_line("a", "1,0,0,0", "zero") << "\n";
  }
  expect_error(run("train-asm-ranker " + dir + "/bad_number.csv" + out), "is not a number");
  {
    std::ofstream f(dir + "/short.csv");
    f << candidate_header() << "\n" << candidate_line("a", "1,0,0,0", "0.5").substr(0, 40) << "\n";
  }
  expect_error(run("train-asm-ranker " + dir + "/short.csv" + out), "fields, the header has");
  {
    // Complete for the box prior only: no face has the other default starts.
    std::ofstream f(dir + "/one_start.csv");
    f << candidate_header() << "\n" << candidate_line("a", "1,0,0,0", "0.5") << "\n";
  }
  expect_error(run("train-asm-ranker " + dir + "/one_start.csv" + out),
               "no face with a candidate for every start");
  expect_error(run("train-asm-ranker " + dir + "/one_start.csv" + out + " --starts 1:0:0"),
               "SCALE:DX:DY:ROTATION");
  expect_error(run("train-asm-ranker " + dir + "/one_start.csv --model " + dir + "/nomodel.tfasm -o " + dir +
                   "/o.tfasm --starts 1:0:0:0"),
               "not found");
}

TEST(AsmRankerCommands, StageAndFoldOptions) {
  std::string dir = toonface::test::scratch_dir("ranker_opts");
  expect_error(run("train-asm " + dir + " -o " + dir + "/m.tfasm --stages 16:8,banana"), "is not IOD:CELL");
  expect_error(run("train-asm " + dir + " -o " + dir + "/m.tfasm --stages 16:0"), "is not IOD:CELL");
  expect_error(run("train-asm " + dir + " -o " + dir + "/m.tfasm --stages 16:8,40:4 --photo-stages 2"),
               "tracking needs at least one stage");
  expect_error(run("train-asm " + dir + " -o " + dir + "/m.tfasm --validation-fold 9"),
               "is not a training index");
  expect_error(run("eval-landmarks " + dir + " --validation-fold 1 --report " + dir + "/r.json"),
               "--validation-fold needs --validation");
  // A folder with one annotated face (the image is never read: the option check comes first).
  std::ofstream(dir + "/a.jpg") << "x";
  {
    std::ofstream pts(dir + "/a.pts");
    pts << "version: 1\nn_points: 68\n{\n";
    for (int k = 0; k < 68; ++k) pts << 100 + (k % 10) * 5 << " " << 100 + (k / 10) * 5 << "\n";
    pts << "}\n";
  }
  expect_error(run("eval-landmarks " + dir + " --tracker dlib --no-ranker --report " + dir + "/r.json"),
               "--tracker asm only");
}
