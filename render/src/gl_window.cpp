// A GLFW window with an OpenGL 3.3 core context, for live use.
#include <render/gl_context.h>

#include "gl.h"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <opencv2/core.hpp>

#include <algorithm>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace toonface {

namespace {

std::string glfw_error() {
  const char* description = nullptr;
  int code = glfwGetError(&description);
  if (code == GLFW_NO_ERROR) return "no reason given";
  return description ? std::string(description) : "GLFW error " + std::to_string(code);
}

// A full-window triangle sampling the frame; v flips because cv::Mat rows run top-down.
const char* kQuadVertex = R"(#version 330 core
out vec2 uv;
void main() {
  vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
  uv = vec2(p.x, 1.0 - p.y);
  gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
)";
const char* kQuadFragment = R"(#version 330 core
in vec2 uv;
uniform sampler2D frame;
out vec4 color;
void main() { color = vec4(texture(frame, uv).rgb, 1.0); }
)";

}  // namespace

GlWindow::GlWindow(const WindowOptions& options) {
  const char* x_display = std::getenv("DISPLAY");
  const char* wayland_display = std::getenv("WAYLAND_DISPLAY");
  if ((!x_display || !*x_display) && (!wayland_display || !*wayland_display))
    throw std::runtime_error(
        "cannot open a window: no display (DISPLAY is not set); use --headless, or run under xvfb-run");
  if (options.width <= 0 || options.height <= 0)
    throw std::invalid_argument("cannot open a window of " + std::to_string(options.width) + "x" +
                                std::to_string(options.height) + " pixels");
  if (!glfwInit())
    throw std::runtime_error("cannot open a window: GLFW does not initialise: " + glfw_error());
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  window_ = glfwCreateWindow(options.width, options.height, options.title.c_str(), nullptr, nullptr);
  if (!window_) {
    std::string why = glfw_error();
    glfwTerminate();
    throw std::runtime_error("cannot open a window with an OpenGL 3.3 core context: " + why);
  }
  glfwMakeContextCurrent(window_);
  glfwSwapInterval(options.vsync ? 1 : 0);
  glfwSetWindowUserPointer(window_, this);
  glfwSetKeyCallback(window_, &GlWindow::on_key);

  try {
    program_ = gl::make_program(kQuadVertex, kQuadFragment, "window frame shader");
  } catch (...) {
    glfwDestroyWindow(window_);
    glfwTerminate();
    throw;
  }
  glGenVertexArrays(1, &vao_);
  glGenTextures(1, &texture_);
  glBindTexture(GL_TEXTURE_2D, texture_);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);

  auto text = [](GLenum name) {
    const GLubyte* s = glGetString(name);
    return s ? std::string(reinterpret_cast<const char*>(s)) : std::string("?");
  };
  description_ = "GLFW window: " + text(GL_RENDERER) + ", OpenGL " + text(GL_VERSION);
}

GlWindow::~GlWindow() {
  glfwMakeContextCurrent(window_);
  glDeleteTextures(1, &texture_);
  glDeleteVertexArrays(1, &vao_);
  glDeleteProgram(program_);
  glfwDestroyWindow(window_);
  glfwTerminate();
}

void GlWindow::make_current() {
  if (glfwGetCurrentContext() != window_) glfwMakeContextCurrent(window_);
}

bool GlWindow::poll() {
  glfwPollEvents();
  return !glfwWindowShouldClose(window_);
}

void GlWindow::close() { glfwSetWindowShouldClose(window_, GLFW_TRUE); }

void GlWindow::set_key_callback(std::function<void(int key, int mods)> callback) {
  key_callback_ = std::move(callback);
}

void GlWindow::on_key(GLFWwindow* window, int key, int /*scancode*/, int action, int mods) {
  auto* self = static_cast<GlWindow*>(glfwGetWindowUserPointer(window));
  if (self && self->key_callback_ && (action == GLFW_PRESS || action == GLFW_REPEAT))
    self->key_callback_(key, mods);
}

void GlWindow::show(const cv::Mat& bgr) {
  if (bgr.empty() || bgr.type() != CV_8UC3)
    throw std::invalid_argument("GlWindow::show needs a non-empty 8-bit BGR image");
  make_current();
  glBindTexture(GL_TEXTURE_2D, texture_);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glPixelStorei(GL_UNPACK_ROW_LENGTH, static_cast<GLint>(bgr.step[0] / bgr.elemSize()));
  if (texture_size_ != bgr.size()) {
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, bgr.cols, bgr.rows, 0, GL_BGR, GL_UNSIGNED_BYTE, bgr.data);
    texture_size_ = bgr.size();
  } else {
    glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, bgr.cols, bgr.rows, GL_BGR, GL_UNSIGNED_BYTE, bgr.data);
  }
  glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);

  cv::Size target = framebuffer_size();
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glViewport(0, 0, target.width, target.height);
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);
  glClearColor(0.f, 0.f, 0.f, 1.f);
  glClear(GL_COLOR_BUFFER_BIT);
  // Letterbox: the largest rectangle of the frame's aspect that fits.
  double scale = std::min(double(target.width) / bgr.cols, double(target.height) / bgr.rows);
  int w = static_cast<int>(bgr.cols * scale), h = static_cast<int>(bgr.rows * scale);
  glViewport((target.width - w) / 2, (target.height - h) / 2, w, h);
  glUseProgram(program_);
  glActiveTexture(GL_TEXTURE0);
  glBindVertexArray(vao_);
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glBindVertexArray(0);
  glViewport(0, 0, target.width, target.height);
  gl::check_error("GlWindow::show");
}

void GlWindow::swap_buffers() { glfwSwapBuffers(window_); }

cv::Mat GlWindow::read_back_buffer() {
  make_current();
  const cv::Size size = framebuffer_size();
  cv::Mat bgr(size, CV_8UC3);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glReadBuffer(GL_BACK);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, size.width, size.height, GL_BGR, GL_UNSIGNED_BYTE, bgr.data);
  gl::check_error("GlWindow::read_back_buffer");
  cv::flip(bgr, bgr, 0);  // GL rows run bottom-up
  return bgr;
}

void GlWindow::set_title(const std::string& title) { glfwSetWindowTitle(window_, title.c_str()); }

cv::Size GlWindow::framebuffer_size() const {
  int w = 0, h = 0;
  glfwGetFramebufferSize(window_, &w, &h);
  return {w, h};
}

}  // namespace toonface
