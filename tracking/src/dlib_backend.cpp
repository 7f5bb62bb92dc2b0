// Everything that includes dlib lives here (its headers take ~30 s to compile): the HOG face detector
// and the 68-point shape predictor behind FaceDetector / LandmarkFitter.
#include "fit_checks.h"
#include "tracking/dlib_tracker.h"
#include "tracking/face_detector.h"

#include <dlib/image_processing.h>
#include <dlib/image_processing/frontal_face_detector.h>
#include <dlib/image_transforms.h>
#include <dlib/opencv.h>
#include <opencv2/imgproc.hpp>

#include <filesystem>
#include <stdexcept>

namespace toonface {
namespace {

cv::Mat to_grey(const cv::Mat& image) {
  if (image.empty()) throw std::invalid_argument("empty image");
  if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3))
    throw std::invalid_argument("image must be 8-bit grey or BGR");
  if (image.channels() == 1) return image;
  cv::Mat grey;
  cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  return grey;
}

class DlibHogDetector final : public FaceDetector {
 public:
  explicit DlibHogDetector(int upsample)
      : detector_(dlib::get_frontal_face_detector()), upsample_(upsample) {}

  std::vector<cv::Rect2f> detect(const cv::Mat& image) override {
    cv::Mat grey = to_grey(image);
    if (!grey.isContinuous()) grey = grey.clone();
    std::vector<dlib::rect_detection> found;
    float scale = 1.f;
    if (upsample_ <= 0) {
      dlib::cv_image<unsigned char> img(grey);
      detector_(img, found);
    } else {
      dlib::array2d<unsigned char> img;
      dlib::assign_image(img, dlib::cv_image<unsigned char>(grey));
      for (int k = 0; k < upsample_; ++k) {
        dlib::pyramid_up(img);
        scale *= 2.f;
      }
      detector_(img, found);
    }
    std::sort(found.begin(), found.end(),
              [](const auto& a, const auto& b) { return a.detection_confidence > b.detection_confidence; });
    std::vector<cv::Rect2f> boxes;
    for (const auto& d : found) {
      const dlib::rectangle& r = d.rect;
      boxes.emplace_back(r.left() / scale, r.top() / scale, (r.width()) / scale, (r.height()) / scale);
    }
    return boxes;
  }
  std::string name() const override { return "dlib"; }

 private:
  dlib::frontal_face_detector detector_;
  int upsample_;
};

class DlibFitter final : public LandmarkFitter {
 public:
  explicit DlibFitter(const std::string& path) {
    if (!std::filesystem::is_regular_file(path))
      throw std::runtime_error("dlib shape model '" + path + "' not found (install libdlib-data)");
    try {
      dlib::deserialize(path) >> predictor_;
    } catch (const std::exception& e) {
      throw std::runtime_error("'" + path + "' is not a dlib shape predictor: " + e.what());
    }
    if (predictor_.num_parts() != kNumLandmarks)
      throw std::runtime_error("'" + path + "' predicts " + std::to_string(predictor_.num_parts()) +
                               " points, expected 68");
  }

  FitResult fit(const cv::Mat& image, const cv::Rect2f& box) const override {
    if (image.empty()) throw std::invalid_argument("empty image");
    if (box.width <= 1 || box.height <= 1) throw std::invalid_argument("empty face box");
    if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3))
      throw std::invalid_argument("image must be 8-bit grey or BGR");
    dlib::rectangle rect(std::lround(box.x), std::lround(box.y), std::lround(box.x + box.width) - 1,
                         std::lround(box.y + box.height) - 1);
    dlib::full_object_detection det;
    // The predictor samples a few hundred pixels per cascade: no need to convert the whole frame.
    if (image.channels() == 1) {
      det = predictor_(dlib::cv_image<unsigned char>(image), rect);
    } else {
      det = predictor_(dlib::cv_image<dlib::bgr_pixel>(image), rect);
    }
    FitResult result;
    for (int k = 0; k < kNumLandmarks; ++k) {
      result.landmarks(k, 0) = static_cast<float>(det.part(k).x());
      result.landmarks(k, 1) = static_cast<float>(det.part(k).y());
    }
    result.quality = plausible_face_shape(result.landmarks) ? 1.f : 0.f;
    return result;
  }

  FitResult fit_from(const cv::Mat& image, const Landmarks& start) const override {
    return fit(image, detector_like_box(start));
  }
  float lost_quality() const override { return 0.5f; }
  std::string name() const override { return "dlib"; }

 private:
  // shape_predictor::operator() is const; the object is read-only after loading.
  dlib::shape_predictor predictor_;
};

}  // namespace

std::unique_ptr<FaceDetector> make_dlib_hog_detector(int upsample) {
  return std::make_unique<DlibHogDetector>(upsample);
}

std::unique_ptr<LandmarkFitter> make_dlib_fitter(const std::string& model_path) {
  return std::make_unique<DlibFitter>(model_path);
}

}  // namespace toonface
