// OpenGL contexts: headless EGL always; a GLFW window when an X server is there (or can be started).
#include <render/gl_context.h>
#include <render/rig_renderer.h>

#include "test_rigs.h"

#include <gtest/gtest.h>

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>

extern char** environ;

using namespace toonface;

TEST(HeadlessGlContext, CreatesAnOpenGlCoreContext) {
  HeadlessGlContext gl;
  EXPECT_NE(gl.description().find("OpenGL"), std::string::npos) << gl.description();
  EXPECT_NE(gl.description().find("Core"), std::string::npos) << gl.description();
  gl.make_current();         // idempotent
  HeadlessGlContext second;  // two at once share the EGL display
  second.make_current();
  gl.make_current();
}

TEST(HeadlessGlContext, ImpossibleVersionGivesAClearError) {
  try {
    HeadlessGlContext gl(GlVersion{9, 9});
    FAIL() << "an OpenGL 9.9 context was created";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot create a headless OpenGL 9.9 core context"),
              std::string::npos)
        << e.what();
  }
  HeadlessGlContext still_fine;  // the failure left nothing broken
}

namespace {

// Sets an environment variable for one scope.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old, had_ = true;
    value ? setenv(name, value, 1) : unsetenv(name);
  }
  ~ScopedEnv() { had_ ? setenv(name_, old_.c_str(), 1) : unsetenv(name_); }

 private:
  const char* name_;
  std::string old_;
  bool had_ = false;
};

// An Xvfb server started for this test when no display is set and Xvfb is installed.
class VirtualDisplay {
 public:
  VirtualDisplay() {
    if (const char* d = std::getenv("DISPLAY"); d && *d) {
      display_ = d;
      return;
    }
    const char* xvfb = "/usr/bin/Xvfb";
    if (!std::filesystem::exists(xvfb)) return;
    for (int number = 90 + getpid() % 50; number < 190; ++number) {
      std::string socket = "/tmp/.X11-unix/X" + std::to_string(number);
      if (std::filesystem::exists(socket) ||
          std::filesystem::exists("/tmp/.X" + std::to_string(number) + "-lock"))
        continue;
      std::string name = ":" + std::to_string(number);
      char* argv[] = {const_cast<char*>(xvfb),         name.data(),
                      const_cast<char*>("-screen"),    const_cast<char*>("0"),
                      const_cast<char*>("640x480x24"), const_cast<char*>("-nolisten"),
                      const_cast<char*>("tcp"),        nullptr};
      if (posix_spawn(&pid_, xvfb, nullptr, nullptr, argv, environ) != 0) return;
      for (int i = 0; i < 100 && !std::filesystem::exists(socket); ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      if (std::filesystem::exists(socket)) display_ = name;
      return;
    }
  }
  ~VirtualDisplay() {
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      waitpid(pid_, nullptr, 0);
    }
  }
  const std::string& name() const { return display_; }

 private:
  pid_t pid_ = -1;
  std::string display_;
};

}  // namespace

TEST(GlWindow, NoDisplayGivesAClearError) {
  ScopedEnv no_x("DISPLAY", nullptr);
  ScopedEnv no_wayland("WAYLAND_DISPLAY", nullptr);
  try {
    GlWindow window;
    FAIL() << "a window opened without a display";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot open a window"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("DISPLAY"), std::string::npos) << e.what();
  }
}

TEST(GlWindow, ShowsFramesAndPolls) {
  VirtualDisplay display;
  if (display.name().empty()) GTEST_SKIP() << "no X server and no Xvfb to start one";
  ScopedEnv use("DISPLAY", display.name().c_str());
  GlWindow window({320, 240, "toonface test", false});
  EXPECT_NE(window.description().find("OpenGL"), std::string::npos) << window.description();
  EXPECT_EQ(window.framebuffer_size(), cv::Size(320, 240));
  int keys_seen = 0;
  window.set_key_callback([&](int, int) { ++keys_seen; });
  cv::Mat frame(120, 200, CV_8UC3, cv::Scalar(0, 128, 255));
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(window.poll());
    window.show(frame);
    window.swap_buffers();
  }
  EXPECT_THROW(window.show(cv::Mat()), std::invalid_argument);
  // The renderer draws with the window's (GLX) context as it does headless.
  {
    RigRenderer renderer(window, test::sphere_rig());
    cv::Mat avatar = renderer.render(Eigen::VectorXd::Zero(1));
    cv::Mat diff;
    cv::absdiff(avatar,
                cv::Scalar(renderer.options().background[0], renderer.options().background[1],
                           renderer.options().background[2]),
                diff);
    EXPECT_GT(cv::countNonZero(diff.reshape(1) > 30), 1000);
    window.show(avatar);
    window.swap_buffers();
  }
  window.set_title("toonface: jeeliz:boy");
  window.close();
  EXPECT_FALSE(window.poll());
  EXPECT_EQ(keys_seen, 0);
}
