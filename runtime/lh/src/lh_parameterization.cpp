#include "prt/lh_parameterization.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace prt {
namespace {

constexpr float kQuarterPi = 0.78539816339744830962f;
constexpr float kPi = 4.0f * kQuarterPi;

// The cube map's face axes: major axis a and the two in-face axes (u, v) in cyclic order.
constexpr int kCubeAxis[6] = {0, 0, 1, 1, 2, 2};
constexpr float kCubeSign[6] = {1, -1, 1, -1, 1, -1};

// Shirley & Chiu concentric square [-1, 1]^2 -> unit disc, and its inverse.
void square_to_disc(float sx, float sy, float* dx, float* dy) {
  if (sx == 0.0f && sy == 0.0f) {
    *dx = *dy = 0.0f;
    return;
  }
  float r, phi;
  if (std::fabs(sx) > std::fabs(sy)) {
    r = sx;
    phi = kQuarterPi * (sy / sx);
  } else {
    r = sy;
    phi = 2.0f * kQuarterPi - kQuarterPi * (sx / sy);
  }
  *dx = r * std::cos(phi);
  *dy = r * std::sin(phi);
}

void disc_to_square(float dx, float dy, float* sx, float* sy) {
  const float r = std::sqrt(dx * dx + dy * dy);
  if (r == 0.0f) {
    *sx = *sy = 0.0f;
    return;
  }
  float phi = std::atan2(dy, dx);  // (-pi, pi]
  if (phi < -kQuarterPi) phi += 8.0f * kQuarterPi;  // [-pi/4, 7pi/4)
  if (phi < kQuarterPi) {
    *sx = r;
    *sy = phi / kQuarterPi * r;
  } else if (phi < 3.0f * kQuarterPi) {
    *sy = r;
    *sx = -(phi - 2.0f * kQuarterPi) / kQuarterPi * r;
  } else if (phi < 5.0f * kQuarterPi) {
    *sx = -r;
    *sy = -(phi - 4.0f * kQuarterPi) / kQuarterPi * r;
  } else {
    *sy = -r;
    *sx = (phi - 6.0f * kQuarterPi) / kQuarterPi * r;
  }
}

float grid_to_square(int i, int resolution) { return 2.0f * float(i) / float(resolution - 1) - 1.0f; }
float square_to_grid(float s, int resolution) {
  return std::min(std::max((s + 1.0f) * 0.5f * float(resolution - 1), 0.0f), float(resolution - 1));
}

void normalize(float* d) {
  const float n = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  d[0] /= n;
  d[1] /= n;
  d[2] /= n;
}

}  // namespace

LhLayout make_lh_layout(LhParameterization parameterization, int resolution) {
  if (resolution < 2 || resolution > 1024)
    throw std::invalid_argument("LH table resolution must be 2..1024 texels per tile side");
  LhLayout layout;
  layout.parameterization = parameterization;
  layout.resolution = resolution;
  switch (parameterization) {
    case LhParameterization::dual_paraboloid:
    case LhParameterization::latitude_longitude:
      layout.width = 2 * resolution;
      layout.height = resolution;
      break;
    case LhParameterization::octahedral:
      layout.width = layout.height = resolution;
      break;
    case LhParameterization::cube_map:
      layout.width = 3 * resolution;
      layout.height = 2 * resolution;
      break;
  }
  return layout;
}

const char* lh_parameterization_name(LhParameterization parameterization) {
  switch (parameterization) {
    case LhParameterization::dual_paraboloid: return "dual_paraboloid";
    case LhParameterization::octahedral: return "octahedral";
    case LhParameterization::cube_map: return "cube_map";
    case LhParameterization::latitude_longitude: return "latitude_longitude";
  }
  return "unknown";
}

std::optional<LhParameterization> parse_lh_parameterization(std::string_view name) {
  for (LhParameterization p : {LhParameterization::dual_paraboloid, LhParameterization::octahedral,
                               LhParameterization::cube_map, LhParameterization::latitude_longitude})
    if (name == lh_parameterization_name(p)) return p;
  return std::nullopt;
}

