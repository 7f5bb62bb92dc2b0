#pragma once
// Where tests find their data: ../shared/data (or $TOONFACE_DATA) for real assets, the project's
// own files under the source root. Tests that need real data call TOONFACE_REQUIRE_DATA first.
#include <gtest/gtest.h>

#include "data_paths.h"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace toonface::test {

/// A path inside the project's source tree.
inline std::string source_file(const std::string& relative) {
  return std::string(TOONFACE_SOURCE_DIR) + "/" + relative;
}

/// A fresh scratch folder for one test.
inline std::string scratch_dir(const std::string& name) {
  namespace fs = std::filesystem;
  fs::path dir = fs::temp_directory_path() / ("toonface_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

}  // namespace toonface::test

/// Skips the current test with a reason when the real-data file \p relative is absent.
#define TOONFACE_REQUIRE_DATA(relative)                                                             \
  do {                                                                                              \
    if (::toonface::test::data_file(relative).empty())                                              \
      GTEST_SKIP() << "needs ../shared/data/" << (relative) << " (set TOONFACE_DATA); absent here"; \
  } while (0)
