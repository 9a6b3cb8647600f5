#include "gl_program.h"

#include <glad/gl.h>

#include <cstring>
#include <stdexcept>

namespace prt {
namespace {

unsigned compile(GLenum stage, const char* source, const std::string& defines, const char* what) {
  const char* body = std::strchr(source, '\n');
  body = body ? body + 1 : source + std::strlen(source);
  const std::string version(source, std::size_t(body - source));
  const char* parts[] = {version.c_str(), defines.c_str(), body};
  const unsigned shader = glCreateShader(stage);
  glShaderSource(shader, 3, parts, nullptr);
  glCompileShader(shader);
  GLint ok = 0;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[4096];
    glGetShaderInfoLog(shader, sizeof(log), nullptr, log);
    glDeleteShader(shader);
    throw std::runtime_error(std::string(what) + ": shader compilation failed: " + log);
  }
  return shader;
}

}  // namespace

unsigned link_program(const char* vertex_source, const char* fragment_source, const std::string& defines,
                      const char* what) {
  const unsigned vs = compile(GL_VERTEX_SHADER, vertex_source, defines, what);
  unsigned fs = 0;
  try {
    fs = compile(GL_FRAGMENT_SHADER, fragment_source, defines, what);
  } catch (...) {
    glDeleteShader(vs);
    throw;
  }
  const unsigned program = glCreateProgram();
  glAttachShader(program, vs);
  glAttachShader(program, fs);
  glLinkProgram(program);
  glDeleteShader(vs);
  glDeleteShader(fs);
  GLint linked = 0;
  glGetProgramiv(program, GL_LINK_STATUS, &linked);
  if (!linked) {
    char log[4096];
    glGetProgramInfoLog(program, sizeof(log), nullptr, log);
    glDeleteProgram(program);
    throw std::runtime_error(std::string(what) + ": shader link failed: " + log);
  }
  return program;
}

}  // namespace prt
