#pragma once
// Whole files as bytes, for tests that edit binary files (glb).
#include <cstdint>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace toonface::test {

/// A file's bytes (empty when it cannot be read).
inline std::vector<std::uint8_t> read_file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

/// Writes \p bytes to \p path.
inline void write_file_bytes(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}

}  // namespace toonface::test
