#pragma once
/// \file eye_state_labels.h
/// \brief Hand-made eye states of a video's frames (closed, narrow, open), the real closed eyes and
/// half-closed eyes that 300-W lacks. A labels file names its clip and lists frames:
///
///     # any comment
///     clip: video/franck.webm
///     frame,state
///     614,closed
///     616,narrow
///
/// The clip is a path under the data folder (../shared/data); a state holds for both eyes. Frames are
/// counted from 0 in decoding order.

#include <string>
#include <vector>

namespace toonface {

/// The state of both eyes in one frame. closed: no iris seen; narrow: the lids half down, part of the
/// iris seen (a blink's way down or up, a squint); open: the whole height of the iris seen.
enum class EyeState { closed, narrow, open };

/// One labelled frame.
struct EyeStateLabel {
  int frame = 0;
  EyeState state = EyeState::open;
};

/// A labels file: the clip it describes (relative to the data folder) and its frames, in increasing
/// frame order.
struct EyeStateLabels {
  std::string clip;
  std::vector<EyeStateLabel> frames;
};

/// \brief Reads a labels file.
/// \throw std::runtime_error naming the file (and the line) when it is missing, has no clip line, a
/// bad header, a bad frame number or state, or frames out of increasing order.
EyeStateLabels read_eye_state_labels(const std::string& path);

/// \brief The state's name as the file spells it ("closed", "narrow", "open").
const char* eye_state_name(EyeState state);

}  // namespace toonface
