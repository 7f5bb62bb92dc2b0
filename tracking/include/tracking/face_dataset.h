#pragma once
// Annotated face photos on disk (NAME.jpg|png|ppm + NAME.pts, the 300-W layout) and the project's
// deterministic training / held-out split of them.
#include <string>
#include <vector>

namespace toonface {

/// One annotated photo: its image file, its .pts file and its name (file stem).
struct FaceFile {
  std::string image;
  std::string pts;
  std::string name;
};

/// \brief The annotated photos in \p dir, sorted by name: every NAME.pts with a NAME.jpg, .png or .ppm.
/// \throw std::runtime_error if \p dir is not a folder or holds no annotated photo.
std::vector<FaceFile> list_face_files(const std::string& dir);

/// Which part of a folder's sorted list to take.
enum class FaceSplit { all, train, holdout };

/// Every holdout_every-th face of each folder (by sorted name: indices 9, 19, 29... for 10) is held out
/// for validation and never used for training.
inline constexpr int kHoldoutEvery = 10;

/// \brief The faces of \p dirs (each listed by list_face_files) in \p split.
std::vector<FaceFile> select_faces(const std::vector<std::string>& dirs, FaceSplit split,
                                   int holdout_every = kHoldoutEvery);

}  // namespace toonface
