#pragma once
// Private: the OpenGL 3.3 core API and small helpers shared by render/'s sources.
//
// No loader: Debian's libOpenGL.so (libglvnd) exports every core entry point and dispatches to the
// context current on this thread (EGL or GLX), so we declare the prototypes and call them directly.
#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES 1
#endif
#include <GL/glcorearb.h>

#include <string>

namespace toonface::gl {

/// \brief Compiles and links a vertex + fragment program.
/// \throw std::runtime_error with the driver's log naming \p what when compiling or linking fails.
GLuint make_program(const char* vertex_source, const char* fragment_source, const std::string& what);

/// \brief Throws std::runtime_error naming \p where and the GL error code if glGetError() reports one.
void check_error(const char* where);

/// \brief A uniform's location; \throw std::runtime_error if the program has no such active uniform.
GLint uniform(GLuint program, const char* name);

}  // namespace toonface::gl
