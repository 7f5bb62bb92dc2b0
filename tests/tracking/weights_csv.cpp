// Reading Live Link Face CSV takes: toonface's own output round-trips, the app's layout (other column
// order, eye rotations, capitalisation) is understood, and broken files are clear errors.
#include "test_data.h"

#include <avatar/arkit.h>
#include <tracking/weights_csv.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace toonface {
namespace {

std::string write_file(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string path = dir + "/" + name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

// The error for \p text, or "" when it reads.
std::string error_of(const std::string& dir, const std::string& text) {
  try {
    read_live_link_csv(write_file(dir, "bad.csv", text));
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(LiveLinkCsvReader, RoundTripsTheWriter) {
  const std::string dir = test::scratch_dir("csv_reader_round_trip");
  const std::string path = dir + "/take.csv";
  const int frames = 75;  // 2.5 s at 30 fps: the timecodes cross two seconds
  {
    LiveLinkCsvWriter writer(path, 30.0, /*eye_rotations=*/true);
    for (int f = 0; f < frames; ++f) {
      ArkitWeights w{};
      for (int k = 0; k < kArkitCount; ++k) w[static_cast<size_t>(k)] = ((f * 7 + k * 3) % 100) / 100.0;
      writer.write(f, w, 0.01 * f, -0.2, 0.05);
    }
  }
  const LiveLinkTake take = read_live_link_csv(path);
  ASSERT_EQ(take.weights.size(), static_cast<size_t>(frames));
  ASSERT_EQ(take.head.size(), take.weights.size());
  EXPECT_EQ(take.arkit_columns, kArkitCount);
  EXPECT_TRUE(take.has_head);
  EXPECT_EQ(take.fps, 30.0);
  EXPECT_EQ(take.timecodes[31], "00:00:01:01.000");
  for (int f = 0; f < frames; f += 13)
    for (int k = 0; k < kArkitCount; ++k)
      EXPECT_NEAR(take.weights[static_cast<size_t>(f)][static_cast<size_t>(k)],
                  ((f * 7 + k * 3) % 100) / 100.0, 1e-6);
  EXPECT_NEAR(take.head[40].x(), 0.40, 1e-6);
  EXPECT_NEAR(take.head[40].y(), -0.2, 1e-6);
  EXPECT_NEAR(take.head[40].z(), 0.05, 1e-6);
  std::filesystem::remove_all(dir);
}

TEST(LiveLinkCsvReader, ColumnsByNameInAnyOrderAndCase) {
  const std::string dir = test::scratch_dir("csv_reader_columns");
  // A subset, reordered, lower-case ARKit names, CRLF lines, a byte-order mark, an unknown column,
  // a value slightly out of range (clamped), no head columns, under one second (fps unknown).
  const std::string text =
      "\xEF\xBB\xBFTimecode,BlendShapeCount,jawOpen,Extra,EyeBlinkRight\r\n"
      "00:00:05:10.000,3,0.25,9,-0.0001\r\n"
      "00:00:05:11.000,3,1.00001,9,0.75\r\n\r\n";
  const LiveLinkTake take = read_live_link_csv(write_file(dir, "app.csv", text));
  ASSERT_EQ(take.weights.size(), 2u);
  EXPECT_EQ(take.arkit_columns, 2);
  EXPECT_FALSE(take.has_head);
  EXPECT_EQ(take.fps, 0.0);
  const auto jaw = static_cast<size_t>(arkit_index("jawOpen"));
  const auto blink = static_cast<size_t>(arkit_index("eyeBlinkRight"));
  EXPECT_EQ(take.weights[0][jaw], 0.25);
  EXPECT_EQ(take.weights[0][blink], 0.0);
  EXPECT_EQ(take.weights[1][jaw], 1.0);
  EXPECT_EQ(take.weights[1][blink], 0.75);
  EXPECT_EQ(take.weights[1][static_cast<size_t>(arkit_index("eyeBlinkLeft"))], 0.0);
  EXPECT_EQ(take.head[1], Eigen::Vector3d::Zero());
  std::filesystem::remove_all(dir);
}

TEST(LiveLinkCsvReader, BrokenFilesAreClearErrors) {
  const std::string dir = test::scratch_dir("csv_reader_errors");
  const std::string header = "Timecode,BlendShapeCount,JawOpen,HeadYaw\n";
  const struct {
    std::string text, expected;
  } cases[] = {
      {"", "empty file"},
      {"a,b,c\n1,2,3\n", "no Timecode column"},
      {"Timecode,BlendShapeCount,HeadYaw\n00:00:00:00.000,1,0\n", "no ARKit blendshape column"},
      {"Timecode,JawOpen,jawopen\n00:00:00:00.000,1,1\n", "appears twice"},
      {header, "no frames"},
      {header + "00:00:00:00.000,2,0.5\n", "line 2: 3 fields, the header has 4"},
      {header + "00:00:00:00.000,2,0.5,0\n00:00:00:01.000,2,abc,0\n",
       "line 3: 'JawOpen' is not a finite number"},
      {header + "00:00:00:00.000,2,nan,0\n", "not a finite number"},
      {header + "00:00:00:00.000,2,0.5,1e999\n", "'HeadYaw' is not a finite number"},
      {header + "00:00:00:00.000,2,,0\n", "not a finite number"},
  };
  for (const auto& c : cases) {
    const std::string error = error_of(dir, c.text);
    EXPECT_NE(error.find(c.expected), std::string::npos) << "input:\n" << c.text << "\nerror: " << error;
    if (!error.empty()) EXPECT_NE(error.find("bad.csv"), std::string::npos) << error;
  }
  try {
    read_live_link_csv(dir + "/missing.csv");
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("missing.csv"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace toonface
