// Small vector helpers and the robust ray-origin offset of the baker.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>

namespace prt::raytrace {

struct Vec3 {
  float x = 0, y = 0, z = 0;
};

inline Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Vec3 operator*(Vec3 a, float s) { return {a.x * s, a.y * s, a.z * s}; }
inline float dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(Vec3 a, Vec3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
inline float length(Vec3 a) { return std::sqrt(dot(a, a)); }
inline Vec3 normalize(Vec3 a) {
  const float n = length(a);
  return n > 0 ? a * (1.0f / n) : Vec3{0, 0, 0};
}
inline Vec3 load3(const float* p) { return {p[0], p[1], p[2]}; }

// Orthonormal basis around a unit normal (Duff et al. 2017).
inline void tangent_frame(Vec3 n, Vec3* t, Vec3* b) {
  const float sign = std::copysign(1.0f, n.z);
  const float a = -1.0f / (sign + n.z);
  const float c = n.x * n.y * a;
  *t = {1.0f + sign * n.x * n.x * a, sign * c, -sign * n.x};
  *b = {c, sign + n.y * n.y * a, -n.y};
}

// Ray origin offset along the geometric normal that is robust at every scale:
// Waechter & Binder, "A Fast and Robust Method for Avoiding Self-Intersection", Ray
// Tracing Gems (2019), chapter 6. Far from the origin the point moves by a fixed number
// of float ULPs (scaled by the normal), near it by a small absolute amount.
// bias_scale multiplies both.
inline Vec3 offset_ray_origin(Vec3 p, Vec3 n, float bias_scale) {
  const float origin = 1.0f / 32.0f, float_scale = 1.0f / 65536.0f * bias_scale, int_scale = 256.0f * bias_scale;
  auto shift = [&](float value, float normal) {
    const std::int32_t offset = std::int32_t(int_scale * normal);
    std::int32_t bits;
    std::memcpy(&bits, &value, 4);
    bits += value < 0 ? -offset : offset;
    float shifted;
    std::memcpy(&shifted, &bits, 4);
    return std::fabs(value) < origin ? value + float_scale * normal : shifted;
  };
  return {shift(p.x, n.x), shift(p.y, n.y), shift(p.z, n.z)};
}

}  // namespace prt::raytrace
