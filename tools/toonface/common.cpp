#include "common.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace fs = std::filesystem;

namespace toonface::cli {

std::string project_root() {
  // The binary lives in <root>/build*/bin/; the source root is baked in at build time as a fallback.
  return TOONFACE_SOURCE_DIR;
}

std::optional<std::string> find_data_dir(const std::string& flag) {
  if (!flag.empty()) {
    if (!fs::is_directory(flag)) throw std::runtime_error("data folder '" + flag + "' does not exist");
    return flag;
  }
  if (const char* env = std::getenv("TOONFACE_DATA"); env && *env) {
    if (fs::is_directory(env)) return std::string(env);
    return std::nullopt;  // set but absent: the user asked for no data, use built-in assets
  }
  fs::path shared = fs::path(project_root()) / ".." / "shared" / "data";
  if (fs::is_directory(shared)) return fs::weakly_canonical(shared).string();
  return std::nullopt;
}

std::string describe_size(const SourceInfo& info) {
  auto text = [](cv::Size s) { return std::to_string(s.width) + "x" + std::to_string(s.height); };
  if (info.native_size.area() == 0 || info.native_size == info.size) return text(info.size);
  return text(info.native_size) + " decoded at " + text(info.size);
}

std::pair<int, int> parse_size(const std::string& text, int max_width, int max_height,
                               const std::string& flag) {
  int w = 0, h = 0;
  char x = 0, extra = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || (x != 'x' && x != 'X') || w < 16 ||
      h < 16 || w > max_width || h > max_height)
    throw std::invalid_argument(flag + " '" + text + "': use WIDTHxHEIGHT, e.g. 640x480 (16 to " +
                                std::to_string(max_width) + " x " + std::to_string(max_height) + ")");
  return {w, h};
}

void write_report(const nlohmann::json& report, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write report '" + path + "'");
  out << report.dump(2) << "\n";
  if (!out) throw std::runtime_error("failed writing report '" + path + "'");
}

ProgressBar::ProgressBar(std::string label, long total)
    : label_(std::move(label)), total_(total > 0 ? total : 1), tty_(isatty(STDERR_FILENO) != 0) {}

void ProgressBar::update(long done) {
  if (!tty_) return;
  int percent = static_cast<int>(100 * done / total_);
  if (percent == last_percent_) return;
  last_percent_ = percent;
  int filled = percent * 30 / 100;
  std::fprintf(stderr, "\r%s [%-30s] %3d%%", label_.c_str(), std::string(filled, '#').c_str(), percent);
  std::fflush(stderr);
}

void ProgressBar::finish() {
  if (!tty_) return;
  update(total_);
  std::fprintf(stderr, "\n");
}

}  // namespace toonface::cli
