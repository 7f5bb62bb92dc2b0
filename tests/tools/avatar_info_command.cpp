// `toonface avatar-info`: the summary and report of a user's avatar (a seed VRM of the fuzz corpus, and
// Ready Player Me's glb where ../shared is there), and one-line errors for files that are not avatars.
#include "run_command.h"
#include "test_data.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <fstream>

using toonface::test::run_toonface;
namespace fs = std::filesystem;

TEST(AvatarInfoCommand, VrmSeedReportsBonesExpressionsAndTheDrive) {
  const std::string vrm = toonface::test::source_file("tests/fuzz/corpus/glb/vrm1_skinned.vrm");
  const std::string report = (fs::temp_directory_path() / "avatar_info_vrm1.json").string();
  const auto r = run_toonface("avatar-info " + vrm + " --report " + report);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("VRM 1.0"), std::string::npos) << r.output;
  std::ifstream in(report);
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["bones"]["head"], "Head");
  EXPECT_EQ(j["bones"]["source"], "VRMC_vrm");
  EXPECT_EQ(j["drive"]["mode"], "vrm");
  EXPECT_EQ(j["drive"]["vrm_presets"], nlohmann::json({"aa", "happy"}));
  EXPECT_EQ(j["meshes"][0]["skinned"], true);
}

