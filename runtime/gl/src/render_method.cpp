#include "prt/render_method.h"

namespace prt {

const char* render_method_name(RenderMethod method) {
  for (const RenderMethodName& entry : kRenderMethods)
    if (entry.method == method) return entry.name;
  return "unknown";
}

std::optional<RenderMethod> parse_render_method(std::string_view name) {
  for (const RenderMethodName& entry : kRenderMethods)
    if (name == entry.name) return entry.method;
  return std::nullopt;
}

std::string render_method_names() {
  std::string names;
  for (const RenderMethodName& entry : kRenderMethods) {
    if (!names.empty()) names += ", ";
    names += entry.name;
  }
  return names;
}

std::string render_method_glsl_defines() {
  std::string defines;
  for (const RenderMethodName& entry : kRenderMethods)
    defines += std::string("#define ") + entry.define + " " + std::to_string(int(entry.method)) + "\n";
  return defines + "#define METHOD_CPCA " + std::to_string(kCpcaSetShaderCode) + "\n";
}

}  // namespace prt
