// An Embree device and scene built once, for several bakes of the same geometry: the pages
// of a paged lightmap (each bakes with every triangle occluding), a cluster worker's tasks
// (docs/distributed.md). It keeps its own copy of the positions and indices, so a bake can
// check that the mesh it is given is the one the scene was built from (the BVH of a 1M-
// triangle level takes about 0.7 s to build on the development machine). Embree's ray
// queries on a committed scene are thread-safe, so bakes may share it.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "prt_raytrace/embree_scene.h"
#include "prt_raytrace/mesh.h"

namespace prt::raytrace {

class PrebuiltScene {
 public:
  // Throws std::invalid_argument for a mesh without vertices or triangles, or with an index
  // out of range; std::runtime_error for Embree errors.
  PrebuiltScene(const TriangleMesh& mesh, const std::string& embree_config);
  PrebuiltScene(const PrebuiltScene&) = delete;
  PrebuiltScene& operator=(const PrebuiltScene&) = delete;

  // Whether `mesh` has exactly the positions and indices the scene was built from, and the
  // bake asks for the same Embree configuration.
  bool matches(const TriangleMesh& mesh, const std::string& embree_config) const;

  RTCScene get() const { return scene_.get(); }
  const EmbreeDevice& device() const { return device_; }
  std::size_t vertex_count() const { return positions_.size() / 3; }
  std::size_t triangle_count() const { return indices_.size() / 3; }

 private:
  static TriangleMesh checked(const TriangleMesh& mesh);

  // declared in the order they are built; destroyed in reverse (the scene before its device)
  std::vector<float> positions_;
  std::vector<std::uint32_t> indices_;
  std::string embree_config_;
  EmbreeDevice device_;
  EmbreeScene scene_;
};

// The scene one bake traces: the prebuilt one when given (after checking that it matches the
// mesh: std::invalid_argument otherwise), else one built for this bake alone.
class BakeScene {
 public:
  BakeScene(const TriangleMesh& mesh, const std::string& embree_config, const PrebuiltScene* prebuilt);
  BakeScene(const BakeScene&) = delete;
  BakeScene& operator=(const BakeScene&) = delete;

  RTCScene get() const { return prebuilt_ ? prebuilt_->get() : own_scene_->get(); }
  const EmbreeDevice& device() const { return prebuilt_ ? prebuilt_->device() : *own_device_; }

 private:
  const PrebuiltScene* prebuilt_;
  std::unique_ptr<EmbreeDevice> own_device_;
  std::unique_ptr<EmbreeScene> own_scene_;
};

}  // namespace prt::raytrace
