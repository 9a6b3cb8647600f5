#include "prt_raytrace/prebuilt_scene.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace prt::raytrace {

TriangleMesh PrebuiltScene::checked(const TriangleMesh& mesh) {
  if (mesh.vertex_count == 0 || mesh.triangle_count == 0 || !mesh.positions || !mesh.indices)
    throw std::invalid_argument("a prebuilt scene needs vertices and triangles");
  const std::uint32_t* end = mesh.indices + 3 * mesh.triangle_count;
  if (*std::max_element(mesh.indices, end) >= mesh.vertex_count)
    throw std::invalid_argument("a prebuilt scene's triangle indexes a vertex past the positions");
  return mesh;
}

PrebuiltScene::PrebuiltScene(const TriangleMesh& mesh, const std::string& embree_config)
    : positions_(checked(mesh).positions, mesh.positions + 3 * mesh.vertex_count),
      indices_(mesh.indices, mesh.indices + 3 * mesh.triangle_count),
      embree_config_(embree_config),
      device_(embree_config),
      scene_(device_, TriangleMesh{positions_.data(), nullptr, nullptr, indices_.data(), vertex_count(),
                                   triangle_count()}) {}

bool PrebuiltScene::matches(const TriangleMesh& mesh, const std::string& embree_config) const {
  return embree_config == embree_config_ && mesh.vertex_count == vertex_count() &&
         mesh.triangle_count == triangle_count() &&
         std::memcmp(mesh.positions, positions_.data(), positions_.size() * sizeof(float)) == 0 &&
         std::memcmp(mesh.indices, indices_.data(), indices_.size() * sizeof(std::uint32_t)) == 0;
}

BakeScene::BakeScene(const TriangleMesh& mesh, const std::string& embree_config, const PrebuiltScene* prebuilt)
    : prebuilt_(prebuilt) {
  if (prebuilt_) {
    if (!prebuilt_->matches(mesh, embree_config))
      throw std::invalid_argument("the prebuilt scene was built from other positions, indices or Embree "
                                  "configuration than this bake's");
    return;
  }
  own_device_ = std::make_unique<EmbreeDevice>(embree_config);
  own_scene_ = std::make_unique<EmbreeScene>(*own_device_, mesh);
}

}  // namespace prt::raytrace
