// The tracking commands (train-asm, eval-landmarks, eval-video, the eye commands) on bad input: a clear
// one-line error and a non-zero exit, never a crash; and eval-eyes-video on one labelled blink.
#include "run_command.h"
#include "test_data.h"

#include <nlohmann/json.hpp>

#include <fstream>

namespace {

using toonface::test::CommandResult;
using toonface::test::expect_error;

CommandResult run(const std::string& args) { return toonface::test::run_toonface(args); }

// A folder with one face: a valid 68-point .pts and an image.
std::string face_folder(const std::string& name, const std::string& image_bytes, int points) {
  std::string dir = toonface::test::scratch_dir(name);
  std::ofstream(dir + "/a.jpg", std::ios::binary) << image_bytes;
  std::ofstream pts(dir + "/a.pts");
  pts << "version: 1\nn_points: " << points << "\n{\n";
  for (int k = 0; k < points; ++k) pts << 100 + (k % 10) * 5 << " " << 100 + (k / 10) * 5 << "\n";
  pts << "}\n";
  return dir;
}

}  // namespace

TEST(TrackingCommands, UnreadableImage) {
  std::string dir = face_folder("unreadable", "this is not a jpeg", 68);
  expect_error(run("eval-landmarks " + dir + " --tracker asm --report " + dir + "/r.json"),
               "cannot read image");
}

TEST(TrackingCommands, PtsWithWrongPointCount) {
  std::string dir = face_folder("wrongcount", "x", 5);
  expect_error(run("eval-landmarks " + dir + " --tracker asm --report " + dir + "/r.json"), "expected 68");
}

TEST(TrackingCommands, MissingAndCorruptModel) {
  std::string dir = toonface::test::scratch_dir("badmodel");
  std::ofstream(dir + "/corrupt.tfasm") << "TFASM68 garbage";
  std::string folder = face_folder("badmodel_faces", "x", 68);
  expect_error(
      run("eval-landmarks " + folder + " --model " + dir + "/missing.tfasm --report " + dir + "/r.json"),
      "not found");
  expect_error(
      run("eval-landmarks " + folder + " --model " + dir + "/corrupt.tfasm --report " + dir + "/r.json"),
      "ASM model");
}

TEST(TrackingCommands, VideoThatCannotBeOpened) {
  std::string dir = toonface::test::scratch_dir("badvideo");
  std::ofstream(dir + "/fake.mp4") << "not a video";
  expect_error(run("eval-video " + dir + "/missing.mp4 --tracker asm --report " + dir + "/r.json"),
               "cannot open video");
  expect_error(run("eval-video " + dir + "/fake.mp4 --tracker asm --report " + dir + "/r.json"), "video");
}

TEST(TrackingCommands, TrainOnMissingFolder) {
  std::string dir = toonface::test::scratch_dir("badtrain");
  expect_error(run("train-asm /nonexistent/faces -o " + dir + "/m.tfasm"), "does not exist");
}

TEST(TrackingCommands, WeightsVideoThatCannotBeOpened) {
  std::string dir = toonface::test::scratch_dir("badweightsvideo");
  std::ofstream(dir + "/fake.webm") << "not a video";
  expect_error(run("eval-weights-video " + dir + "/missing.webm --rig builtin --report " + dir + "/r.json"),
               "cannot open video");
  expect_error(run("eval-weights-video " + dir + "/fake.webm --rig builtin --report " + dir + "/r.json"),
               "video");
}

TEST(TrackingCommands, YaleWithoutTheYaleFolder) {
  std::string dir = toonface::test::scratch_dir("noyale");
  expect_error(run("eval-weights-yale --data " + dir + " --rig builtin --report " + dir + "/r.json"), "Yale");
}

TEST(TrackingCommands, ValidationSplitAndStartOptions) {
  std::string dir = face_folder("validation_opts", "x", 68);
  expect_error(run("eval-landmarks " + dir + " --validation --holdout-every 5 --report " + dir + "/r.json"),
               "even --holdout-every");
  expect_error(run("eval-landmarks " + dir + " --tracker dlib --candidates " + dir + "/c.csv --report " +
                   dir + "/r.json"),
               "--tracker asm only");
  auto both = run("eval-landmarks " + dir + " --holdout --validation --report " + dir + "/r.json");
  EXPECT_NE(both.code, 0) << both.output;
  EXPECT_NE(both.output.find("excludes"), std::string::npos) << both.output;
}

