// Embree 3 device and scene for the baker, one small function per phase as in Embree's
// tutorials: the device with its error callback set right after creation, the scene
// from the mesh, released in reverse order by the destructors.
#pragma once

#include <embree3/rtcore.h>

#include <mutex>
#include <string>

#include "prt_raytrace/mesh.h"

namespace prt::raytrace {

class EmbreeDevice {
 public:
  explicit EmbreeDevice(const std::string& config);
  ~EmbreeDevice();
  EmbreeDevice(const EmbreeDevice&) = delete;
  EmbreeDevice& operator=(const EmbreeDevice&) = delete;

  RTCDevice get() const { return device_; }
  // Throws std::runtime_error with the first error Embree reported, if any.
  void check(const char* during) const;

 private:
  static void on_error(void* user, RTCError code, const char* message);
  RTCDevice device_ = nullptr;
  mutable std::mutex mutex_;
  std::string first_error_;
};

class EmbreeScene {
 public:
  EmbreeScene(const EmbreeDevice& device, const TriangleMesh& mesh);
  ~EmbreeScene();
  EmbreeScene(const EmbreeScene&) = delete;
  EmbreeScene& operator=(const EmbreeScene&) = delete;

  RTCScene get() const { return scene_; }

 private:
  RTCScene scene_ = nullptr;
};

}  // namespace prt::raytrace
