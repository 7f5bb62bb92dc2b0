#include <avatar/annotations.h>
#include <avatar/mesh_io.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

namespace fs = std::filesystem;

namespace toonface {

std::vector<Annotation> read_annotations(const std::string& folder) {
  std::vector<Annotation> out;
  if (!fs::is_directory(folder)) return out;
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(folder))
    if (e.path().extension() == ".txt") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (const auto& p : files) {
    std::ifstream in(p);
    std::string line, hash;
    while (std::getline(in, line) && line.rfind("#", 0) == 0)
      if (auto k = line.find("position-hash:"); k != std::string::npos) {
        hash = line.substr(k + 14);
        hash.erase(0, hash.find_first_not_of(' '));
        hash.erase(hash.find_last_not_of(" \r") + 1);
      }
    if (hash.empty()) continue;
    out.push_back({p.string(), hash, read_landmarks(p.string())});
  }
  return out;
}

std::optional<std::vector<int>> known_landmarks(const Mesh& mesh, const std::string& mesh_path,
                                                const std::string& annotations_folder) {
  const std::string hash = position_hash(mesh.positions);
  for (const Annotation& a : read_annotations(annotations_folder))
    if (a.hash == hash) return a.landmarks;
  // ICT-FaceKit ships its own iBUG-68 vertex list; its meshes share the first 11,248 vertices.
  fs::path beside = fs::path(mesh_path).parent_path() / "landmarks_ibug68.txt";
  if (!mesh_path.empty() && fs::exists(beside)) {
    std::vector<int> lm = read_landmarks(beside.string());
    bool fits = lm.size() == 68;
    for (int v : lm) fits = fits && v < mesh.vertex_count();
    if (fits) return lm;
  }
  return std::nullopt;
}

}  // namespace toonface