TEST(TrackingCommands, EyeModelCommandsOnBadInput) {
  const std::string dir = toonface::test::scratch_dir("eyes_bad");
  expect_error(run("train-eyes " + dir + "/no_such_folder -o " + dir + "/m.tfeye"), "no_such_folder");
  expect_error(run("train-eyes " + dir), "needs -o MODEL or --cv-folds");
  expect_error(run("train-eyes " + dir + " --cv-folds 3"), "--cv-folds needs --report");
  std::ofstream(dir + "/bad.tfeye") << "not a model";
  const std::string faces = face_folder("eyes_faces", "x", 68);
  expect_error(run("eval-eyes " + faces + " --model " + dir + "/bad.tfeye --tracker truth --report " + dir +
                   "/r.json"),
               "not a toonface eye model");
  expect_error(run("eval-weights-yale --report " + dir + "/y.json --eye-model " + dir + "/bad.tfeye"),
               "eye model");
  // Video eye labels: a missing file, a bad file, a clip that is not there.
  expect_error(run("eval-eyes-video " + dir + "/none.csv --report " + dir + "/v.json"), "none.csv");
  std::ofstream(dir + "/bad.csv") << "clip: video/x.webm\nframe,state\n4,blinking\n";
  expect_error(run("eval-eyes-video " + dir + "/bad.csv --report " + dir + "/v.json"), "state 'blinking'");
  std::ofstream(dir + "/gone.csv") << "clip: video/no_such_clip.webm\nframe,state\n4,closed\n";
  expect_error(run("eval-eyes-video " + dir + "/gone.csv --data " + dir + " --report " + dir + "/v.json"),
               "cannot open video");
  expect_error(run("train-eyes " + faces + " -o " + dir + "/m.tfeye --video-labels " + dir + "/bad.csv"),
               "state 'blinking'");
  expect_error(run("train-eyes " + faces + " -o " + dir + "/m.tfeye --target upper-lid --video-labels " +
                   dir + "/gone.csv"),
               "add --video-test-only");
  const CommandResult bad_target = run("train-eyes " + faces + " -o " + dir + "/m.tfeye --target sideways");
  EXPECT_NE(bad_target.code, 0);
  EXPECT_NE(bad_target.output.find("--target"), std::string::npos) << bad_target.output;
}

TEST(TrackingCommands, EvalEyesVideoOnLabelledFrames) {
  TOONFACE_REQUIRE_DATA("video/franck.webm");
  const std::string dir = toonface::test::scratch_dir("eyes_video");
  // One blink of franck.webm (frames 612-616, as tracking/data/franck-eye-states.csv has it).
  std::ofstream(dir + "/blink.csv")
      << "clip: video/franck.webm\nframe,state\n612,open\n613,open\n614,closed\n"
         "615,closed\n616,narrow\n";
  const CommandResult r = run("eval-eyes-video " + dir + "/blink.csv --report " + dir + "/r.json");
  ASSERT_EQ(r.code, 0) << r.output;
  std::ifstream in(dir + "/r.json");
  const nlohmann::json report = nlohmann::json::parse(in);
  EXPECT_EQ(report["closed_eyes"].get<int>(), 4);
  EXPECT_EQ(report["narrow_eyes"].get<int>(), 2);
  EXPECT_GE(report["open_eyes"].get<int>(), 4 + 2 * 10);  // labelled and unlabelled open frames before 600
  // The committed eye model sees this blink: its closed eyes more closed than every open one.
  EXPECT_EQ(report["model"]["closed_vs_open_auc"].get<double>(), 1.0);
  EXPECT_GT(report["model"]["mean_closure_closed"].get<double>(), 0.6);
  EXPECT_LT(report["model"]["mean_closure_open"].get<double>(), 0.3);
  for (const char* key : {"templates", "mean_model_templates", "max_model_templates", "asm_lid_points"})
    EXPECT_TRUE(report.contains(key)) << key;
}

TEST(TrackingCommands, WeightsVideoCountsWinkFrames) {
  // The report counts frames whose blinks differ by >= 0.3 and runs of 3 or more of them, and records
  // the blink options it ran with.
  TOONFACE_REQUIRE_DATA("video/cap13_edit2.webm");
  const std::string dir = toonface::test::scratch_dir("weightsvideo_winks");
  const CommandResult r = run("eval-weights-video " + toonface::test::data_file("video/cap13_edit2.webm") +
                              " --max-frames 150 --blink-open-fraction 0.8 --report " + dir + "/r.json");
  ASSERT_EQ(r.code, 0) << r.output;
  const nlohmann::json report = nlohmann::json::parse(std::ifstream(dir + "/r.json"));
  EXPECT_EQ(report["blink"]["open_fraction"].get<double>(), 0.8);
  EXPECT_EQ(report["blink"]["closed_fraction"].get<double>(), 0.15);
  const long measured = report["frames_measured"].get<long>();
  EXPECT_GT(measured, 100);
  for (const char* kind : {"", "_raw"}) {
    const long frames = report[std::string("wink_frames") + kind].get<long>();
    const long runs = report[std::string("wink_runs") + kind].get<long>();
    EXPECT_GE(frames, 0);
    EXPECT_LE(frames, measured);
    EXPECT_LE(3 * runs, frames) << "a run has at least 3 frames";
  }
}
