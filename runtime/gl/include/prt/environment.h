// The environment drawn behind the scene: a lat-long radiance image (the sky, or a probe)
// looked up by each pixel's view direction, and the analytic sun's disc where the view
// meets it - what a game shows around its lit scene, so that a change of hour reads as it
// would there. Linear radiance, like the scene; tone mapping comes after (render.py).
//
// The image is in the y_up frame of docs/sh-conventions.md: row 0 at the zenith, u along
// the azimuth as prt.latlong_directions gives it; bilinear, repeating in u.
#pragma once

#include <array>

namespace prt {

class EnvironmentBackground {
 public:
  // A GL context must be current. `rgb`: height x width x 3 floats, width = 2 height.
  EnvironmentBackground(const float* rgb, int width, int height);
  ~EnvironmentBackground();
  EnvironmentBackground(const EnvironmentBackground&) = delete;
  EnvironmentBackground& operator=(const EnvironmentBackground&) = delete;

  // Fills every pixel the depth buffer leaves at the far plane. `inverse_view_projection`:
  // clip -> world, column-major; `eye`: the camera's position. `sun_radiance` 0: no disc.
  void draw(const float* inverse_view_projection, const std::array<float, 3>& eye,
            const std::array<float, 3>& sun_direction, const std::array<float, 3>& sun_radiance,
            float sun_cosine_radius) const;

 private:
  unsigned texture_ = 0, program_ = 0, vertex_array_ = 0;
};

}  // namespace prt
