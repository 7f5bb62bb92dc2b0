// `toonface replay --face` on two people in view, end to end: ffmpeg puts two real clips side by side
// (cap12, the larger face, on the left; headtrackr-capture4 at its own smaller size on the right, with
// room after it so that its face is the one nearest the image centre), and the report tells which face
// the tracker followed: all tracked face centres on one half, no face switch.
#include "run_command.h"
#include "test_data.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <string>

namespace {

using toonface::test::CommandResult;
using toonface::test::run_shell;

constexpr int kFrames = 100;
constexpr double kLeftWidth = 400;  // cap12's width: the left face is left of this, the right one after

/// kLeftWidth in the pixels of the frames the report's positions are in (the clip shrunk to --input-size).
double left_width(const nlohmann::json& report) {
  return kLeftWidth * report["input_size"][0].get<double>() / report["native_size"][0].get<double>();
}

/// A two-face clip of kFrames frames in \p dir; when \p cover_to > \p cover_from, the left clip is
/// covered with grey over frames [cover_from, cover_to) (its face leaves the view and comes back).
/// Empty when ffmpeg fails (the failure is reported).
std::string two_face_clip(const std::string& dir, const std::string& name, int cover_from = 0,
                          int cover_to = 0) {
  const std::string left = toonface::test::data_file("video/cap12_edit.webm"),
                    right = toonface::test::data_file("video/headtrackr-capture4.mp4");
  std::string cover;
  if (cover_to > cover_from)
    cover = ",drawbox=x=0:y=0:w=iw:h=ih:color=gray:t=fill:enable='between(n," + std::to_string(cover_from) +
            "," + std::to_string(cover_to - 1) + ")'";
  const std::string out = dir + "/" + name + ".mp4";
  const std::string cmd =
      "ffmpeg -v error -y -i " + left + " -i " + right +
      " -filter_complex \"[0:v]fps=25,setpts=PTS-STARTPTS" + cover +
      "[a];[1:v]fps=25,setpts=PTS-STARTPTS,pad=560:300:0:30:black[b];[a][b]hstack=inputs=2\" -frames:v " +
      std::to_string(kFrames) + " -c:v libx264 -crf 18 -pix_fmt yuv420p " + out;
  const CommandResult r = run_shell(cmd);
  EXPECT_EQ(r.code, 0) << cmd << "\n" << r.output;
  return r.code == 0 ? out : std::string();
}

// Shrunk to fit 640x480 (640x200): the right face is about 70 px there, found because the detector then
// doubles the frame (PuppeteerOptions::detector_upsample).
nlohmann::json replay(const std::string& clip, const std::string& face_flag, const std::string& report) {
  const CommandResult r =
      run_shell("EGL_PLATFORM=surfaceless " + std::string(TOONFACE_BIN) + " replay " + clip +
                " --headless --avatar cartoon " + face_flag + " --report " + report);
  EXPECT_EQ(r.code, 0) << r.output;
  if (r.code != 0) return {};
  return nlohmann::json::parse(std::ifstream(report));
}

class TwoFaces : public ::testing::Test {
 protected:
  void SetUp() override {
    TOONFACE_REQUIRE_DATA("video/cap12_edit.webm");
    TOONFACE_REQUIRE_DATA("video/headtrackr-capture4.mp4");
    dir_ = toonface::test::scratch_dir("two_faces");
  }
  void TearDown() override {
    if (!dir_.empty()) std::filesystem::remove_all(dir_);
  }
  std::string dir_;
};

}  // namespace

TEST_F(TwoFaces, EachRuleKeepsItsFaceThroughTheClip) {
  const std::string clip = two_face_clip(dir_, "both");
  ASSERT_FALSE(clip.empty());
  // Default (largest): cap12's face, on the left.
  const nlohmann::json largest = replay(clip, "", dir_ + "/largest.json");
  ASSERT_FALSE(largest.empty());
  EXPECT_EQ(largest["face_choice"], "largest");
  EXPECT_EQ(largest["frames"], kFrames);
  EXPECT_GE(largest["frames_tracked"].get<int>(), 0.9 * kFrames);
  EXPECT_EQ(largest["faces"]["max_faces"], 2) << "the detector must see both faces";
  EXPECT_EQ(largest["face_switches"], 0);
  EXPECT_GT(largest["faces"]["center_x_min"].get<double>(), 0.0);
  EXPECT_LT(largest["faces"]["center_x_max"].get<double>(), left_width(largest)) << largest.dump(1);
  EXPECT_LT(largest["face_center_x_mean"].get<double>(), left_width(largest));

  // center: capture4's face, on the right, nearer the image centre.
  const nlohmann::json center = replay(clip, "--face center", dir_ + "/center.json");
  ASSERT_FALSE(center.empty());
  EXPECT_EQ(center["face_choice"], "center");
  EXPECT_GE(center["frames_tracked"].get<int>(), 0.9 * kFrames);
  EXPECT_EQ(center["face_switches"], 0);
  EXPECT_GT(center["faces"]["center_x_min"].get<double>(), left_width(center)) << center.dump(1);
  EXPECT_GT(center["face_center_x_mean"].get<double>(), left_width(center));
}

// The tracked (left) face leaves the view for 10 frames while the other stays: the tracker waits for it
// and takes it back when it returns. Gone for 50 frames (longer than the 25-frame wait), the tracker
// takes the other face, and counts the switch.
TEST_F(TwoFaces, TrackedFaceLeavesAndComesBack) {
  const std::string brief = two_face_clip(dir_, "brief", 30, 40);
  ASSERT_FALSE(brief.empty());
  const nlohmann::json r = replay(brief, "--face largest", dir_ + "/brief.json");
  ASSERT_FALSE(r.empty());
  EXPECT_LE(r["frames_tracked"].get<int>(), kFrames - 8) << "the covered face must be lost";
  EXPECT_GE(r["frames_tracked"].get<int>(), kFrames - 15) << r.dump(1);
  EXPECT_GE(r["faces"]["waited"].get<int>(), 5) << "the other face was seen while waiting";
  EXPECT_GE(r["faces"]["kept_face"].get<int>(), 1) << "re-detected its face when it came back";
  EXPECT_EQ(r["face_switches"], 0);
  EXPECT_LT(r["faces"]["center_x_max"].get<double>(), left_width(r)) << r.dump(1);

  const std::string gone = two_face_clip(dir_, "gone", 30, 80);
  ASSERT_FALSE(gone.empty());
  const nlohmann::json g = replay(gone, "--face largest", dir_ + "/gone.json");
  ASSERT_FALSE(g.empty());
  EXPECT_EQ(g["face_switches"], 1) << g.dump(1);
  EXPECT_GT(g["faces"]["center_x_max"].get<double>(), left_width(g)) << "the other face was taken";
  EXPECT_LT(g["faces"]["center_x_min"].get<double>(), left_width(g));
}

TEST(TwoFacesFlags, UnknownFaceRuleIsAClearError) {
  const CommandResult r = run_shell(std::string(TOONFACE_BIN) + " replay /nonexistent.mp4 --face biggest");
  EXPECT_NE(r.code, 0);
  EXPECT_FALSE(r.signaled) << r.output;
  EXPECT_NE(r.output.find("--face"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("biggest"), std::string::npos) << r.output;
}
