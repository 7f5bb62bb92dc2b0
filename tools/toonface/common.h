#pragma once
// Helpers shared by the subcommands: finding the data folder, writing reports, progress bars.
#include <capture/frame_source.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <optional>
#include <string>
#include <utility>

namespace toonface::cli {

/// \brief The data folder (the layout of ../shared/data): \p flag if given, else $TOONFACE_DATA,
/// else ../shared/data beside the project root; std::nullopt when none exists (built-in assets).
std::optional<std::string> find_data_dir(const std::string& flag = "");

/// \brief The project's source root (for committed annotations and models under it).
std::string project_root();

/// \brief "640x480", or "1280x720 decoded at 640x360" when the source shrinks its frames.
std::string describe_size(const SourceInfo& info);

/// \brief A WIDTHxHEIGHT flag value (e.g. "640x480"), each side 16 to its maximum.
/// \throw std::invalid_argument naming the value and the accepted range.
std::pair<int, int> parse_size(const std::string& text, int max_width, int max_height,
                               const std::string& flag = "--size");

/// \brief Writes \p report as pretty JSON. \throw std::runtime_error if the file cannot be written.
void write_report(const nlohmann::json& report, const std::string& path);

/// \brief A one-line progress bar on stderr (only when stderr is a terminal, else silent).
class ProgressBar {
 public:
  ProgressBar(std::string label, long total);
  void update(long done);
  void finish();

 private:
  std::string label_;
  long total_;
  bool tty_;
  int last_percent_ = -1;
};

/// \brief Frames per second over the last second or so: tick() once per frame.
class FpsCounter {
 public:
  /// \return the rate measured over the last full second (0 during the first).
  double tick() {
    ++frames_;
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    if (s >= 1.0) {
      fps_ = frames_ / s;
      frames_ = 0;
      start_ = std::chrono::steady_clock::now();
    }
    return fps_;
  }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  long frames_ = 0;
  double fps_ = 0;
};

/// Seconds since \p start.
inline double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace toonface::cli
