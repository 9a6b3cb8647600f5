#include "prt_raytrace/embree_scene.h"

#include <cstring>
#include <stdexcept>

namespace prt::raytrace {
namespace {

const char* error_name(RTCError code) {
  switch (code) {
    case RTC_ERROR_NONE: return "none";
    case RTC_ERROR_UNKNOWN: return "unknown error";
    case RTC_ERROR_INVALID_ARGUMENT: return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION: return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY: return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU: return "unsupported CPU";
    case RTC_ERROR_CANCELLED: return "cancelled";
  }
  return "error";
}

}  // namespace

void EmbreeDevice::on_error(void* user, RTCError code, const char* message) {
  auto* self = static_cast<EmbreeDevice*>(user);
  std::lock_guard<std::mutex> lock(self->mutex_);
  if (self->first_error_.empty())
    self->first_error_ = std::string("Embree ") + error_name(code) + ": " + (message ? message : "");
}

EmbreeDevice::EmbreeDevice(const std::string& config) {
  device_ = rtcNewDevice(config.empty() ? nullptr : config.c_str());
  if (!device_) {
    const RTCError code = rtcGetDeviceError(nullptr);
    throw std::runtime_error(std::string("Embree device creation failed (") + error_name(code) + ") with config '" +
                             config + "'");
  }
  rtcSetDeviceErrorFunction(device_, &EmbreeDevice::on_error, this);
  // The baker's classification relies on back faces being hit (they occlude too).
  if (rtcGetDeviceProperty(device_, RTC_DEVICE_PROPERTY_BACKFACE_CULLING_ENABLED) != 0) {
    rtcReleaseDevice(device_);
    throw std::runtime_error("this Embree build culls back faces; the baker needs them (rebuild Embree without "
                             "EMBREE_BACKFACE_CULLING)");
  }
}

EmbreeDevice::~EmbreeDevice() {
  if (device_) rtcReleaseDevice(device_);
}

void EmbreeDevice::check(const char* during) const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!first_error_.empty()) throw std::runtime_error(first_error_ + " (during " + during + ")");
}

EmbreeScene::EmbreeScene(const EmbreeDevice& device, const TriangleMesh& mesh) {
  scene_ = rtcNewScene(device.get());
  // Robust traversal and intersection: without it rays slip through the shared edges of
  // separately modelled faces (tests/test_baker.py's closed room leaks). It costs ~25%.
  rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_HIGH);
  RTCGeometry geometry = rtcNewGeometry(device.get(), RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                               3 * sizeof(float), mesh.vertex_count));
  auto* triangles = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0,
                                                                   RTC_FORMAT_UINT3, 3 * sizeof(unsigned),
                                                                   mesh.triangle_count));
  if (vertices && triangles) {
    std::memcpy(vertices, mesh.positions, mesh.vertex_count * 3 * sizeof(float));
    std::memcpy(triangles, mesh.indices, mesh.triangle_count * 3 * sizeof(unsigned));
  }
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(scene_, geometry);
  rtcReleaseGeometry(geometry);
  rtcCommitScene(scene_);
  device.check("scene build");
}

EmbreeScene::~EmbreeScene() {
  if (scene_) rtcReleaseScene(scene_);
}

}  // namespace prt::raytrace
