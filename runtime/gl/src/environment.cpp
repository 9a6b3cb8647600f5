#include "prt/environment.h"

#include <glad/gl.h>

#include "gl_program.h"

#include <stdexcept>
#include <string>

namespace prt {
namespace {

// A full-screen triangle at the far plane (no vertex buffer: from gl_VertexID); the
// fragment's world direction is inverse(view_projection) of its clip point, less the eye.
constexpr const char* kVertex = R"glsl(#version 450 core
out vec4 clip;
void main() {
  vec2 corner = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2)) * 2.0 - 1.0;
  clip = vec4(corner, 1.0, 1.0);
  gl_Position = clip;
}
)glsl";

constexpr const char* kFragment = R"glsl(#version 450 core
in vec4 clip;
layout(location = 0) out vec4 radiance;
layout(binding = 0) uniform sampler2D environment;
uniform mat4 inverse_view_projection;
uniform vec3 eye;
uniform vec3 sun_direction;
uniform vec3 sun_radiance;
uniform float sun_cosine_radius;
const float PI = 3.14159265358979323846;
void main() {
  vec4 far_point = inverse_view_projection * clip;
  vec3 d = normalize(far_point.xyz / far_point.w - eye);
  // the inverse of prt.latlong_directions: theta from +Y, phi about it from +X towards -Z
  float theta = acos(clamp(d.y, -1.0, 1.0));
  float phi = atan(-d.z, d.x);
  vec2 uv = vec2(fract(phi / (2.0 * PI)), theta / PI);
  vec3 colour = texture(environment, uv).rgb;
  if (dot(d, sun_direction) >= sun_cosine_radius) colour += sun_radiance;
  radiance = vec4(colour, 0.0);  // alpha 0: not the scene (the debug passes' coverage test)
}
)glsl";

}  // namespace

EnvironmentBackground::EnvironmentBackground(const float* rgb, int width, int height) {
  if (width < 2 || height < 1 || width != 2 * height || width > 16384)
    throw std::invalid_argument("the environment must be a lat-long image twice as wide as high (2..16384 wide), got " +
                                std::to_string(width) + "x" + std::to_string(height));
  glCreateTextures(GL_TEXTURE_2D, 1, &texture_);
  glTextureStorage2D(texture_, 1, GL_RGB32F, width, height);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTextureSubImage2D(texture_, 0, 0, 0, width, height, GL_RGB, GL_FLOAT, rgb);
  glTextureParameteri(texture_, GL_TEXTURE_WRAP_S, GL_REPEAT);
  glTextureParameteri(texture_, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  glTextureParameteri(texture_, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTextureParameteri(texture_, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  program_ = link_program(kVertex, kFragment, "", "the environment background");
  glCreateVertexArrays(1, &vertex_array_);
}

EnvironmentBackground::~EnvironmentBackground() {
  glDeleteVertexArrays(1, &vertex_array_);
  glDeleteProgram(program_);
  glDeleteTextures(1, &texture_);
}

void EnvironmentBackground::draw(const float* inverse_view_projection, const std::array<float, 3>& eye,
                                 const std::array<float, 3>& sun_direction, const std::array<float, 3>& sun_radiance,
                                 float sun_cosine_radius) const {
  glUseProgram(program_);
  glBindVertexArray(vertex_array_);
  glBindTextureUnit(0, texture_);
  glUniformMatrix4fv(glGetUniformLocation(program_, "inverse_view_projection"), 1, GL_FALSE, inverse_view_projection);
  glUniform3fv(glGetUniformLocation(program_, "eye"), 1, eye.data());
  glUniform3fv(glGetUniformLocation(program_, "sun_direction"), 1, sun_direction.data());
  glUniform3fv(glGetUniformLocation(program_, "sun_radiance"), 1, sun_radiance.data());
  glUniform1f(glGetUniformLocation(program_, "sun_cosine_radius"), sun_cosine_radius);
  glDepthFunc(GL_LEQUAL);  // the far plane passes where nothing was drawn
  glDepthMask(GL_FALSE);
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glDepthMask(GL_TRUE);
  glDepthFunc(GL_LESS);
}

}  // namespace prt
