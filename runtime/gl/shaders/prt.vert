#version 450 core
// Vertex stage shared by every method: world-space attributes for the fragment stage.
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec4 tangent;
layout(location = 3) in vec2 uv0;
layout(location = 4) in vec2 uv1;
layout(location = 5) in uint page;  // lightmap page (VPAG; 0 for a one-page bundle)

uniform mat4 view_projection;

out vec3 world_position;
out vec3 world_normal;
out vec4 world_tangent;
out vec2 material_uv;
out vec2 lightmap_uv;
flat out uint lightmap_page;

void main() {
  world_position = position;
  world_normal = normal;
  world_tangent = tangent;
  material_uv = uv0;
  lightmap_uv = uv1;
  lightmap_page = page;
  gl_Position = view_projection * vec4(position, 1.0);
}
