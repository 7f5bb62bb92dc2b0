// A headless OpenGL context: EGL on Mesa's surfaceless platform, no X server.
#include <render/gl_context.h>

#include "gl.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <stdexcept>
#include <string>

namespace toonface {

namespace {

std::string egl_error_name(EGLint error) {
  switch (error) {
    case EGL_SUCCESS:
      return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED:
      return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS:
      return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC:
      return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE:
      return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG:
      return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT:
      return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY:
      return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH:
      return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER:
      return "EGL_BAD_PARAMETER";
    default:
      return "EGL error " + std::to_string(error);
  }
}

[[noreturn]] void fail(const GlVersion& version, const std::string& why) {
  throw std::runtime_error("cannot create a headless OpenGL " + std::to_string(version.major) + "." +
                           std::to_string(version.minor) + " core context: " + why);
}

// Mesa's surfaceless platform first (works without X or a GPU), else whatever EGL's default is.
EGLDisplay open_display(std::string* platform) {
  const char* client_extensions = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (client_extensions &&
      std::string(client_extensions).find("EGL_MESA_platform_surfaceless") != std::string::npos) {
    auto get_platform_display =
        reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (get_platform_display) {
      EGLDisplay display = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
      if (display != EGL_NO_DISPLAY && eglInitialize(display, nullptr, nullptr)) {
        *platform = "EGL surfaceless";
        return display;
      }
    }
  }
  EGLDisplay display = eglGetDisplay(EGL_DEFAULT_DISPLAY);
  if (display != EGL_NO_DISPLAY && eglInitialize(display, nullptr, nullptr)) {
    *platform = "EGL default display";
    return display;
  }
  return EGL_NO_DISPLAY;
}

}  // namespace

HeadlessGlContext::HeadlessGlContext(GlVersion version) {
  std::string platform;
  EGLDisplay display = open_display(&platform);
  if (display == EGL_NO_DISPLAY)
    fail(version, "no EGL display initialises (" + egl_error_name(eglGetError()) +
                      "); is Mesa's EGL installed (Debian: libegl-mesa0 libgl1-mesa-dri)?");
  display_ = display;
  if (!eglBindAPI(EGL_OPENGL_API)) {
    fail(version, "EGL has no desktop OpenGL API (" + egl_error_name(eglGetError()) + ")");
  }
  const EGLint attributes[] = {EGL_CONTEXT_MAJOR_VERSION,
                               version.major,
                               EGL_CONTEXT_MINOR_VERSION,
                               version.minor,
                               EGL_CONTEXT_OPENGL_PROFILE_MASK,
                               EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                               EGL_NONE};
  // No config and no surface: renderers draw into framebuffer objects (EGL_KHR_no_config_context,
  // EGL_KHR_surfaceless_context, both in Mesa).
  EGLContext context = eglCreateContext(display, EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, attributes);
  if (context == EGL_NO_CONTEXT) {
    std::string error = egl_error_name(eglGetError());
    fail(version, "the driver refuses the context (" + error + ")");
  }
  context_ = context;
  if (!eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context)) {
    std::string error = egl_error_name(eglGetError());
    eglDestroyContext(display, context);
    fail(version, "cannot make it current without a surface (" + error + ")");
  }
  auto text = [](GLenum name) {
    const GLubyte* s = glGetString(name);
    return s ? std::string(reinterpret_cast<const char*>(s)) : std::string("?");
  };
  description_ = platform + ": " + text(GL_RENDERER) + ", OpenGL " + text(GL_VERSION);
}

HeadlessGlContext::~HeadlessGlContext() {
  auto display = static_cast<EGLDisplay>(display_);
  if (eglGetCurrentContext() == static_cast<EGLContext>(context_))
    eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  eglDestroyContext(display, static_cast<EGLContext>(context_));
  // No eglTerminate: the display is shared by every context of the process, and terminating it
  // would pull it from under another HeadlessGlContext still alive.
}

void HeadlessGlContext::make_current() {
  if (eglGetCurrentContext() == static_cast<EGLContext>(context_)) return;
  if (!eglMakeCurrent(static_cast<EGLDisplay>(display_), EGL_NO_SURFACE, EGL_NO_SURFACE,
                      static_cast<EGLContext>(context_)))
    throw std::runtime_error("cannot make the headless OpenGL context current (" +
                             egl_error_name(eglGetError()) + ")");
}

}  // namespace toonface
