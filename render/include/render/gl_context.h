#pragma once
/// \file gl_context.h
/// \brief OpenGL 3.3 core contexts: a headless one (EGL, surfaceless Mesa: no X server needed) for
/// replay, recording and tests, and a GLFW window for live use.
///
/// Typical use:
/// \code
///   HeadlessGlContext gl;                     // or: GlWindow window({800, 600, "toonface"});
///   RigRenderer renderer(gl, rig);            // see rig_renderer.h
///   cv::Mat frame = renderer.render(weights, pose);
/// \endcode

#include <opencv2/core.hpp>

#include <functional>
#include <stdexcept>
#include <string>

struct GLFWwindow;

namespace toonface {

/// \brief An OpenGL 3.3+ core-profile context.
///
/// Represents: the context a RigRenderer draws with. Requires: used by one thread at a time; it
/// outlives every renderer made with it. Ensures: make_current() leaves it current on the caller.
class GlContext {
 public:
  virtual ~GlContext() = default;
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;

  /// \brief Makes this context current on the calling thread (cheap when it already is).
  /// \throw std::runtime_error if the platform refuses.
  virtual void make_current() = 0;

  /// \brief What was created, e.g. "EGL surfaceless: llvmpipe (LLVM 15.0.6, 256 bits), OpenGL 4.5 ...".
  const std::string& description() const { return description_; }

 protected:
  GlContext() = default;
  std::string description_;
};

/// \brief No context at all, for renderers on the CPU back end (RenderBackend::cpu), which make no GL
/// call: nothing to create, and make_current() refuses with a clear message if a GL path is asked for.
class NoGlContext : public GlContext {
 public:
  NoGlContext() { description_ = "none (CPU back end)"; }
  /// \throw std::runtime_error always: there is no OpenGL context.
  void make_current() override {
    throw std::runtime_error("no OpenGL context: this renderer was set up for the CPU back end only");
  }
};

/// \brief The OpenGL version a context must at least provide (core profile).
struct GlVersion {
  int major = 3;
  int minor = 3;
};

/// \brief A headless context: EGL on Mesa's surfaceless platform (falls back to the default EGL
/// display). Renderers draw into their own framebuffer objects and read the pixels back.
class HeadlessGlContext : public GlContext {
 public:
  /// \brief Creates the context and makes it current.
  /// \throw std::runtime_error "cannot create a headless OpenGL 3.3 core context: <why>" when EGL is
  /// missing, no display initialises or the driver lacks the version.
  explicit HeadlessGlContext(GlVersion version = {});
  ~HeadlessGlContext() override;
  void make_current() override;

 private:
  void* display_ = nullptr;  // EGLDisplay (opaque here so that this header needs no EGL)
  void* context_ = nullptr;  // EGLContext
};

/// \brief Options of a live window.
struct WindowOptions {
  int width = 800;
  int height = 600;
  std::string title = "toonface";
  bool vsync = false;  ///< off by default: waiting for the display adds up to a frame of latency
};

/// GLFW key codes the live loop uses (printable keys are their upper-case ASCII code, e.g. 'R').
namespace keys {
constexpr int space = 32;
constexpr int escape = 256;
constexpr int enter = 257;
constexpr int tab = 258;
}  // namespace keys

/// \brief A GLFW window with an OpenGL 3.3 core context, for live use.
///
/// Represents: one on-screen window (at most one per process: it owns GLFW's initialisation).
/// Requires: an X server (DISPLAY set; tests use xvfb-run). Ensures: show() + swap_buffers() present
/// a frame; the key callback runs inside poll() on the calling thread.
///
/// A live loop:
/// \code
///   GlWindow window;
///   window.set_key_callback([&](int key, int) { if (key == keys::escape) window.close(); });
///   RigRenderer renderer(window, rig, {.width = 800, .height = 600});
///   while (window.poll()) { window.show(renderer.render(weights, pose, overlay)); window.swap_buffers(); }
/// \endcode
class GlWindow : public GlContext {
 public:
  /// \brief Opens the window and makes its context current.
  /// \throw std::runtime_error "cannot open a window: ..." (no X server, no GL 3.3 core, ...).
  explicit GlWindow(const WindowOptions& options = {});
  ~GlWindow() override;
  void make_current() override;

  /// \brief Processes pending window events (runs the key callback). \return false once the user
  /// closed the window or close() was called.
  bool poll();
  /// \brief Asks the loop to end: poll() returns false from now on.
  void close();
  /// \brief Called with (GLFW key code, GLFW modifier bits) on every key press and repeat.
  void set_key_callback(std::function<void(int key, int mods)> callback);

  /// \brief Draws \p bgr (CV_8UC3) into the back buffer, scaled to fit with black bars. Draw a UI
  /// (e.g. Dear ImGui) after this and before swap_buffers(). \throw std::invalid_argument if not CV_8UC3.
  void show(const cv::Mat& bgr);
  /// \brief Presents the back buffer.
  void swap_buffers();
  /// \brief The back buffer as drawn so far (CV_8UC3 BGR, framebuffer_size()), e.g. for a screenshot
  /// of the frame plus a panel: call before swap_buffers().
  cv::Mat read_back_buffer();
  void set_title(const std::string& title);
  /// \brief The drawable size in pixels (may differ from the window size on HiDPI screens).
  cv::Size framebuffer_size() const;
  /// \brief The GLFW window, e.g. for ImGui_ImplGlfw_InitForOpenGL().
  GLFWwindow* native_handle() const { return window_; }

 private:
  static void on_key(GLFWwindow* window, int key, int scancode, int action, int mods);
  GLFWwindow* window_ = nullptr;
  std::function<void(int, int)> key_callback_;
  unsigned program_ = 0, vao_ = 0, texture_ = 0;  // the textured quad show() draws
  cv::Size texture_size_;
};

}  // namespace toonface
