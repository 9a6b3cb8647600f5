// The probe day cycle, the one definition prt-demo and prt-contact-sheet share: six real
// probes keyed by solar time (kDayCycleKeys), each turned about +Y so that its light (its
// luminance moment, probe.h) comes from the sky's sun azimuth at its key hour (sky.h; at
// night, with the sun below the horizon, the probe is left as it is), then blended
// linearly between the two keys around the hour, wrapping past midnight
// (day_blend_weights). SH lighting is linear, so the blend of the probes' SH is the SH of
// the blended probes.
#pragma once

#include <array>
#include <vector>

#include "prt/probe.h"
#include "prt/sh_rotation.h"
#include "prt/sky.h"

namespace prt {

struct DayCycleKey {
  double hour;        // solar time of the key
  const char* probe;  // the probe's file stem (assets/probes/<probe>.exr)
};

inline constexpr DayCycleKey kDayCycleKeys[] = {
    {6.5, "sunrise"}, {10.0, "courtyard"}, {13.0, "city"}, {16.0, "forest"}, {18.5, "sunset"}, {22.0, "night"},
};
inline constexpr std::size_t kDayCycleKeyCount = sizeof(kDayCycleKeys) / sizeof(kDayCycleKeys[0]);

// The turn about +Y that brings the horizontal part of `light_moment` to the azimuth of the
// sun of `sky` (at sky.hour); the identity while the sun is below the horizon.
Matrix3 sun_alignment(const std::array<double, 3>& light_moment, const SkySettings& sky);

class DayCycle {
 public:
  // `probes`: one image per key, in kDayCycleKeys order. `sky` gives the day of year and the
  // latitude of the sun used for the alignment (its hour is ignored). Throws
  // std::invalid_argument unless there is one probe per key.
  DayCycle(const std::vector<LatLongImage>& probes, int order, const SkySettings& sky);

  int order() const { return order_; }
  // RGB SH (order^2 x 3, row-major) at solar time `hour`.
  std::vector<double> lighting(double hour) const;
  // The aligned SH of key k (order^2 x 3).
  const std::vector<double>& key_lighting(std::size_t k) const { return keys_.at(k); }

 private:
  int order_;
  std::vector<double> hours_;
  std::vector<std::vector<double>> keys_;
};

}  // namespace prt
