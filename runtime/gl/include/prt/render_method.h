// What the renderer draws (renderer.h): ours (raw), ours-PCA, the baselines, and the debug
// outputs the CPU references read back. The enum's values are the fragment shader's codes:
// render_method_glsl_defines() turns this one table into the shader's METHOD_* defines, so
// C++ and GLSL cannot disagree.
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace prt {

enum class RenderMethod : int {
  raw = 0,                // ours: I = albedo/pi Σ_i v_i(uv1) LH_i(n)
  pca = 1,                // ours-PCA: c_m = M_L^T b_m per frame, evaluated with h(n)
  unshadowed = 2,         // baseline: order-3 irradiance with the normal maps, no visibility
  ambient_occlusion = 3,  // baseline: AO(uv1) x unshadowed
  classic_prt = 4,        // baseline: raw visibility with the geometric normal
  unoccluded = 5,         // ours with visibility 1: I = albedo/pi sqrt(4 pi) LH_0(n) (a "none" set's shading)
  per_mesh = 6,           // ours, each submesh as its representation set stores it (raw, PCA or none; format 1.2)
  uv0 = 10,               // debug outputs from here on
  uv1 = 11,
  normal = 12,
  tangent = 13,
  shading_normal = 14,
  material = 15,
  position = 16,
  albedo = 17,
  face_normal = 18,
};

// Not a method of its own: per_mesh draws a CPCA set's submeshes with this shader code
// (render_method_glsl_defines adds it as METHOD_CPCA).
inline constexpr int kCpcaSetShaderCode = 7;

struct RenderMethodName {
  RenderMethod method;
  const char* name;    // as the Python binding and prt-demo spell it
  const char* define;  // the shader's macro
};

// Every method, in the order above.
inline constexpr RenderMethodName kRenderMethods[] = {
    {RenderMethod::raw, "raw", "METHOD_RAW"},
    {RenderMethod::pca, "pca", "METHOD_PCA"},
    {RenderMethod::unshadowed, "unshadowed", "METHOD_UNSHADOWED"},
    {RenderMethod::ambient_occlusion, "ambient_occlusion", "METHOD_AMBIENT_OCCLUSION"},
    {RenderMethod::classic_prt, "classic_prt", "METHOD_CLASSIC_PRT"},
    {RenderMethod::unoccluded, "unoccluded", "METHOD_UNOCCLUDED"},
    {RenderMethod::per_mesh, "per_mesh", "METHOD_PER_MESH"},
    {RenderMethod::uv0, "uv0", "METHOD_UV0"},
    {RenderMethod::uv1, "uv1", "METHOD_UV1"},
    {RenderMethod::normal, "normal", "METHOD_NORMAL"},
    {RenderMethod::tangent, "tangent", "METHOD_TANGENT"},
    {RenderMethod::shading_normal, "shading_normal", "METHOD_SHADING_NORMAL"},
    {RenderMethod::material, "material", "METHOD_MATERIAL"},
    {RenderMethod::position, "position", "METHOD_POSITION"},
    {RenderMethod::albedo, "albedo", "METHOD_ALBEDO"},
    {RenderMethod::face_normal, "face_normal", "METHOD_FACE_NORMAL"},
};

const char* render_method_name(RenderMethod method);
std::optional<RenderMethod> parse_render_method(std::string_view name);
// "raw, pca, ..." for error messages.
std::string render_method_names();
// "#define METHOD_RAW 0\n..." for the fragment shader, inserted after its #version line.
std::string render_method_glsl_defines();

}  // namespace prt
