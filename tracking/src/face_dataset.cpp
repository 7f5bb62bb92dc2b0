#include "tracking/face_dataset.h"

#include <algorithm>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace fs = std::filesystem;

namespace toonface {

std::vector<FaceFile> list_face_files(const std::string& dir) {
  if (!fs::is_directory(dir)) throw std::runtime_error("face folder '" + dir + "' does not exist");
  std::vector<FaceFile> faces;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".pts") continue;
    for (const char* ext : {".jpg", ".png", ".ppm", ".jpeg"}) {
      fs::path image = entry.path();
      image.replace_extension(ext);
      if (fs::exists(image)) {
        faces.push_back({image.string(), entry.path().string(), entry.path().stem().string()});
        break;
      }
    }
  }
  if (faces.empty())
    throw std::runtime_error("face folder '" + dir + "' holds no NAME.jpg|png + NAME.pts pair");
  std::sort(faces.begin(), faces.end(), [](const FaceFile& a, const FaceFile& b) { return a.name < b.name; });
  return faces;
}

std::vector<FaceFile> select_faces(const std::vector<std::string>& dirs, FaceSplit split, int holdout_every,
                                   int validation_fold) {
  const bool uses_fold = split == FaceSplit::validation || split == FaceSplit::training_minus_validation;
  if (uses_fold && validation_fold < 0 && (holdout_every < 4 || holdout_every % 2 != 0))
    throw std::invalid_argument("the validation split needs an even --holdout-every of at least 4, not " +
                                std::to_string(holdout_every));
  if (uses_fold && validation_fold < 0) validation_fold = holdout_every / 2 - 1;
  if (uses_fold && (holdout_every < 2 || validation_fold > holdout_every - 2))
    throw std::invalid_argument("validation fold " + std::to_string(validation_fold) +
                                " is not a training index in [0, " + std::to_string(holdout_every - 2) + "]");
  std::vector<FaceFile> out;
  for (const std::string& dir : dirs) {
    std::vector<FaceFile> faces = list_face_files(dir);
    for (size_t i = 0; i < faces.size(); ++i) {
      const int r = holdout_every > 0 ? static_cast<int>(i % holdout_every) : -1;
      const bool held = r == holdout_every - 1;
      bool take = split == FaceSplit::all || (split == FaceSplit::holdout) == held;
      if (split == FaceSplit::validation) take = r == validation_fold;
      if (split == FaceSplit::training_minus_validation) take = !held && r != validation_fold;
      if (take) out.push_back(faces[i]);
    }
  }
  return out;
}

}  // namespace toonface
