#pragma once
/// \file annotations.h
/// \brief The project's own 68-point landmark annotations of known meshes, found by position hash.

#include <avatar/mesh.h>

#include <optional>
#include <string>
#include <vector>

namespace toonface {

/// \brief A landmark annotation file: one vertex index per line, with a header line
/// `# position-hash: HASH` naming the mesh it belongs to (position_hash() of its raw vertices).
struct Annotation {
  std::string path;
  std::string hash;
  std::vector<int> landmarks;
};

/// \brief Reads every `*.txt` annotation in \p folder (non-annotations are skipped).
std::vector<Annotation> read_annotations(const std::string& folder);

/// \brief The landmarks for \p mesh: the project's annotation whose hash matches, or, for an
/// ICT-FaceKit mesh, the landmarks_ibug68.txt beside \p mesh_path. std::nullopt when none is known.
std::optional<std::vector<int>> known_landmarks(const Mesh& mesh, const std::string& mesh_path,
                                                const std::string& annotations_folder);

}  // namespace toonface
