// libFuzzer target: Live Link Face weights CSV takes (read_live_link_csv, `toonface play`).
#include <tracking/weights_csv.h>

#include "fuzz_input.h"

#include <cmath>
#include <stdexcept>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace toonface;
  const std::string path = fuzz::write_input(data, size, "input.csv");
  fuzz::expect_clean([&] {
    const LiveLinkTake take = read_live_link_csv(path);
    // What the reader ensures; a broken promise is a crash, not a rejection.
    if (take.weights.empty() || take.head.size() != take.weights.size() ||
        take.timecodes.size() != take.weights.size())
      throw std::logic_error("take sizes disagree");
    for (const ArkitWeights& w : take.weights)
      for (double v : w)
        if (!(v >= 0.0 && v <= 1.0)) throw std::logic_error("weight outside [0, 1]");
    for (const Eigen::Vector3d& h : take.head)
      if (!h.allFinite()) throw std::logic_error("non-finite head angle");
  });
  return 0;
}