std::vector<float> lh_texel_directions(const LhLayout& layout) {
  std::vector<float> directions(layout.texel_count() * 3);
  const int r = layout.resolution;
  for (int y = 0; y < layout.height; ++y)
    for (int x = 0; x < layout.width; ++x) {
      float* d = &directions[(std::size_t(y) * layout.width + x) * 3];
      if (layout.parameterization == LhParameterization::dual_paraboloid) {
        const int tile = x / r;
        float a, b;
        square_to_disc(grid_to_square(x % r, r), grid_to_square(y, r), &a, &b);
        const float r2 = std::min(a * a + b * b, 1.0f);
        d[0] = 2.0f * a;
        d[1] = (tile == 0 ? 1.0f : -1.0f) * (1.0f - r2);
        d[2] = 2.0f * b;
      } else if (layout.parameterization == LhParameterization::cube_map) {
        const int face = (y / r) * 3 + x / r, axis = kCubeAxis[face];
        d[axis] = kCubeSign[face];
        d[(axis + 1) % 3] = grid_to_square(x % r, r);
        d[(axis + 2) % 3] = grid_to_square(y % r, r);
      } else if (layout.parameterization == LhParameterization::latitude_longitude) {
        const float phi = 2.0f * kPi * float(x) / float(layout.width - 1), theta = kPi * float(y) / float(r - 1);
        d[0] = std::sin(theta) * std::cos(phi);
        d[1] = std::cos(theta);
        d[2] = std::sin(theta) * std::sin(phi);
      } else {
        const float u = grid_to_square(x, r), v = grid_to_square(y, r);
        d[0] = u;
        d[2] = v;
        d[1] = 1.0f - std::fabs(u) - std::fabs(v);
        if (d[1] < 0.0f) {  // lower half: fold the corners back
          const float fx = (1.0f - std::fabs(v)) * (u >= 0.0f ? 1.0f : -1.0f);
          const float fz = (1.0f - std::fabs(u)) * (v >= 0.0f ? 1.0f : -1.0f);
          d[0] = fx;
          d[2] = fz;
        }
      }
      normalize(d);
    }
  return directions;
}

void lh_lookup_coordinates(const LhLayout& layout, const float direction[3], float* x, float* y) {
  const int r = layout.resolution;
  if (layout.parameterization == LhParameterization::dual_paraboloid) {
    const bool upper = direction[1] >= 0.0f;
    const float scale = 1.0f / (1.0f + std::fabs(direction[1]));
    float sx, sy;
    disc_to_square(direction[0] * scale, direction[2] * scale, &sx, &sy);
    *x = square_to_grid(sx, r) + (upper ? 0.0f : float(r));
    *y = square_to_grid(sy, r);
  } else if (layout.parameterization == LhParameterization::cube_map) {
    const float ax = std::fabs(direction[0]), ay = std::fabs(direction[1]), az = std::fabs(direction[2]);
    const int axis = ax >= ay && ax >= az ? 0 : (ay >= az ? 1 : 2);
    const int face = 2 * axis + (direction[axis] < 0.0f ? 1 : 0);
    const float major = std::fabs(direction[axis]);
    *x = square_to_grid(direction[(axis + 1) % 3] / major, r) + float((face % 3) * r);
    *y = square_to_grid(direction[(axis + 2) % 3] / major, r) + float((face / 3) * r);
  } else if (layout.parameterization == LhParameterization::latitude_longitude) {
    float phi = std::atan2(direction[2], direction[0]);
    if (phi < 0.0f) phi += 2.0f * kPi;
    const float theta = std::acos(std::min(std::max(direction[1], -1.0f), 1.0f));
    *x = std::min(phi / (2.0f * kPi), 1.0f) * float(layout.width - 1);
    *y = theta / kPi * float(r - 1);
  } else {
    const float l1 = std::fabs(direction[0]) + std::fabs(direction[1]) + std::fabs(direction[2]);
    float u = direction[0] / l1, v = direction[2] / l1;
    if (direction[1] < 0.0f) {
      const float fu = (1.0f - std::fabs(v)) * (u >= 0.0f ? 1.0f : -1.0f);
      const float fv = (1.0f - std::fabs(u)) * (v >= 0.0f ? 1.0f : -1.0f);
      u = fu;
      v = fv;
    }
    *x = square_to_grid(u, r);
    *y = square_to_grid(v, r);
  }
}

}  // namespace prt
