#version 450 core
// Vertex stage shared by every method: world-space attributes for the fragment stage.
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec4 tangent;
layout(location = 3) in vec2 uv0;
layout(location = 4) in vec2 uv1;
layout(location = 5) in uint page;  // lightmap page (VPAG; 0 for a one-page bundle)

uniform mat4 view_projection;

#ifdef VERTEX_VISIBILITY
// A vertex representation set (format 1.5; the renderer compiles this variant for it): each
// vertex's raw visibility, L = ceil(N^2 / 4) groups of four from vertex `vertex_first` on,
// handed to the fragment stage to be interpolated across the triangle like any attribute.
layout(std430, binding = 3) readonly buffer VertexVisibility {
  vec4 vertex_visibility_data[];
};
uniform int vertex_first;
uniform int visibility_layers;  // L of the set
out vec4 vertex_visibility[VERTEX_VISIBILITY_LAYERS];
#endif

out vec3 world_position;
out vec3 world_normal;
out vec4 world_tangent;
out vec2 material_uv;
// centroid: under MSAA a sample outside the triangle would extrapolate the UV past the
// chart's bilinear footprint, which other charts' footprints may touch (padding 0)
centroid out vec2 lightmap_uv;
flat out uint lightmap_page;

void main() {
  world_position = position;
  world_normal = normal;
  world_tangent = tangent;
  material_uv = uv0;
  lightmap_uv = uv1;
  lightmap_page = page;
#ifdef VERTEX_VISIBILITY
  int first = (gl_VertexID - vertex_first) * visibility_layers;
  for (int g = 0; g < VERTEX_VISIBILITY_LAYERS; ++g)
    vertex_visibility[g] = g < visibility_layers ? vertex_visibility_data[first + g] : vec4(0.0);
#endif
  gl_Position = view_projection * vec4(position, 1.0);
}
