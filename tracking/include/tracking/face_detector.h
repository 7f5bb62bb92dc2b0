#pragma once
// Face detection for initializing and recovering landmark tracking.
#include <opencv2/core.hpp>

#include <memory>
#include <string>
#include <vector>

namespace toonface {

/// A face detector: finds upright faces in an image.
/// Requires an 8-bit grey or BGR image; ensures boxes in that image's pixels, best first.
/// Boxes follow the convention of dlib's HOG detector (see detector_like_box() in landmarks.h);
/// other detectors rescale theirs to it, so that any landmark fitter can start from any detector.
class FaceDetector {
 public:
  virtual ~FaceDetector() = default;
  /// \brief Faces in \p image, best (largest / most confident) first; empty when none.
  /// \throw std::invalid_argument if \p image is empty or not 8-bit grey/BGR.
  virtual std::vector<cv::Rect2f> detect(const cv::Mat& image) = 0;
  virtual std::string name() const = 0;
};

/// \brief dlib's HOG + linear SVM frontal face detector (finds faces of about 80 px and larger).
/// \p upsample: number of times the image is doubled before detecting (0 for video, 1 finds
/// smaller faces at 4x the cost).
std::unique_ptr<FaceDetector> make_dlib_hog_detector(int upsample = 0);

/// \brief OpenCV's Haar cascade. \p cascade_path: empty = haarcascade_frontalface_alt2.xml from
/// opencv-data (/usr/share/opencv4/haarcascades). \throw std::runtime_error if it cannot be loaded.
std::unique_ptr<FaceDetector> make_haar_detector(const std::string& cascade_path = "");

/// \brief A detector by name: "dlib" (HOG) or "haar". \throw std::invalid_argument for other names.
std::unique_ptr<FaceDetector> make_face_detector(const std::string& name);

/// \brief The detection that best matches \p reference (highest IoU), or an empty rectangle when
/// none overlaps it by at least \p min_iou.
cv::Rect2f best_match(const std::vector<cv::Rect2f>& boxes, const cv::Rect2f& reference,
                      float min_iou = 0.3f);

}  // namespace toonface
