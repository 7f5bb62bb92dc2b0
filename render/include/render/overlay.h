#pragma once
/// \file overlay.h
/// \brief 2D things drawn over rendered frames with OpenCV: tracked landmarks, a camera inset,
/// text lines (FPS, latency, avatar name), and the side-by-side layout the recorder writes.

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace toonface {

/// \brief Draws \p landmarks (image pixels) scaled by \p scale and shifted by \p offset into \p image.
/// 68 points are drawn as the iBUG contours (jaw, brows, nose, eyes, lips); any other count as dots.
void draw_landmarks(cv::Mat& image, const std::vector<cv::Point2f>& landmarks, double scale = 1.0,
                    cv::Point2f offset = {0, 0});

/// \brief Draws \p camera (BGR) with its \p landmarks, shrunk to \p fraction of the image width, into
/// the bottom-right corner of \p image with a thin frame. Nothing happens when \p camera is empty.
/// \throw std::invalid_argument if \p camera is not CV_8UC3 or \p fraction is not in (0, 1].
void draw_camera_inset(cv::Mat& image, const cv::Mat& camera, const std::vector<cv::Point2f>& landmarks,
                       double fraction = 0.3);

/// \brief Draws \p lines at the top left on a translucent dark band, legible on any background.
void draw_text_lines(cv::Mat& image, const std::vector<std::string>& lines);

/// \brief The camera frame (scaled to the avatar's height, landmarks drawn) left of the avatar.
/// \throw std::invalid_argument if either image is empty or not CV_8UC3.
cv::Mat side_by_side(const cv::Mat& camera, const std::vector<cv::Point2f>& landmarks, const cv::Mat& avatar);

/// \brief The size side_by_side() returns for these input sizes (e.g. to open a Recorder up front).
cv::Size side_by_side_size(cv::Size camera, cv::Size avatar);

}  // namespace toonface
