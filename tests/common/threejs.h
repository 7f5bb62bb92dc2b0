#pragma once
// What tests of three.js (tools/check-glb in headless Chromium) need, and their skip when it is absent:
// Debian's chromium and tools/setup's build/threejs npm packages.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "run_command.h"
#include "test_data.h"

namespace toonface::test {

/// Why three.js cannot run here, or "" when it can.
inline std::string missing_threejs() {
  if (run_shell("command -v chromium").code != 0) return "chromium (apt-get install chromium)";
  for (const char* p : {"build/threejs/node_modules/three/build/three.module.js",
                        "build/threejs/node_modules/playwright-core/package.json"})
    if (!std::filesystem::exists(source_file(p))) return source_file(p) + " (tools/setup)";
  return "";
}

}  // namespace toonface::test

/// Skips the current test with a reason when the real-data file \p avatar or three.js is absent.
#define TOONFACE_REQUIRE_THREEJS(avatar)                                           \
  do {                                                                             \
    TOONFACE_REQUIRE_DATA(avatar);                                                 \
    if (const std::string why = ::toonface::test::missing_threejs(); !why.empty()) \
      GTEST_SKIP() << "three.js check needs " << why << "; absent here";           \
  } while (0)
