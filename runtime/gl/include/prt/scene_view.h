// Where a viewer of a bundle looks (prt-demo, prt-contact-sheet): the bundle's camera hint
// or, without a usable one, a view that frames the geometry. Held as an orbit about the
// target so the demo's window can turn it.
//
// The hint is the metadata chunk's "camera" object ({"eye": [x, y, z], "target": [x, y, z],
// "fov": degrees}), which the cooker writes from a manifest's [camera] table
// (docs/cooker.md). Metadata that is not JSON, or a camera with missing, non-finite or
// out-of-range fields, is reported in `note` and the bounds framing is used instead.
#pragma once

#include <array>
#include <string>

#include "prt/bundle_reader.h"
#include "prt/renderer.h"

namespace prt {

struct OrbitView {
  std::array<float, 3> target{0, 0, 0};
  // eye = target + distance (cos pitch cos yaw, sin pitch, cos pitch sin yaw)
  float yaw = 0.8f, pitch = 0.35f, distance = 6.0f;
  float vertical_fov_degrees = 50.0f;
  std::string source;  // "bundle camera" or "framed bounds"
  std::string note;    // why the bundle's camera was not used, when it was not
};

// `aspect` (width / height) sets the horizontal field of view the framing fits into.
OrbitView bundle_view(const BundleReader& reader, float aspect);

// The camera of `view` turned to (yaw, pitch); near and far planes follow the distance.
Camera orbit_camera(const OrbitView& view, float yaw, float pitch);

}  // namespace prt
