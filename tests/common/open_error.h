#pragma once
// The message a FrameSource's open() throws, or "" when it opens.
#include <capture/frame_source.h>

#include <stdexcept>
#include <string>

namespace toonface::test {

inline std::string open_error(FrameSource& source) {
  try {
    source.open();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

}  // namespace toonface::test
