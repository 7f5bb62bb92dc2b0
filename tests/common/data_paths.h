#pragma once
// Where tests and benchmarks find real data: $TOONFACE_DATA, else ../shared/data beside the source root.
#include <cstdlib>
#include <filesystem>
#include <string>

namespace toonface::test {

/// The real-data folder, or "" when absent.
inline std::string data_dir() {
  namespace fs = std::filesystem;
  if (const char* env = std::getenv("TOONFACE_DATA"); env && *env) {
    return fs::is_directory(env) ? std::string(env) : std::string();
  }
  fs::path shared = fs::path(TOONFACE_SOURCE_DIR) / ".." / "shared" / "data";
  return fs::is_directory(shared) ? fs::weakly_canonical(shared).string() : std::string();
}

/// A path inside the real-data folder, or "" when that file is absent.
inline std::string data_file(const std::string& relative) {
  std::string dir = data_dir();
  if (dir.empty()) return {};
  std::string path = dir + "/" + relative;
  return std::filesystem::exists(path) ? path : std::string();
}

}  // namespace toonface::test
