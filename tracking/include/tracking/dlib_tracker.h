#pragma once
// dlib's 68-point shape predictor (an ensemble of regression trees, Kazemi & Sullivan 2014) behind the
// LandmarkFitter interface: the reference the ASM is measured against, and a fallback (--tracker dlib).
// dlib's headers stay inside src/dlib_backend.cpp.
#include "tracking/landmark_tracker.h"

#include <memory>
#include <string>

namespace toonface {

/// Debian's libdlib-data model (trained on 300-W: research use only).
inline constexpr const char* kDlibShapeModel = "/usr/share/dlib/shape_predictor_68_face_landmarks.dat";

/// \brief dlib's shape predictor loaded from \p model_path. Its quality is a shape plausibility test
/// (dlib gives no confidence): 1 for a face-like shape of sensible size, 0 otherwise.
/// \throw std::runtime_error naming the file if it is missing or not a dlib shape predictor.
std::unique_ptr<LandmarkFitter> make_dlib_fitter(const std::string& model_path = kDlibShapeModel);

}  // namespace toonface
