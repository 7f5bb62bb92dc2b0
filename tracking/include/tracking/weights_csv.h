#pragma once
/// \file weights_csv.h
/// \brief Blendshape weights and head rotation as a CSV in the Live Link Face layout: written, so tools
/// that import Live Link Face takes (Unreal, Blender and Maya add-ons) read toonface's output; and read,
/// so a take recorded by toonface or by the Live Link Face app can be played onto an avatar.

#include <avatar/arkit.h>

#include <Eigen/Core>

#include <cstdio>
#include <string>
#include <vector>

namespace toonface {

/// \brief Writes one row per frame: `Timecode,BlendShapeCount,EyeBlinkLeft,...,TongueOut,HeadYaw,
/// HeadPitch,HeadRoll` (52 ARKit columns in Live Link Face order, head angles in radians as
/// yaw_pitch_roll() returns them). With `eye_rotations` the six eye columns of a full Live Link Face
/// take follow (LeftEyeYaw ... RightEyeRoll, written as 0: toonface does not track gaze).
/// BlendShapeCount is the number of value columns that follow it (55, or 61 with eye rotations).
///
/// Ensures: every row is flushed when written, so a crash loses nothing already written.
/// Owns the file; closes it on destruction.
class LiveLinkCsvWriter {
 public:
  /// \brief Creates (truncates) \p path and writes the header.
  /// \throw std::runtime_error naming the path and the reason if it cannot be written; std::invalid_argument
  /// for fps <= 0.
  explicit LiveLinkCsvWriter(const std::string& path, double fps = 30.0, bool eye_rotations = false);
  ~LiveLinkCsvWriter();
  LiveLinkCsvWriter(const LiveLinkCsvWriter&) = delete;
  LiveLinkCsvWriter& operator=(const LiveLinkCsvWriter&) = delete;

  /// \brief Writes frame \p frame_index (timecode from it and the fps). Non-finite values are written
  /// as 0 and weights clamped to [0, 1]. \throw std::runtime_error if the write fails (disk full).
  void write(long frame_index, const ArkitWeights& weights, double yaw, double pitch, double roll);
  /// The number of value columns after BlendShapeCount.
  int value_columns() const { return kArkitCount + (eye_rotations_ ? 9 : 3); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  double fps_;
  bool eye_rotations_;
  std::FILE* file_ = nullptr;
};

/// \brief The Live Link Face timecode "HH:MM:SS:FF.mmm" of frame \p frame_index at \p fps: hours,
/// minutes, seconds, the frame within the second and the sub-frame fraction in thousandths.
std::string live_link_timecode(long frame_index, double fps);

/// \brief A take read from a Live Link Face CSV.
///
/// Represents: one row per frame, in file order. Ensures: weights.size() == head.size() ==
/// timecodes.size() >= 1; every weight in [0, 1]; every value finite.
struct LiveLinkTake {
  std::vector<ArkitWeights> weights;   ///< the 52 ARKit values per frame (0 for columns the file lacks)
  std::vector<Eigen::Vector3d> head;   ///< HeadYaw, HeadPitch, HeadRoll in radians (0 when absent)
  std::vector<std::string> timecodes;  ///< the Timecode column as written
  int arkit_columns = 0;               ///< how many of the 52 ARKit columns the file has
  bool has_head = false;               ///< whether the three head columns are present
  double fps = 0;  ///< from the timecodes' frame field (its largest value + 1); 0 if under a second
};

/// \brief Reads a Live Link Face CSV: a header `Timecode,BlendShapeCount,<names>...` and one row per
/// frame. Columns are found by name (case-insensitive, any order): the 52 ARKit shapes ("EyeBlinkLeft"
/// or "eyeBlinkLeft"), HeadYaw/HeadPitch/HeadRoll; others (eye rotations) are ignored. Weights slightly
/// outside [0, 1] (the app writes e.g. -0.0001) are clamped.
/// \throw std::runtime_error naming the file (and the line) for a missing or unreadable file, a header
/// without Timecode or without any ARKit column, duplicated columns, a row with another number of fields
/// than the header, a value that is not a finite number, or a file without rows.
LiveLinkTake read_live_link_csv(const std::string& path);

}  // namespace toonface
