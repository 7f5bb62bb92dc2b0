// Shader compilation and error checks for render/ (see gl.h).
#include "gl.h"

#include <stdexcept>
#include <vector>

namespace toonface::gl {

namespace {

std::string shader_log(GLuint shader) {
  GLint length = 0;
  glGetShaderiv(shader, GL_INFO_LOG_LENGTH, &length);
  std::vector<char> log(static_cast<size_t>(length > 1 ? length : 1), '\0');
  glGetShaderInfoLog(shader, static_cast<GLsizei>(log.size()), nullptr, log.data());
  return std::string(log.data());
}

GLuint compile(GLenum type, const char* source, const std::string& what) {
  GLuint shader = glCreateShader(type);
  glShaderSource(shader, 1, &source, nullptr);
  glCompileShader(shader);
  GLint ok = GL_FALSE;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    std::string log = shader_log(shader);
    glDeleteShader(shader);
    throw std::runtime_error(what + ": " + (type == GL_VERTEX_SHADER ? "vertex" : "fragment") +
                             " shader does not compile: " + log);
  }
  return shader;
}

}  // namespace

GLuint make_program(const char* vertex_source, const char* fragment_source, const std::string& what) {
  GLuint vs = compile(GL_VERTEX_SHADER, vertex_source, what);
  GLuint fs = 0;
  try {
    fs = compile(GL_FRAGMENT_SHADER, fragment_source, what);
  } catch (...) {
    glDeleteShader(vs);
    throw;
  }
  GLuint program = glCreateProgram();
  glAttachShader(program, vs);
  glAttachShader(program, fs);
  glLinkProgram(program);
  glDeleteShader(vs);
  glDeleteShader(fs);
  GLint ok = GL_FALSE;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (ok != GL_TRUE) {
    GLint length = 0;
    glGetProgramiv(program, GL_INFO_LOG_LENGTH, &length);
    std::vector<char> log(static_cast<size_t>(length > 1 ? length : 1), '\0');
    glGetProgramInfoLog(program, static_cast<GLsizei>(log.size()), nullptr, log.data());
    glDeleteProgram(program);
    throw std::runtime_error(what + ": shader program does not link: " + std::string(log.data()));
  }
  return program;
}

void check_error(const char* where) {
  GLenum error = glGetError();
  if (error == GL_NO_ERROR) return;
  while (glGetError() != GL_NO_ERROR) {
  }
  const char* name = error == GL_INVALID_ENUM                    ? "GL_INVALID_ENUM"
                     : error == GL_INVALID_VALUE                 ? "GL_INVALID_VALUE"
                     : error == GL_INVALID_OPERATION             ? "GL_INVALID_OPERATION"
                     : error == GL_OUT_OF_MEMORY                 ? "GL_OUT_OF_MEMORY"
                     : error == GL_INVALID_FRAMEBUFFER_OPERATION ? "GL_INVALID_FRAMEBUFFER_OPERATION"
                                                                 : "unknown GL error";
  throw std::runtime_error(std::string("OpenGL error in ") + where + ": " + name);
}

GLint uniform(GLuint program, const char* name) {
  GLint location = glGetUniformLocation(program, name);
  if (location < 0) throw std::runtime_error(std::string("shader has no uniform '") + name + "'");
  return location;
}

}  // namespace toonface::gl
