#include "prt/day_cycle.h"

#include <stdexcept>
#include <string>

namespace prt {

Matrix3 sun_alignment(const std::array<double, 3>& light_moment, const SkySettings& sky) {
  double sun[3];
  sun_direction(sky, sun);
  const double up[3] = {0.0, 1.0, 0.0};
  const double turn = sun[1] > 0.0 ? azimuth_turn(light_moment.data(), sun) : 0.0;
  return rotation_about_axis(up, turn);
}

DayCycle::DayCycle(const std::vector<LatLongImage>& probes, int order, const SkySettings& sky) : order_(order) {
  if (probes.size() != kDayCycleKeyCount)
    throw std::invalid_argument("day cycle: needs " + std::to_string(kDayCycleKeyCount) + " probes (one per key), got " +
                                std::to_string(probes.size()));
  for (std::size_t k = 0; k < kDayCycleKeyCount; ++k) {
    SkySettings at_key = sky;
    at_key.hour = kDayCycleKeys[k].hour;
    const std::vector<double> projected = project_probe(probes[k], order);
    std::vector<double> turned(projected.size());
    sh_rotation(sun_alignment(probe_light_moment(probes[k]), at_key), order).apply(projected.data(), 3, turned.data());
    hours_.push_back(kDayCycleKeys[k].hour);
    keys_.push_back(std::move(turned));
  }
}

std::vector<double> DayCycle::lighting(double hour) const {
  const std::vector<double> weights = day_blend_weights(hours_, hour);
  std::vector<double> blended(keys_[0].size(), 0.0);
  for (std::size_t k = 0; k < keys_.size(); ++k)
    for (std::size_t i = 0; i < blended.size(); ++i) blended[i] += weights[k] * keys_[k][i];
  return blended;
}

}  // namespace prt
