#include "prt/sun_shadow.h"

#include <glad/gl.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace prt {

SunShadowMap::SunShadowMap(int resolution) : resolution_(resolution) {
  if (resolution < 64 || resolution > 8192)
    throw std::invalid_argument("the sun's shadow map must be 64..8192 texels per side, got " + std::to_string(resolution));
  glCreateTextures(GL_TEXTURE_2D, 1, &texture_);
  glTextureStorage2D(texture_, 1, GL_DEPTH_COMPONENT32F, resolution, resolution);
  // sampler2DShadow: compare with the reference depth, bilinear over the four results
  glTextureParameteri(texture_, GL_TEXTURE_COMPARE_MODE, GL_COMPARE_REF_TO_TEXTURE);
  glTextureParameteri(texture_, GL_TEXTURE_COMPARE_FUNC, GL_LEQUAL);
  glTextureParameteri(texture_, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTextureParameteri(texture_, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  // outside the map: nothing occludes (the frame encloses the scene, so only far geometry lands there)
  glTextureParameteri(texture_, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_BORDER);
  glTextureParameteri(texture_, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_BORDER);
  const float border[4] = {1, 1, 1, 1};
  glTextureParameterfv(texture_, GL_TEXTURE_BORDER_COLOR, border);
  glCreateFramebuffers(1, &framebuffer_);
  glNamedFramebufferTexture(framebuffer_, GL_DEPTH_ATTACHMENT, texture_, 0);
  glNamedFramebufferDrawBuffer(framebuffer_, GL_NONE);
  glNamedFramebufferReadBuffer(framebuffer_, GL_NONE);
  if (glCheckNamedFramebufferStatus(framebuffer_, GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    throw std::runtime_error("the sun's shadow-map framebuffer is not complete");
}

SunShadowMap::~SunShadowMap() {
  glDeleteFramebuffers(1, &framebuffer_);
  glDeleteTextures(1, &texture_);
}

// View: eye at centre + 2 r s looking at the centre, up any axis not along s; projection:
// orthographic, x and y in [-r, r], depth from r to 3 r in front of the eye (the sphere).
void SunShadowMap::fit(const std::array<float, 3>& centre, float radius, const std::array<float, 3>& direction) {
  const float r = std::max(radius, 1e-4f);
  const float* s = direction.data();
  const float helper[3] = {std::abs(s[1]) < 0.99f ? 0.0f : 1.0f, std::abs(s[1]) < 0.99f ? 1.0f : 0.0f, 0.0f};
  // camera basis: back = s (from the centre towards the eye), right = helper x back, up = back x right
  float right[3] = {helper[1] * s[2] - helper[2] * s[1], helper[2] * s[0] - helper[0] * s[2],
                    helper[0] * s[1] - helper[1] * s[0]};
  const float length = std::sqrt(right[0] * right[0] + right[1] * right[1] + right[2] * right[2]);
  for (float& value : right) value /= length;
  const float up[3] = {s[1] * right[2] - s[2] * right[1], s[2] * right[0] - s[0] * right[2],
                       s[0] * right[1] - s[1] * right[0]};
  const float eye[3] = {centre[0] + 2 * r * s[0], centre[1] + 2 * r * s[1], centre[2] + 2 * r * s[2]};
  auto dot = [](const float* a, const float* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; };
  // clip = P V x with V rows (right, up, back) and the eye's offsets; P maps x, y by 1/r
  // and view depth -z in [r, 3r] to [-1, 1]
  const float near_plane = r, far_plane = 3 * r;
  const float a = -2.0f / (far_plane - near_plane), b = -(far_plane + near_plane) / (far_plane - near_plane);
  const float rows[3][4] = {{right[0] / r, right[1] / r, right[2] / r, -dot(right, eye) / r},
                            {up[0] / r, up[1] / r, up[2] / r, -dot(up, eye) / r},
                            {a * s[0], a * s[1], a * s[2], -a * dot(s, eye) + b}};
  for (int column = 0; column < 4; ++column) {
    for (int row = 0; row < 3; ++row) light_matrix_[column * 4 + row] = rows[row][column];
    light_matrix_[column * 4 + 3] = column == 3 ? 1.0f : 0.0f;
  }
  texel_size_ = 2 * r / float(resolution_);
}

}  // namespace prt
