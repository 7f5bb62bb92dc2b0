#pragma once
// Shared by the libFuzzer targets: most parsers read a path, so each input is written to a scratch
// file first; and only the documented error types count as a clean rejection.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace toonface::fuzz {

/// \brief A per-process scratch folder (created once) under the temp directory.
inline const std::filesystem::path& scratch_folder() {
  static const std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() / ("toonface_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

/// \brief Writes \p size bytes of \p data to scratch_folder()/name and returns the path.
inline std::string write_input(const std::uint8_t* data, std::size_t size, const std::string& name) {
  const std::string path = (scratch_folder() / name).string();
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw std::logic_error("fuzz harness: cannot write " + path);  // escapes: a harness fault
  if (size > 0) std::fwrite(data, 1, size, f);
  std::fclose(f);
  return path;
}

/// \brief Runs \p parse; the parsers' documented rejections (std::runtime_error, std::invalid_argument)
/// are the expected outcome for bad bytes. Any other exception escapes and libFuzzer reports it as a
/// crash: a bad_alloc, length_error or out_of_range would reach the user as an unclear message.
template <class F>
void expect_clean(F&& parse) {
  try {
    parse();
  } catch (const std::runtime_error&) {
  } catch (const std::invalid_argument&) {
  }
}

}  // namespace toonface::fuzz
