// Hand-made eye states of video frames: the committed labels file reads, and bad files are one-line
// errors naming the file and line.
#include "test_data.h"

#include <tracking/eye_state_labels.h>

#include <gtest/gtest.h>

#include <fstream>

using namespace toonface;

namespace {

std::string write_labels(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string path = dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}

std::string error_of(const std::string& path) {
  try {
    read_eye_state_labels(path);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(EyeStateLabels, ReadsClipAndFrames) {
  const std::string dir = test::scratch_dir("eye_labels_good");
  const EyeStateLabels l = read_eye_state_labels(write_labels(
      dir, "a.csv", "# a comment\nclip: video/a.webm\nframe,state\n3,open\n4,closed\r\n5,narrow\n\n"));
  EXPECT_EQ(l.clip, "video/a.webm");
  ASSERT_EQ(l.frames.size(), 3u);
  EXPECT_EQ(l.frames[0].frame, 3);
  EXPECT_EQ(l.frames[0].state, EyeState::open);
  EXPECT_EQ(l.frames[1].state, EyeState::closed);
  EXPECT_EQ(l.frames[2].state, EyeState::narrow);
  EXPECT_STREQ(eye_state_name(l.frames[2].state), "narrow");
}

TEST(EyeStateLabels, CommittedFranckLabelsRead) {
  const EyeStateLabels l = read_eye_state_labels(test::source_file("tracking/data/franck-eye-states.csv"));
  EXPECT_EQ(l.clip, "video/franck.webm");
  int closed = 0, narrow = 0, open = 0;
  for (const EyeStateLabel& f : l.frames) {
    closed += f.state == EyeState::closed;
    narrow += f.state == EyeState::narrow;
    open += f.state == EyeState::open;
    EXPECT_LT(f.frame, 4998);  // the clip's length
  }
  EXPECT_GT(closed, 150);
  EXPECT_GT(narrow, 30);
  EXPECT_GT(open, 30);
}

TEST(EyeStateLabels, BadFilesAreClearErrors) {
  const std::string dir = test::scratch_dir("eye_labels_bad");
  EXPECT_NE(error_of(dir + "/missing.csv").find("cannot read"), std::string::npos);
  struct Case {
    const char* text;
    const char* says;
  };
  const Case cases[] = {
      {"frame,state\n1,open\n", "line 1: expected 'clip: PATH'"},
      {"clip: v.webm\nframe;state\n", "line 2: expected the header"},
      {"clip: v.webm\nframe,state\n1 open\n", "line 3: expected 'FRAME,STATE'"},
      {"clip: v.webm\nframe,state\nx,open\n", "line 3: bad frame number"},
      {"clip: v.webm\nframe,state\n-1,open\n", "line 3: bad frame number"},
      {"clip: v.webm\nframe,state\n1,shut\n", "state 'shut'"},
      {"clip: v.webm\nframe,state\n2,open\n2,closed\n", "line 4: frames must increase"},
      {"# nothing\n", "no 'clip:' line"},
      {"clip: v.webm\n", "no 'frame,state' header"},
  };
  int n = 0;
  for (const Case& c : cases) {
    const std::string path = write_labels(dir, "bad" + std::to_string(n++) + ".csv", c.text);
    const std::string what = error_of(path);
    EXPECT_NE(what.find(c.says), std::string::npos) << c.text << " -> " << what;
    EXPECT_NE(what.find(path), std::string::npos) << what;
  }
}
