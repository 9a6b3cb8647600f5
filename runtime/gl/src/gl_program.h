// GLSL programs of the renderer and the environment background: compiled and linked from
// sources that start with their #version line, with `defines` inserted right after it.
#pragma once

#include <string>

namespace prt {

// Throws std::runtime_error with the GL's log, naming `what`, when a stage does not compile
// or the program does not link.
unsigned link_program(const char* vertex_source, const char* fragment_source, const std::string& defines,
                      const char* what);

}  // namespace prt
