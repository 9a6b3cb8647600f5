// Projection of spherical functions onto the SH basis of sh.h.
//
//     f_i = ∫ f(w) y_i(w) dw
//
// Two sources: scattered samples with caller-supplied quadrature weights, and lat-long
// (equirectangular) images.
//
// Lat-long convention. An H x W image covers polar angle t in [0, pi] top to bottom
// and azimuth p in [0, 2 pi) left to right: texel (row r, column c) is the cell
// t in [r pi / H, (r + 1) pi / H], p in [c 2 pi / W, (c + 1) 2 pi / W]. In the image's
// own frame (LatLongFrame::z_up) the direction is (sin t cos p, sin t sin p, cos t).
// LatLongFrame::y_up is the world frame of glTF (+Y up): world = (x, z, -y) of the
// image frame, so the top row is +Y, the left edge (p = 0) is +X and p = pi/2 is -Z.
//
// Exactness. The image is taken as piecewise constant over its texels, and every y_i
// is integrated exactly over every texel (the texel's exact solid angle
// dp (cos t0 - cos t1) is the i = 0 case). The integral separates: y_lm = polar(l, m)(t)
// azimuthal(m)(p), the azimuthal integral is closed form and the polar one is a
// trigonometric polynomial of degree <= order in t, integrated by Gauss-Legendre with
// enough nodes per row to be exact to rounding. Cost O(H W (2 order - 1) channels).
#pragma once

#include <cstddef>
#include <vector>

namespace prt {

enum class LatLongFrame { z_up, y_up };

// out (order^2 x channels, row-major) = sum_k weights[k] values[k, :] y(directions[k]).
void project_samples(int order, const double* directions, const double* values,
                     const double* weights, std::size_t count, int channels, double* out);

// image: height x width x channels, row-major, row 0 at t = 0.
// out: order^2 x channels, row-major.
void project_latlong(int order, const float* image, int height, int width, int channels,
                     LatLongFrame frame, double* out);
void project_latlong(int order, const double* image, int height, int width, int channels,
                     LatLongFrame frame, double* out);

// Exact solid angle of each row's texels (all texels of a row are equal):
// (2 pi / W) (cos(r pi / H) - cos((r + 1) pi / H)). Sums to 4 pi over the image.
std::vector<double> latlong_row_solid_angles(int height, int width);

// Direction of each texel centre, height x width x 3, in the given frame.
std::vector<double> latlong_directions(int height, int width, LatLongFrame frame);

}  // namespace prt
