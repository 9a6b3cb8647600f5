#include "prt/scene_view.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include "prt/bundle_format.h"

namespace prt {
namespace {

constexpr float kPi = 3.14159265358979f;

// Unit vector from the target towards the eye of an orbit (scene_view.h's convention).
std::array<float, 3> orbit_direction(float yaw, float pitch) {
  return {std::cos(pitch) * std::cos(yaw), std::sin(pitch), std::cos(pitch) * std::sin(yaw)};
}

bool finite_vector(const nlohmann::json& value, std::array<float, 3>* out) {
  if (!value.is_array() || value.size() != 3) return false;
  for (std::size_t i = 0; i < 3; ++i) {
    if (!value[i].is_number()) return false;
    const double v = value[i].get<double>();
    if (!std::isfinite(v) || std::abs(v) > 1e6) return false;
    (*out)[i] = float(v);
  }
  return true;
}

// The bundle's camera hint, or the reason there is none.
bool camera_hint(const BundleReader& reader, OrbitView* view) {
  ChunkView metadata;
  if (!reader.has(chunk::metadata)) {
    view->note = "no metadata";
    return false;
  }
  if (const BundleResult read = reader.chunk(chunk::metadata, &metadata); !read) {
    view->note = "metadata unreadable (" + read.message + ")";
    return false;
  }
  const nlohmann::json root = nlohmann::json::parse(metadata.data, metadata.data + metadata.size, nullptr, false);
  if (root.is_discarded() || !root.is_object()) {
    view->note = "metadata is not a JSON object";
    return false;
  }
  if (!root.contains("camera")) {
    view->note = "no camera in the metadata";
    return false;
  }
  const nlohmann::json& camera = root["camera"];
  std::array<float, 3> eye{}, target{};
  if (!camera.is_object() || !camera.contains("eye") || !camera.contains("target") ||
      !finite_vector(camera["eye"], &eye) || !finite_vector(camera["target"], &target)) {
    view->note = "camera eye/target are not three finite numbers each";
    return false;
  }
  double fov = 50.0;
  if (camera.contains("fov")) {
    if (!camera["fov"].is_number() || !(camera["fov"].get<double>() >= 5.0 && camera["fov"].get<double>() <= 170.0)) {
      view->note = "camera fov is not a number of degrees in 5..170";
      return false;
    }
    fov = camera["fov"].get<double>();
  }
  const float d[3] = {eye[0] - target[0], eye[1] - target[1], eye[2] - target[2]};
  const float distance = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  if (!(distance > 1e-4f)) {
    view->note = "camera eye and target coincide";
    return false;
  }
  view->target = target;
  view->distance = distance;
  view->pitch = std::asin(std::clamp(d[1] / distance, -1.0f, 1.0f));
  view->yaw = std::atan2(d[2], d[0]);
  view->vertical_fov_degrees = float(fov);
  view->source = "bundle camera";
  return true;
}

// The box around the finite vertex positions, seen from the default direction at the
// nearest distance where all eight corners fall inside 90% of both fields of view: a corner
// at (x, y) across the view and z' towards the camera, measured from the box centre, needs
// d >= z' + max(|x| / tan(h / 2), |y| / tan(v / 2)).
void frame_bounds(const BundleReader& reader, float aspect, OrbitView* view) {
  view->source = "framed bounds";
  ChunkView positions;
  if (!reader.has(chunk::positions) || !reader.chunk(chunk::positions, &positions) || positions.columns != 3)
    return;
  float low[3], high[3];
  std::fill(low, low + 3, std::numeric_limits<float>::infinity());
  std::fill(high, high + 3, -std::numeric_limits<float>::infinity());
  const float* p = positions.as<float>();
  for (std::uint64_t v = 0; v < positions.rows; ++v) {
    if (!std::isfinite(p[3 * v]) || !std::isfinite(p[3 * v + 1]) || !std::isfinite(p[3 * v + 2])) continue;
    for (int c = 0; c < 3; ++c) low[c] = std::min(low[c], p[3 * v + c]), high[c] = std::max(high[c], p[3 * v + c]);
  }
  if (!(low[0] <= high[0])) return;  // no finite vertex: keep the defaults
  for (int c = 0; c < 3; ++c) view->target[std::size_t(c)] = 0.5f * (low[c] + high[c]);
  // camera basis for the default yaw and pitch: back (towards the eye), right, up
  const std::array<float, 3> back = orbit_direction(view->yaw, view->pitch);
  float right[3] = {-back[2], 0.0f, back[0]};  // up (0, 1, 0) x back
  const float right_length = std::sqrt(right[0] * right[0] + right[2] * right[2]);
  right[0] /= right_length, right[2] /= right_length;
  const float up[3] = {back[1] * right[2] - back[2] * right[1], back[2] * right[0] - back[0] * right[2],
                       back[0] * right[1] - back[1] * right[0]};
  const float tan_vertical = 0.9f * std::tan(0.5f * view->vertical_fov_degrees * kPi / 180.0f);
  const float tan_horizontal = tan_vertical * std::max(aspect, 1e-3f);
  float distance = 1e-3f;
  for (int corner = 0; corner < 8; ++corner) {
    float offset[3];
    for (int c = 0; c < 3; ++c) offset[c] = ((corner >> c) & 1 ? high[c] : low[c]) - view->target[std::size_t(c)];
    const float x = offset[0] * right[0] + offset[1] * right[1] + offset[2] * right[2];
    const float y = offset[0] * up[0] + offset[1] * up[1] + offset[2] * up[2];
    const float z = offset[0] * back[0] + offset[1] * back[1] + offset[2] * back[2];
    distance = std::max(distance, z + std::max(std::abs(x) / tan_horizontal, std::abs(y) / tan_vertical));
  }
  view->distance = distance;
}

}  // namespace

OrbitView bundle_view(const BundleReader& reader, float aspect) {
  OrbitView view;
  if (!camera_hint(reader, &view)) frame_bounds(reader, aspect, &view);
  return view;
}

Camera orbit_camera(const OrbitView& view, float yaw, float pitch) {
  Camera camera;
  camera.target = view.target;
  const std::array<float, 3> back = orbit_direction(yaw, pitch);
  for (std::size_t a = 0; a < 3; ++a) camera.eye[a] = view.target[a] + view.distance * back[a];
  camera.vertical_fov_degrees = view.vertical_fov_degrees;
  camera.near_plane = std::max(0.01f, 0.01f * view.distance);
  camera.far_plane = 100.0f * view.distance;
  return camera;
}

}  // namespace prt
