#pragma once
// Ctrl-C for the long-running commands (replay, live): a SIGINT handler sets a flag that their loops
// poll, so they stop cleanly and finalize their recordings.
#include <atomic>
#include <csignal>

namespace toonface::cli {

/// \brief Installs a SIGINT handler while alive (restoring the previous one after) and says whether
/// Ctrl-C was pressed since. Requires: one guard at a time.
class SigintGuard {
 public:
  SigintGuard() {
    flag().store(false);
    previous_ = std::signal(SIGINT, on_sigint);
  }
  ~SigintGuard() { std::signal(SIGINT, previous_); }
  SigintGuard(const SigintGuard&) = delete;
  SigintGuard& operator=(const SigintGuard&) = delete;

  bool interrupted() const { return flag().load(); }

 private:
  // A signal handler can only reach a static.
  static std::atomic<bool>& flag() {
    static std::atomic<bool> interrupted{false};
    return interrupted;
  }
  static void on_sigint(int) { flag().store(true); }
  void (*previous_)(int) = SIG_DFL;
};

}  // namespace toonface::cli
