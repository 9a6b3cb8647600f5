// NumPy arrays -> raytrace::SceneAlbedo for the extension modules that take a scene's albedo
// (prt._ground_truth's bounces, prt._baker's indirect bake). The SceneAlbedo borrows the
// arrays: they must outlive it.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <optional>
#include <string>
#include <vector>

#include "prt_raytrace/albedo.h"

namespace prt::raytrace {

template <class T>
using AlbedoArray = pybind11::array_t<T, pybind11::array::c_style | pybind11::array::forcecast>;

// An empty SceneAlbedo (no materials) when triangle_material is not given.
inline SceneAlbedo scene_albedo_from_arrays(const std::string& context, pybind11::ssize_t triangles,
                                            pybind11::ssize_t vertices,
                                            const std::optional<AlbedoArray<std::uint32_t>>& triangle_material,
                                            const std::optional<AlbedoArray<float>>& material_colour,
                                            const std::optional<AlbedoArray<float>>& material_uv,
                                            const std::optional<AlbedoArray<std::int32_t>>& material_texture,
                                            const std::vector<AlbedoArray<std::uint8_t>>& textures,
                                            const std::optional<AlbedoArray<float>>& uvs) {
  namespace py = pybind11;
  auto fail = [&](const std::string& message) { throw py::value_error(context + ": " + message); };
  SceneAlbedo albedo;
  if (!triangle_material) {
    if (material_colour || material_uv || material_texture || !textures.empty() || uvs)
      fail("the albedo arrays need triangle_material");
    return albedo;
  }
  if (!material_colour || material_colour->ndim() != 2 || material_colour->shape(1) != 3)
    fail("material_colour must have shape (M, 3)");
  const py::ssize_t materials = material_colour->shape(0);
  if (triangle_material->ndim() != 1 || triangle_material->shape(0) != triangles)
    fail("triangle_material needs one entry per triangle");
  if (material_uv && (material_uv->ndim() != 2 || material_uv->shape(0) != materials || material_uv->shape(1) != 4))
    fail("material_uv must have shape (M, 4): scale u, v, offset u, v");
  if (material_texture && (material_texture->ndim() != 1 || material_texture->shape(0) != materials))
    fail("material_texture needs one entry per material");
  if (uvs && (uvs->ndim() != 2 || uvs->shape(1) != 2 || uvs->shape(0) != vertices)) fail("uvs need one (u, v) row per vertex");
  albedo.triangle_material = triangle_material->data();
  albedo.uvs = uvs ? uvs->data() : nullptr;
  for (py::ssize_t m = 0; m < materials; ++m) {
    AlbedoMaterial material;
    for (int c = 0; c < 3; ++c) material.colour[c] = material_colour->at(m, c);
    if (material_uv)
      for (int a = 0; a < 2; ++a) material.uv_scale[a] = material_uv->at(m, a), material.uv_offset[a] = material_uv->at(m, 2 + a);
    material.texture = material_texture ? material_texture->at(m) : -1;
    albedo.materials.push_back(material);
  }
  for (const auto& texture : textures) {
    if (texture.ndim() != 3 || texture.shape(2) != 4) fail("each albedo texture must have shape (H, W, 4), sRGB RGBA8");
    albedo.textures.push_back({texture.data(), int(texture.shape(1)), int(texture.shape(0))});
  }
  return albedo;
}

}  // namespace prt::raytrace
