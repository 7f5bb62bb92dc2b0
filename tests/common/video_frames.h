#pragma once
// Reading back the videos a command wrote (the tests check frame counts and pixels).
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include <string>
#include <vector>

namespace toonface::test {

/// Every frame of the video at \p path, decoded (empty if it cannot be opened).
inline std::vector<cv::Mat> read_video_frames(const std::string& path) {
  cv::VideoCapture video(path);
  std::vector<cv::Mat> frames;
  for (cv::Mat f; video.read(f) && !f.empty();) frames.push_back(f.clone());
  return frames;
}

/// How many frames of the video at \p path decode.
inline int count_video_frames(const std::string& path) {
  cv::VideoCapture video(path);
  int n = 0;
  for (cv::Mat f; video.read(f) && !f.empty();) ++n;
  return n;
}

}  // namespace toonface::test
