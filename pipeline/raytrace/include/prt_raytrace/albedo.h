// The scene's diffuse reflectance, shared by the Monte Carlo reference's bounces and the
// indirect-light bake: albedo = colour x the material's sRGB texture (level 0, bilinear in
// linear light, repeating) at uv = VUV0 x scale + offset.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "prt_raytrace/mesh.h"
#include "prt_raytrace/ray_tracer.h"

namespace prt::raytrace {

struct AlbedoTexture {
  const std::uint8_t* rgba = nullptr;  // height x width x 4, sRGB
  int width = 0, height = 0;
};

struct AlbedoMaterial {
  float colour[3] = {1, 1, 1};  // linear RGB
  float uv_scale[2] = {1, 1}, uv_offset[2] = {0, 0};
  int texture = -1;  // index into SceneAlbedo::textures or -1
};

struct SceneAlbedo {
  const std::uint32_t* triangle_material = nullptr;  // per triangle, < materials.size()
  const float* uvs = nullptr;                        // vertex_count x 2, or nullptr (untextured)
  std::vector<AlbedoMaterial> materials;
  std::vector<AlbedoTexture> textures;
};

// Throws std::invalid_argument (message after `context`) unless every triangle names a
// material, colours lie in [0, 1] (so bounced light converges), UV transforms are finite and
// textures exist with UVs to look them up.
inline void check_scene_albedo(const SceneAlbedo& albedo, const TriangleMesh& mesh, const std::string& context) {
  auto require = [&](bool ok, const std::string& message) {
    if (!ok) throw std::invalid_argument(context + message);
  };
  require(!albedo.materials.empty() && albedo.triangle_material, "the scene's albedo has no materials");
  for (std::size_t i = 0; i < mesh.triangle_count; ++i)
    require(albedo.triangle_material[i] < albedo.materials.size(),
            "triangle " + std::to_string(i) + " names material " + std::to_string(albedo.triangle_material[i]) +
                " of " + std::to_string(albedo.materials.size()));
  for (const AlbedoMaterial& material : albedo.materials) {
    for (float c : material.colour)
      require(std::isfinite(c) && c >= 0.0f && c <= 1.0f, "albedo colours must lie in [0, 1]");
    for (int a = 0; a < 2; ++a)
      require(std::isfinite(material.uv_scale[a]) && std::isfinite(material.uv_offset[a]), "UV transforms must be finite");
    require(material.texture >= -1 && material.texture < int(albedo.textures.size()),
            "albedo texture " + std::to_string(material.texture) + " of " + std::to_string(albedo.textures.size()));
    require(material.texture < 0 || albedo.uvs, "a textured albedo needs UVs");
  }
  for (const AlbedoTexture& texture : albedo.textures)
    require(texture.rgba && texture.width >= 1 && texture.height >= 1, "an albedo texture is empty");
  if (albedo.uvs)
    for (std::size_t i = 0; i < mesh.vertex_count * 2; ++i) require(std::isfinite(albedo.uvs[i]), "UVs must be finite");
}

// albedo(y) of SceneAlbedo at a hit: colour x texture, the texture bilinear in linear light
// with repeat wrapping and texel (x, y) centred at ((x + 1/2)/W, (y + 1/2)/H) (glTF UVs).
class AlbedoLookup {
 public:
  AlbedoLookup(const SceneAlbedo* albedo, const TriangleMesh& mesh) : albedo_(albedo), mesh_(mesh) {
    for (int i = 0; i < 256; ++i) {
      const double c = i / 255.0;  // IEC 61966-2-1
      decode_[i] = c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
    }
  }

  void at(const Tracer::Hit& hit, double out[3]) const {
    const AlbedoMaterial& material = albedo_->materials[albedo_->triangle_material[hit.triangle]];
    for (int c = 0; c < 3; ++c) out[c] = material.colour[c];
    if (material.texture < 0 || !albedo_->uvs) return;
    const std::uint32_t* tri = mesh_.indices + 3 * std::size_t(hit.triangle);
    const double w0 = 1.0 - double(hit.u) - double(hit.v);
    double uv[2];
    for (int a = 0; a < 2; ++a) {
      const double blended = w0 * albedo_->uvs[2 * tri[0] + a] + hit.u * albedo_->uvs[2 * tri[1] + a] +
                             hit.v * albedo_->uvs[2 * tri[2] + a];
      uv[a] = blended * material.uv_scale[a] + material.uv_offset[a];
    }
    const AlbedoTexture& texture = albedo_->textures[std::size_t(material.texture)];
    const double x = uv[0] * texture.width - 0.5, y = uv[1] * texture.height - 0.5;
    const double x0 = std::floor(x), y0 = std::floor(y), fx = x - x0, fy = y - y0;
    double texel[3] = {0, 0, 0};
    for (int corner = 0; corner < 4; ++corner) {
      const double weight = (corner & 1 ? fx : 1.0 - fx) * (corner & 2 ? fy : 1.0 - fy);
      const long column = wrap(long(x0) + (corner & 1), texture.width), row = wrap(long(y0) + (corner >> 1), texture.height);
      const std::uint8_t* rgba = texture.rgba + (std::size_t(row) * std::size_t(texture.width) + std::size_t(column)) * 4;
      for (int c = 0; c < 3; ++c) texel[c] += weight * decode_[rgba[c]];
    }
    for (int c = 0; c < 3; ++c) out[c] *= texel[c];
  }

 private:
  static long wrap(long i, long n) { return ((i % n) + n) % n; }

  const SceneAlbedo* albedo_;
  const TriangleMesh& mesh_;
  double decode_[256];
};

}  // namespace prt::raytrace
