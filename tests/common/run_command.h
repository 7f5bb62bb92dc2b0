#pragma once
// Running a shell command from a test (mostly the toonface binary at TOONFACE_BIN) and keeping its output.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace toonface::test {

/// What a command did: its exit code (-1 if it has none), whether a signal killed it, and its output
/// (stdout and stderr together).
struct CommandResult {
  int code = -1;
  bool signaled = false;
  std::string output;
};

/// Runs `command 2>&1` through sh.
inline CommandResult run_shell(const std::string& command) {
  FILE* p = popen((command + " 2>&1").c_str(), "r");
  CommandResult r;
  char buf[512];
  while (p && std::fgets(buf, sizeof buf, p)) r.output += buf;
  const int status = p ? pclose(p) : -1;
  // sh reports a child killed by a signal as 128 + the signal.
  r.signaled = WIFSIGNALED(status) || (WIFEXITED(status) && WEXITSTATUS(status) > 128);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

/// Runs the toonface binary (TOONFACE_BIN) with \p args, after \p env (e.g. "EGL_PLATFORM=surfaceless").
inline CommandResult run_toonface(const std::string& args, const std::string& env = "") {
  return run_shell(env + " " + std::string(TOONFACE_BIN) + " " + args);
}

/// Expects the binary's clear error: exit 1 (a crash would be a signal), "toonface: error:" and \p text.
inline void expect_error(const CommandResult& r, const std::string& text) {
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("toonface: error:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(text), std::string::npos) << r.output;
}

}  // namespace toonface::test
