#include "capture/frame_source.h"

namespace toonface {

const char* to_string(StreamEnd reason) {
  switch (reason) {
    case StreamEnd::none:
      return "running";
    case StreamEnd::finished:
      return "finished";
    case StreamEnd::truncated:
      return "truncated";
    case StreamEnd::device_lost:
      return "device lost";
    case StreamEnd::interrupted:
      return "interrupted";
  }
  return "unknown";
}

}  // namespace toonface