TEST(AvatarInfoCommand, DriveMapOverridesShowInTheSummaryAndTheReport) {
  const std::string vrm = toonface::test::source_file("tests/fuzz/corpus/glb/vrm1_skinned.vrm");
  const fs::path dir = fs::temp_directory_path() / "avatar_info_drive_map";
  fs::create_directories(dir);
  // The seed's custom expression smirk by a smile, its preset aa held still.
  std::ofstream(dir / "map.json") << R"({"vrm:smirk": {"mouthSmileLeft": 0.5}, "vrm:aa": null})";
  const std::string report = (dir / "report.json").string();
  const auto r = run_toonface("avatar-info " + vrm + " --drive-map " + (dir / "map.json").string() +
                              " --report " + report);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("2 overrides"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("vrm:smirk = 0.5 mouthSmileLeft (vrm:smirk)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("vrm:aa = undriven"), std::string::npos) << r.output;
  std::ifstream in(report);
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["drive"]["vrm_presets"], nlohmann::json({"happy"}));
  EXPECT_EQ(j["drive"]["arkit"]["mouthSmileLeft"], nlohmann::json({"vrm:smirk"}));
  EXPECT_EQ(j["drive"]["map"]["vrm:smirk"]["mouthSmileLeft"], 0.5);

  std::ofstream(dir / "bad.json") << R"({"vrm:smirk": "mouthSmile"})";
  const auto bad = run_toonface("avatar-info " + vrm + " --drive-map " + (dir / "bad.json").string());
  EXPECT_EQ(bad.code, 1) << bad.output;
  EXPECT_NE(bad.output.find((dir / "bad.json").string() + ": drive map key 'vrm:smirk': 'mouthSmile' is not"),
            std::string::npos)
      << bad.output;
  EXPECT_EQ(std::count(bad.output.begin(), bad.output.end(), '\n'), 1) << bad.output;
}

TEST(AvatarInfoCommand, ReadyPlayerMeIsPerfectSync) {
  TOONFACE_REQUIRE_DATA("avatars/rpm-brunette-t.glb");
  const auto r = run_toonface("avatar-info " + toonface::test::data_file("avatars/rpm-brunette-t.glb"));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("drive: arkit (52 of the 52 ARKit shapes)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("Wolf3D_Head"), std::string::npos) << r.output;
}

TEST(AvatarInfoCommand, FilesThatAreNotAvatarsGiveOneLineErrors) {
  const fs::path dir = fs::temp_directory_path() / "avatar_info_bad";
  fs::create_directories(dir);
  std::ofstream(dir / "text.glb") << "not a glTF file";
  std::ofstream(dir / "magic.glb") << "glTF\x02";
  for (const std::string& f :
       {(dir / "text.glb").string(), (dir / "magic.glb").string(), (dir / "none.vrm").string()}) {
    const auto r = run_toonface("avatar-info " + f);
    EXPECT_EQ(r.code, 1) << f << ": " << r.output;
    EXPECT_FALSE(r.signaled);
    EXPECT_NE(r.output.find("error: "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(f), std::string::npos) << "the error names the file: " << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  }
}

TEST(AvatarInfoCommand, PreviewShowsTheJawOpenAndTheHeadTurned) {
  TOONFACE_REQUIRE_DATA("avatars/rpm-brunette-t.glb");
  const std::string png = (fs::temp_directory_path() / "avatar_info_preview.png").string();
  const auto r = run_toonface("avatar-info " + toonface::test::data_file("avatars/rpm-brunette-t.glb") +
                              " --preview " + png);
  ASSERT_EQ(r.code, 0) << r.output;
  const cv::Mat image = cv::imread(png);
  ASSERT_FALSE(image.empty());
  ASSERT_EQ(image.rows, 300);
  ASSERT_EQ(image.cols, 3 * 240 + 2 * 4);  // three faces, 4 px apart
  const auto panel = [&](int k) { return image(cv::Rect(k * 244, 0, 240, 300)); };
  // Mean absolute change against the rest pose in a region (x, y, w, h of the 240 x 300 panel).
  const auto change = [&](int k, cv::Rect region) {
    cv::Mat d;
    cv::absdiff(panel(k)(region), panel(0)(region), d);
    return cv::mean(d)[0] + cv::mean(d)[1] + cv::mean(d)[2];
  };
  const cv::Rect mouth(90, 130, 60, 50), top(60, 0, 120, 40);
  EXPECT_GT(change(1, mouth), 20.0);                       // the open jaw
  EXPECT_LT(change(1, top), 2.0);                          // the top of the hair stays
  EXPECT_GT(change(2, cv::Rect(40, 40, 160, 160)), 10.0);  // the turned head
  // The avatar is drawn: the panel is not the white background.
  EXPECT_LT(cv::mean(panel(0))[0], 200.0);
}

TEST(AvatarInfoCommand, PreviewFollowsTheDriveMap) {
  TOONFACE_REQUIRE_DATA("avatars/rpm-brunette-t.glb");
  const fs::path dir = fs::temp_directory_path() / "avatar_info_preview_map";
  fs::create_directories(dir);
  std::ofstream(dir / "still_jaw.json") << R"({"jawOpen": null})";
  const std::string png = (dir / "preview.png").string();
  const auto r = run_toonface("avatar-info " + toonface::test::data_file("avatars/rpm-brunette-t.glb") +
                              " --drive-map " + (dir / "still_jaw.json").string() + " --preview " + png);
  ASSERT_EQ(r.code, 0) << r.output;
  const cv::Mat image = cv::imread(png);
  ASSERT_EQ(image.cols, 3 * 240 + 2 * 4);
  // The second face opens the jaw (a change of more than 20 without the map): held still, the mouth stays.
  const cv::Rect mouth(90, 130, 60, 50);
  cv::Mat d;
  cv::absdiff(image(cv::Rect(244, 0, 240, 300))(mouth), image(cv::Rect(0, 0, 240, 300))(mouth), d);
  EXPECT_LT(cv::mean(d)[0] + cv::mean(d)[1] + cv::mean(d)[2], 2.0);
}

TEST(AvatarInfoCommand, ReplayPlaysAGltfAvatarOneFramePerInputFrame) {
  // A VRM with a skin and two VRM expressions, puppeteered by a recorded clip into an mp4.
  const std::string vrm = toonface::test::source_file("tests/fuzz/corpus/glb/vrm1_skinned.vrm");
  const std::string clip = toonface::test::source_file("recordings/synthetic_human.mp4");
  const std::string out = (fs::temp_directory_path() / "replay_vrm_seed.mp4").string();
  const std::string report = (fs::temp_directory_path() / "replay_vrm_seed.json").string();
  const auto r = run_toonface("replay " + clip + " --headless --avatar " + vrm + " --framing full --record " +
                                  out + " --report " + report,
                              "EGL_PLATFORM=surfaceless");
  ASSERT_EQ(r.code, 0) << r.output;
  std::ifstream in(report);
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["avatar"], "vrm1_skinned.vrm");
  EXPECT_GT(j["frames"].get<int>(), 0);
  EXPECT_EQ(j["frames_recorded"], j["frames"]);
  const auto probe = toonface::test::run_shell(
      "ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames -of csv=p=0 " +
      out);
  ASSERT_EQ(probe.code, 0) << probe.output;
  EXPECT_EQ(std::stoi(probe.output), j["frames"].get<int>());
}

TEST(AvatarInfoCommand, BadFramingAndBackgroundAreOneLineErrors) {
  const std::string vrm = toonface::test::source_file("tests/fuzz/corpus/glb/vrm1_skinned.vrm");
  const std::string clip = toonface::test::source_file("recordings/synthetic_human.mp4");
  for (const char* bad : {"--framing waist", "--background 0,300,0", "--background green"}) {
    const auto r = run_toonface("replay " + clip + " --headless --avatar " + vrm + " " + bad,
                                "EGL_PLATFORM=surfaceless");
    EXPECT_NE(r.code, 0) << bad;
    EXPECT_NE(r.output.find(std::string(bad).substr(2, 6)), std::string::npos) << r.output;
  }
}

TEST(AvatarInfoCommand, AnAvatarWithoutShapesAndABrokenTexturePlaysWithTwoWarnings) {
  // One textured triangle, no morph targets, and an image that is not one.
  const fs::path dir = fs::temp_directory_path() / "replay_plain_gltf";
  fs::create_directories(dir);
  const std::string gltf = (dir / "plain.gltf").string();
  std::ofstream(gltf) << R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
    "nodes": [{"name": "Head", "mesh": 0}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "material": 0}]}],
    "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
    "textures": [{"source": 0}],
    "images": [{"uri": "data:image/png;base64,bm90IGFuIGltYWdl"}],
    "buffers": [{"byteLength": 60, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAAAAAAAAAAAAIA/AAAAAAAAAAAAAIA/"}],
    "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 24}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
                  {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"}]})";
  const std::string clip = toonface::test::source_file("recordings/synthetic_human.mp4");
  const auto r = run_toonface("replay " + clip + " --headless --avatar " + gltf, "EGL_PLATFORM=surfaceless");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("drawn without it"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("only its head will move"), std::string::npos) << r.output;
}
