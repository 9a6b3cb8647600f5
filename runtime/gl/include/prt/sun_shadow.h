// The sun's shadow map: the scene's depth seen from the sun, for the analytic sun's term
// (renderer.h set_sun) in place of the visibility reconstructed from the bake - the engine
// way: a hard shadow, as sharp as the map's texels, where order-N SH visibility only gives
// a soft one.
//
// One map fitted to the whole scene (no cascades): an orthographic view along -s whose
// square frame encloses the bounding sphere of the geometry, so the map holds every
// occluder whatever the camera, at a constant world size per texel (2 r / resolution). A
// 32-bit float depth texture with hardware depth comparison, read in the fragment shader
// by percentage-closer filtering over 3 x 3 bilinear taps (a 4 x 4 texel footprint).
// Acne is kept off by a slope-scaled depth offset while the map is drawn and by moving the
// looked-up point one and a half texels along the geometric normal.
#pragma once

#include <array>

namespace prt {

class SunShadowMap {
 public:
  // A GL context must be current, here and in the destructor. Resolution: 64..8192.
  explicit SunShadowMap(int resolution);
  ~SunShadowMap();
  SunShadowMap(const SunShadowMap&) = delete;
  SunShadowMap& operator=(const SunShadowMap&) = delete;

  // The frame for the sun towards `direction` (unit) and the scene's bounding sphere.
  void fit(const std::array<float, 3>& centre, float radius, const std::array<float, 3>& direction);
  // World -> the map's clip space, column-major (GL's convention).
  const float* light_matrix() const { return light_matrix_; }
  // How far the lookup moves along the geometric normal (world units).
  float normal_offset() const { return 1.5f * texel_size_; }
  int resolution() const { return resolution_; }
  unsigned framebuffer() const { return framebuffer_; }
  unsigned texture() const { return texture_; }

 private:
  int resolution_;
  unsigned framebuffer_ = 0, texture_ = 0;
  float light_matrix_[16] = {0};
  float texel_size_ = 0.0f;
};

}  // namespace prt
