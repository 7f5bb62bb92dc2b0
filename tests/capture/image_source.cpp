// ImageSource: single image, folder, glob, and the errors of each.
#include "capture/image_source.h"
#include "capture/recorded_source.h"
#include "open_error.h"

#include "test_data.h"

#include <opencv2/imgcodecs.hpp>

#include <gtest/gtest.h>

#include <fstream>

using namespace toonface;

namespace {

void write_image(const std::string& path, int value, cv::Size size = {32, 24}) {
  ASSERT_TRUE(cv::imwrite(path, cv::Mat(size, CV_8UC3, cv::Scalar(value, value, value))));
}

std::vector<int> read_values(FrameSource& source) {
  std::vector<int> values;
  while (auto frame = source.next()) values.push_back(static_cast<int>(frame->image.at<cv::Vec3b>(0, 0)[0]));
  return values;
}

std::string open_error(const std::string& pattern) {
  ImageSource source(pattern);
  return test::open_error(source);
}

}  // namespace

TEST(ImageSource, FolderInNaturalOrder) {
  std::string dir = test::scratch_dir("images_folder");
  write_image(dir + "/frame_10.png", 10);
  write_image(dir + "/frame_2.png", 2);
  write_image(dir + "/frame_1.png", 1);
  std::ofstream(dir + "/notes.txt") << "not an image";
  ImageSource source(dir, {.fps = 10.0});
  source.open();
  EXPECT_EQ(source.info().frame_count, 3);
  EXPECT_EQ(source.info().size, cv::Size(32, 24));
  EXPECT_EQ(read_values(source), (std::vector<int>{1, 2, 10}));
  EXPECT_EQ(source.end().reason, StreamEnd::finished);
}

TEST(ImageSource, TimestampsFollowTheGivenRate) {
  std::string dir = test::scratch_dir("images_rate");
  for (int i = 0; i < 4; ++i) write_image(dir + "/" + std::to_string(i) + ".png", i);
  ImageSource source(dir, {.fps = 20.0});
  source.open();
  for (int i = 0; i < 4; ++i) {
    auto frame = source.next();
    ASSERT_TRUE(frame);
    EXPECT_EQ(frame->index, i);
    EXPECT_DOUBLE_EQ(frame->timestamp_s, i / 20.0);
  }
  EXPECT_FALSE(source.next());
}

TEST(ImageSource, GlobPicksOnlyMatches) {
  std::string dir = test::scratch_dir("images_glob");
  write_image(dir + "/a_1.png", 1);
  write_image(dir + "/a_2.png", 2);
  write_image(dir + "/b_1.png", 99);
  ImageSource source(dir + "/a_*.png");
  source.open();
  EXPECT_EQ(read_values(source), (std::vector<int>{1, 2}));
}

TEST(ImageSource, SingleImageIsOneFrame) {
  std::string dir = test::scratch_dir("images_single");
  write_image(dir + "/one.jpg", 200);
  ImageSource source(dir + "/one.jpg");
  source.open();
  std::vector<int> values = read_values(source);
  ASSERT_EQ(values.size(), 1u);
  EXPECT_NEAR(values[0], 200, 3);
}

TEST(ImageSource, Errors) {
  std::string dir = test::scratch_dir("images_errors");
  EXPECT_NE(open_error(dir + "/missing.png").find("not found"), std::string::npos);
  EXPECT_NE(open_error(dir).find("no images"), std::string::npos);
  EXPECT_NE(open_error(dir + "/*.png").find("no files match"), std::string::npos);
  std::ofstream(dir + "/broken.png") << "garbage";
  EXPECT_NE(open_error(dir + "/broken.png").find("cannot read image"), std::string::npos);
  ImageSource bad_rate(dir, {.fps = 0.0});
  EXPECT_THROW(bad_rate.open(), std::invalid_argument);
}

TEST(ImageSource, MismatchedSizeOrBrokenImageMidSequenceThrowsNamingTheFile) {
  std::string dir = test::scratch_dir("images_mismatch");
  write_image(dir + "/1.png", 1);
  write_image(dir + "/2.png", 2, {16, 16});
  ImageSource source(dir);
  source.open();
  ASSERT_TRUE(source.next());
  try {
    source.next();
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("2.png is 16x16 but the sequence is 32x24"), std::string::npos)
        << e.what();
  }
}

TEST(ImageSource, NaturalOrder) {
  EXPECT_TRUE(natural_less("f2", "f10"));
  EXPECT_FALSE(natural_less("f10", "f2"));
  EXPECT_TRUE(natural_less("a", "b"));
  EXPECT_TRUE(natural_less("f002", "f10"));
  EXPECT_FALSE(natural_less("x", "x"));
  EXPECT_TRUE(natural_less("x", "x1"));
}

TEST(RecordedSource, PicksImagesOrVideoByPath) {
  std::string dir = test::scratch_dir("recorded_source");
  write_image(dir + "/1.png", 7);
  EXPECT_NE(dynamic_cast<ImageSource*>(make_recorded_source(dir).get()), nullptr);
  EXPECT_NE(dynamic_cast<ImageSource*>(make_recorded_source(dir + "/*.png").get()), nullptr);
  EXPECT_NE(dynamic_cast<ImageSource*>(make_recorded_source(dir + "/1.PNG").get()), nullptr);
  EXPECT_NE(dynamic_cast<VideoFileSource*>(make_recorded_source(dir + "/clip.webm").get()), nullptr);
  auto source = make_recorded_source(dir, Pacing::as_fast_as_possible, 12.0);
  source->open();
  EXPECT_EQ(source->info().fps, 12.0);
  EXPECT_EQ(source->info().frame_count, 1);
}
