#pragma once
// The 68-point facial landmark shape (iBUG 300-W layout) and what every tracker and evaluation needs
// around it: .pts files, the normalized mean error (NME), mirroring, boxes.
#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <array>
#include <string>

namespace toonface {

/// Number of landmarks in the iBUG 300-W layout: 0-16 jaw, 17-21 and 22-26 brows, 27-35 nose,
/// 36-41 and 42-47 eyes, 48-67 mouth (left/right are the subject's).
inline constexpr int kNumLandmarks = 68;

/// A 68-point shape in pixels: row k is (x, y) of point k. Row-major, so the data is x0 y0 x1 y1 ...
using Landmarks = Eigen::Matrix<float, kNumLandmarks, 2, Eigen::RowMajor>;

/// Index of each point's mirror image (left <-> right) in the iBUG layout: mirror_index()[k] is the
/// point that k becomes when the face is flipped horizontally. It is an involution.
const std::array<int, kNumLandmarks>& mirror_index();

/// \brief Reads a 300-W .pts file (`version: 1`, `n_points: 68`, `{`, 68 lines "x y", `}`).
/// \throw std::runtime_error naming the file if it cannot be read, is malformed, or has a point
///        count other than 68.
Landmarks read_pts(const std::string& path);

/// \brief Writes \p landmarks as a 300-W .pts file. \throw std::runtime_error if it cannot be written.
void write_pts(const std::string& path, const Landmarks& landmarks);

/// \brief Distance between the outer eye corners (points 36 and 45), the NME normalizer.
float interocular_distance(const Landmarks& landmarks);

/// \brief Normalized mean error: mean point-to-point distance / interocular_distance(\p truth).
/// \pre interocular_distance(truth) > 0.
float nme(const Landmarks& estimate, const Landmarks& truth);

/// \brief The shape of the horizontally flipped image of width \p image_width (x -> width - 1 - x),
/// with points renumbered by mirror_index() so that it is again a valid iBUG shape.
Landmarks mirror_landmarks(const Landmarks& landmarks, int image_width);

/// \brief The tight axis-aligned bounding box of the points.
cv::Rect2f landmark_box(const Landmarks& landmarks);

/// \brief A face box in the convention of dlib's HOG detector, made from landmarks: a square of side
/// 1.02 * sqrt(w * h) of the landmark box, centred 0.1 * sqrt(w * h) above the landmark box's centre.
/// Used where the detector finds no face, and to track from the previous frame's shape.
cv::Rect2f detector_like_box(const Landmarks& landmarks);

/// \brief Intersection over union of two boxes (0 when either is empty).
float box_iou(const cv::Rect2f& a, const cv::Rect2f& b);

/// \brief True if all points are finite.
bool all_finite(const Landmarks& landmarks);

}  // namespace toonface
