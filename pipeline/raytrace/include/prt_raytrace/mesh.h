// The triangle mesh the baker and the Monte Carlo reference trace: borrowed arrays, front
// faces counter-clockwise (glTF).
#pragma once

#include <cstddef>
#include <cstdint>

namespace prt::raytrace {

struct TriangleMesh {
  const float* positions = nullptr;   // vertex_count x 3
  const float* normals = nullptr;     // vertex_count x 3 (shading normals, used for seams)
  const float* lightmap_uvs = nullptr;  // vertex_count x 2
  const std::uint32_t* indices = nullptr;  // triangle_count x 3
  std::size_t vertex_count = 0, triangle_count = 0;
};

}  // namespace prt::raytrace
