#version 450 core
// Shading of every method (runtime/gl/include/prt/renderer.h):
//   I = albedo / pi * Σ_i v_i(uv1) LH_i(n)                       ours, raw visibility
//   I = albedo / pi * [c_0 . h(n) + Σ_m w_m(uv1) c_m . h(n)]     ours, PCA (c_m = M_L^T b_m)
//   I = albedo / pi * Σ_k L_k h_k(n)                               unshadowed (order-3 irradiance)
//   I = AO(uv1) * unshadowed,  AO = 1/pi Σ_{k<9} v_k h_k(n_g)       ambient occlusion x unshadowed
//   I = albedo / pi * Σ_i v_i LH_i(n_g)                            classic PRT (geometric normal)
//   I = albedo / pi * sqrt(4 pi) LH_0(n)                           unoccluded (v = 1: v_0 = sqrt(4 pi))
// With the analytic sun (Renderer::set_sun) every shading method adds
//   I_sun = albedo / pi * E max(n.s, 0) [n_g.s > 0] clamp(V(s), 0, 1)
// with V(s) = Σ_i w_l v_i y_i(s) from the drawn visibility (w: 1 unless a window is asked
// for; raw: sun_visibility = w y(s);
// PCA: the fourth lane of each lighting vector's first term holds b_m . (w y(s))), V = 1
// without visibility, and n_g for n in classic PRT; with the sun's shadow map on, the
// methods with visibility take V from it instead.
// With indirect_enabled (a bundle with chunk INDT) they add the bounced light
//   I_ind = albedo Σ_j L'_cj T_cj(uv1)      (T: the baked transfer, colour-major, 9 c + j)
// or, PCA-compressed, I_ind = albedo (d_0 + Σ_m w_m(uv1) d_m) with d_m = L' . (mean, basis_m)
// per_mesh is not a code here: the renderer draws each submesh with its representation
// set's raw, PCA, CPCA or unoccluded code and that set's textures (format 1.2).
//   I = albedo / pi * bilinear over the four texels x_i of [c_k,0 . h(n) + Σ_m w_m(x_i) c_k,m . h(n)],
//       k = cluster(x_i), c_k,m = M_L^T b_k,m                  CPCA set (format 1.4)
// which is the bilinear filtering of the reconstructed visibility (shading is linear in it):
// weights of different clusters are never blended. Where the four texels share a cluster
// (almost everywhere) that is the filtered weights with that cluster's vectors, as PCA.
//   I = albedo / pi * Σ_i v_i LH_i(n),  v = Σ_corners b_c v_i(c)  vertex set (format 1.5): raw
// visibility a vertex, interpolated across the triangle (perspective-correct barycentrics b),
// drawn by the VERTEX_VISIBILITY variant of these shaders with the raw code.
// n is the normal-mapped normal (glTF tangent space, +Y green); h(n) the clamped cosine of
// order N_H = cosine_order (3, 5 or 7; order 3 for unshadowed). Debug methods write
// interpolated attributes for the CPU reference.
in vec3 world_position;
in vec3 world_normal;
in vec4 world_tangent;
in vec2 material_uv;
centroid in vec2 lightmap_uv;
flat in uint lightmap_page;  // of the triangle's provoking (last) vertex
#ifdef VERTEX_VISIBILITY
in vec4 vertex_visibility[VERTEX_VISIBILITY_LAYERS];
#endif

layout(location = 0) out vec4 radiance;

uniform int method;            // a METHOD_* code: the renderer inserts the defines from
                               // prt/render_method.h after the #version line
uniform int material_index;
uniform int visibility_order;  // N
uniform int pca_components;    // M
uniform int lh_resolution;     // R (texels per tile side)
uniform int lh_layers;         // ceil(N^2 / 4) of the LH table (the bundle's largest order)
uniform int visibility_layers; // layers per page of the bound visibility: lh_layers, or a lower-order set's
uniform int representation_set;  // the submesh's set (format 1.2; 0 otherwise), for the material debug output
uniform bool base_level_only;  // tests: sample material textures at level 0

uniform vec4 albedo_colour;
uniform vec2 uv_scale;
uniform vec2 uv_offset;
uniform bool has_albedo_map;
uniform bool has_normal_map;
uniform float normal_strength;
uniform vec3 irradiance_light[9];   // unshadowed: order-3 lighting, RGB
uniform int cosine_order;           // N_H of the PCA path
uniform float cosine_scale[49];     // h_lm factors per coefficient (runtime/gl/src/renderer.cpp)
uniform bool sun_enabled;
uniform vec3 sun_direction;         // unit, towards the sun
uniform vec3 sun_irradiance;        // RGB radiance x solid angle
uniform vec4 sun_visibility[16];    // w_l y_i(s), i < N^2, in layers of four like the visibility
uniform bool sun_shadow_mapped;     // the sun's shadow map (sun_shadow.h) instead of V(s)
uniform mat4 sun_light_matrix;      // world -> the map's clip space
uniform float sun_shadow_normal_offset;  // world units along n_g

layout(binding = 0) uniform sampler2D albedo_map;
layout(binding = 1) uniform sampler2D normal_map;
layout(binding = 2) uniform sampler2DArray visibility;   // layer page * visibility_layers + g: coefficients 4g..4g+3
layout(binding = 3) uniform sampler2DArray lh_table;     // layer (colour * lh_layers + g)
layout(binding = 4) uniform sampler2DArray pca_weights;  // layer page * ceil(M / 4) + g: components 4g..4g+3
layout(binding = 5) uniform sampler2DShadow sun_shadow_map;
layout(binding = 6) uniform sampler2DArray indirect_transfer;  // layer g: coefficients 4g..4g+3 of T (9 c + j)
uniform bool indirect_enabled;      // the bundle's bounced light, for raw, PCA, classic PRT, unoccluded
uniform vec3 indirect_light[9];     // order-3 lighting plus the analytic sun's projection, RGB
uniform int indirect_components;    // > 0: the transfer PCA-compressed, its weights bound as indirect_transfer
uniform vec3 indirect_vectors[28];  // PCA: d_0 (the mean's) and d_m per colour, L' dotted with each row

// c_m = M_L^T b_m, (m, k): rgb of c_m[k]; m = 0 is the mean. N_H = 3 reads a uniform block
// (fast on llvmpipe), N_H = 5 and 7 a storage buffer (65 x 49 vec4 outgrow a uniform block).
layout(std140, binding = 0) uniform PcaLighting {
  vec4 pca_vectors[(MAX_PCA_COMPONENTS + 1) * 9];
};
layout(std430, binding = 1) readonly buffer PcaLightingHigh {
  vec4 pca_vectors_high[];
};
// CPCA: c_k,m at ((k (M + 1) + m) N_H^2 + j), rgb, the sun's b_k,m . (w y(s)) in the fourth
// lane of j = 0; the cluster of each texel, a layer a page.
layout(std430, binding = 2) readonly buffer CpcaLighting {
  vec4 cpca_vectors[];
};
layout(binding = 7) uniform usampler2DArray cpca_clusters;

const float PI = 3.14159265358979323846;

vec4 sample_material(sampler2D map, vec2 uv) {
  return base_level_only ? textureLod(map, uv, 0.0) : texture(map, uv);
}

vec3 shading_normal(vec2 uv) {
  vec3 n = normalize(world_normal);
  if (!has_normal_map) return n;
  vec3 t = normalize(world_tangent.xyz - n * dot(n, world_tangent.xyz));
  vec3 b = world_tangent.w * cross(n, t);
  vec3 m = sample_material(normal_map, uv).xyz * 2.0 - 1.0;
  m.xy *= normal_strength;
  return normalize(t * m.x + b * m.y + n * m.z);
}

// Order-3 clamped cosine rotated to n: h_lm(n) = z_l sqrt(4 pi / (2l+1)) y_lm(n).
void cosine_basis(vec3 n, out float h[9]) {
  const float a0 = 3.14159265358979, a1 = 2.09439510239320, a2 = 0.785398163397448;
  h[0] = a0 * 0.282094791773878;
  h[1] = a1 * -0.488602511902920 * n.y;
  h[2] = a1 * 0.488602511902920 * n.z;
  h[3] = a1 * -0.488602511902920 * n.x;
  h[4] = a2 * 1.092548430592079 * n.x * n.y;
  h[5] = a2 * -1.092548430592079 * n.y * n.z;
  h[6] = a2 * 0.315391565252520 * (3.0 * n.z * n.z - 1.0);
  h[7] = a2 * -1.092548430592079 * n.x * n.z;
  h[8] = a2 * 0.546274215296040 * (n.x * n.x - n.y * n.y);
}

// Clamped cosine of any order up to 7 rotated to n: h_lm(n) = cosine_scale[i] P~_l^|m|(z)
// (C or S)_|m|, where C_m + i S_m = (x + i y)^m carries the sin^m(theta) that P~ (the
// associated Legendre function with it divided out, Condon-Shortley phase kept) leaves out:
// P~_m^m = (-1)^m (2m - 1)!!, P~_{m+1}^m = (2m + 1) z P~_m^m,
// P~_l^m = ((2l - 1) z P~_{l-1}^m - (l + m - 1) P~_{l-2}^m) / (l - m).
void cosine_basis_any(vec3 n, int order, out float h[49]) {
  float c = 1.0, s = 0.0, pmm = 1.0;
  for (int m = 0; m < order; ++m) {
    if (m > 0) {
      float next_c = c * n.x - s * n.y;
      s = c * n.y + s * n.x;
      c = next_c;
      pmm *= -float(2 * m - 1);
    }
    float before = 0.0, p = pmm;
    for (int l = m; l < order; ++l) {
      if (l > m) {
        float next = (float(2 * l - 1) * n.z * p - float(l + m - 1) * before) / float(l - m);
        before = p;
        p = next;
      }
      int centre = l * (l + 1);
      if (m == 0) {
        h[centre] = cosine_scale[centre] * p;
      } else {
        h[centre + m] = cosine_scale[centre + m] * p * c;
        h[centre - m] = cosine_scale[centre - m] * p * s;
      }
    }
  }
}

// The LH table's lookup (runtime/lh/src/lh_parameterization.cpp), corner-sampled: lh_layout 0
// dual paraboloid with concentric mapping (the default), 1 octahedral, 2 cube map (six tiles
// in 3R x 2R), 3 latitude-longitude (2R x R).
uniform int lh_layout;

vec2 lh_grid(vec2 square) {
  return clamp((square + 1.0) * 0.5 * float(lh_resolution - 1), 0.0, float(lh_resolution - 1));
}

vec2 octahedral_coordinates(vec3 d) {
  vec2 uv = d.xz / (abs(d.x) + abs(d.y) + abs(d.z));
  if (d.y < 0.0) uv = (1.0 - abs(uv.yx)) * vec2(uv.x >= 0.0 ? 1.0 : -1.0, uv.y >= 0.0 ? 1.0 : -1.0);
  return (lh_grid(uv) + 0.5) / float(lh_resolution);
}

vec2 cube_coordinates(vec3 d) {
  vec3 a = abs(d);
  int axis = a.x >= a.y && a.x >= a.z ? 0 : (a.y >= a.z ? 1 : 2);
  int face = 2 * axis + (d[axis] < 0.0 ? 1 : 0);
  vec2 square = vec2(d[(axis + 1) % 3], d[(axis + 2) % 3]) / a[axis];
  vec2 grid = lh_grid(square) + vec2(float(face % 3), float(face / 3)) * float(lh_resolution);
  return (grid + 0.5) / vec2(3 * lh_resolution, 2 * lh_resolution);
}

vec2 latitude_longitude_coordinates(vec3 d) {
  float phi = atan(d.z, d.x);
  if (phi < 0.0) phi += 2.0 * PI;
  float theta = acos(clamp(d.y, -1.0, 1.0));
  vec2 grid = vec2(min(phi / (2.0 * PI), 1.0) * float(2 * lh_resolution - 1), theta / PI * float(lh_resolution - 1));
  return (grid + 0.5) / vec2(2 * lh_resolution, lh_resolution);
}

vec2 lh_coordinates(vec3 d) {
  if (lh_layout == 1) return octahedral_coordinates(d);
  if (lh_layout == 2) return cube_coordinates(d);
  if (lh_layout == 3) return latitude_longitude_coordinates(d);
  bool upper = d.y >= 0.0;
  vec2 disc = d.xz / (1.0 + abs(d.y));
  float r = length(disc);
  vec2 s = vec2(0.0);
  if (r > 0.0) {
    float phi = atan(disc.y, disc.x);
    if (phi < -0.25 * PI) phi += 2.0 * PI;
    if (phi < 0.25 * PI) s = vec2(r, phi / (0.25 * PI) * r);
    else if (phi < 0.75 * PI) s = vec2(-(phi - 0.5 * PI) / (0.25 * PI) * r, r);
    else if (phi < 1.25 * PI) s = vec2(-r, -(phi - PI) / (0.25 * PI) * r);
    else s = vec2((phi - 1.5 * PI) / (0.25 * PI) * r, -r);
  }
  vec2 grid = lh_grid(s);
  if (!upper) grid.x += float(lh_resolution);
  vec2 size = vec2(2 * lh_resolution, lh_resolution);
  return (grid + 0.5) / size;  // texel centres at integers + 1/2
}

// c_k,m . h(n) of CPCA cluster k, with the sun's visibility term in .w.
vec4 cpca_term(uint cluster, int m, float h[49], int terms) {
  int first = (int(cluster) * (pca_components + 1) + m) * terms;
  vec3 sum = vec3(0.0);
  for (int k = 0; k < terms; ++k) sum += cpca_vectors[first + k].rgb * h[k];
  return vec4(sum, cpca_vectors[first].w);
}

// One CPCA texel's shading (rgb) and sun visibility (w): its own cluster's mean and basis
// with weights `w` fetched at `texel` (filtered = false) or filtered at lightmap_uv.
vec4 cpca_shading(uint cluster, ivec2 texel, bool filtered, int pca_layer0, float h[49], int terms) {
  vec4 total = cpca_term(cluster, 0, h, terms);
  for (int g = 0; 4 * g < pca_components; ++g) {
    vec4 w = filtered ? texture(pca_weights, vec3(lightmap_uv, float(pca_layer0 + g)))
                      : texelFetch(pca_weights, ivec3(texel, pca_layer0 + g), 0);
    for (int c = 0; c < 4 && 4 * g + c < pca_components; ++c) total += w[c] * cpca_term(cluster, 4 * g + c + 1, h, terms);
  }
  return total;
}

// The CPCA set's term: one cluster under the bilinear footprint (one gather tells) takes the
// filtered weights; across a cluster boundary each of the four texels is shaded from its own
// cluster and the results are blended with the bilinear weights that texture() would use
// (texel centres at integers + 1/2, clamped to the edge).
vec4 cpca_lookup(vec3 n, int pca_layer0) {
  float h[49];
  int terms = cosine_order * cosine_order;
  cosine_basis_any(n, cosine_order, h);
  uvec4 gathered = textureGather(cpca_clusters, vec3(lightmap_uv, float(lightmap_page)));
  if (all(equal(gathered, gathered.xxxx))) return cpca_shading(gathered.x, ivec2(0), true, pca_layer0, h, terms);
  ivec2 size = textureSize(cpca_clusters, 0).xy;
  vec2 position = lightmap_uv * vec2(size) - 0.5;
  ivec2 corner = ivec2(floor(position));
  vec2 f = position - vec2(corner);
  vec4 total = vec4(0.0);
  for (int i = 0; i < 4; ++i) {
    ivec2 offset = ivec2(i & 1, i >> 1);
    ivec2 texel = clamp(corner + offset, ivec2(0), size - 1);
    float weight = (offset.x == 1 ? f.x : 1.0 - f.x) * (offset.y == 1 ? f.y : 1.0 - f.y);
    uint cluster = texelFetch(cpca_clusters, ivec3(texel, int(lightmap_page)), 0).r;
    total += weight * cpca_shading(cluster, texel, false, pca_layer0, h, terms);
  }
  return total;
}

// Coefficients 4g..4g+3 of the raw visibility: from the lightmap page's layers, or, in the
// vertex-set variant, interpolated from the triangle's vertices.
vec4 raw_visibility(int g, int visibility_layer0) {
#ifdef VERTEX_VISIBILITY
  return vertex_visibility[g];
#else
  return texture(visibility, vec3(lightmap_uv, float(visibility_layer0 + g)));
#endif
}

// Percentage-closer filtering of the sun's shadow map: 3 x 3 bilinear comparisons one texel
// apart (a 4 x 4 texel footprint), at the point moved along its geometric normal.
float sun_shadow(vec3 geometric) {
  vec4 clip = sun_light_matrix * vec4(world_position + geometric * sun_shadow_normal_offset, 1.0);
  vec3 coordinates = clip.xyz / clip.w * 0.5 + 0.5;
  vec2 texel = 1.0 / vec2(textureSize(sun_shadow_map, 0));
  float lit = 0.0;
  for (int y = -1; y <= 1; ++y)
    for (int x = -1; x <= 1; ++x)
      lit += texture(sun_shadow_map, vec3(coordinates.xy + vec2(x, y) * texel, coordinates.z));
  return lit / 9.0;
}

// E max(n.s, 0) [n_g.s > 0] V: the baked visibility covers the geometric hemisphere only, as
// the reference does. V: clamp(visibility, 0, 1), or the shadow map's for a method with
// visibility (`occluded`) when it is on.
vec3 sun_term(vec3 n, vec3 geometric, float visibility, bool occluded) {
  if (!sun_enabled || dot(geometric, sun_direction) <= 0.0) return vec3(0.0);
  float v = occluded && sun_shadow_mapped ? sun_shadow(geometric) : clamp(visibility, 0.0, 1.0);
  return sun_irradiance * max(dot(n, sun_direction), 0.0) * v;
}

void main() {
  vec2 uv = material_uv * uv_scale + uv_offset;
  vec3 n = shading_normal(uv);
  if (method == METHOD_UV0) { radiance = vec4(material_uv, 0.0, 1.0); return; }
  if (method == METHOD_UV1) { radiance = vec4(lightmap_uv, 0.0, 1.0); return; }
  if (method == METHOD_NORMAL) { radiance = vec4(world_normal, 1.0); return; }
  if (method == METHOD_TANGENT) { radiance = world_tangent; return; }
  if (method == METHOD_SHADING_NORMAL) { radiance = vec4(n, 1.0); return; }
  if (method == METHOD_MATERIAL) { radiance = vec4(float(material_index), float(representation_set), 0.0, 1.0); return; }

  if (method == METHOD_POSITION) { radiance = vec4(world_position, 1.0); return; }
  if (method == METHOD_FACE_NORMAL) {
    // the triangle's own normal: exact for a planar triangle (derivatives within one
    // primitive), turned to the side of the interpolated normal
    vec3 face = normalize(cross(dFdx(world_position), dFdy(world_position)));
    radiance = vec4(dot(face, world_normal) < 0.0 ? -face : face, 1.0);
    return;
  }
  vec3 rho = albedo_colour.rgb;
  if (has_albedo_map) rho *= sample_material(albedo_map, uv).rgb;
  if (method == METHOD_ALBEDO) { radiance = vec4(rho, 1.0); return; }
  vec3 result = vec3(0.0);
  int visibility_layer0 = int(lightmap_page) * visibility_layers;    // this page's first slice
  int pca_layer0 = int(lightmap_page) * ((pca_components + 3) / 4);
  if (method == METHOD_RAW || method == METHOD_CLASSIC_PRT) {
    // classic PRT looks the table up with the interpolated geometric normal: no normal map
    // a set of a lower order than the table reads the table's first layers: they are that
    // order's table (docs/bundle-format.md), and its last layer is zero-padded past N^2
    vec3 lookup_normal = method == METHOD_CLASSIC_PRT ? normalize(world_normal) : n;
    vec2 lh_uv = lh_coordinates(lookup_normal);
    float sun_visible = 0.0;
    for (int g = 0; g < visibility_layers; ++g) {
      vec4 v = raw_visibility(g, visibility_layer0);
      result.r += dot(v, texture(lh_table, vec3(lh_uv, float(g))));
      result.g += dot(v, texture(lh_table, vec3(lh_uv, float(lh_layers + g))));
      result.b += dot(v, texture(lh_table, vec3(lh_uv, float(2 * lh_layers + g))));
      sun_visible += dot(v, sun_visibility[g]);
    }
    result += sun_term(lookup_normal, normalize(world_normal), sun_visible, true);
  } else if (method == METHOD_UNOCCLUDED) {
    vec2 lh_uv = lh_coordinates(n);
    const float sqrt_4pi = 3.54490770181103;
    result = sqrt_4pi * vec3(texture(lh_table, vec3(lh_uv, 0.0)).x, texture(lh_table, vec3(lh_uv, float(lh_layers))).x,
                             texture(lh_table, vec3(lh_uv, float(2 * lh_layers))).x);
    result += sun_term(n, normalize(world_normal), 1.0, true);  // a "none" set is still in the sun's shadows
  } else if (method == METHOD_PCA && cosine_order == 3) {
    float h[9];
    cosine_basis(n, h);
    for (int k = 0; k < 9; ++k) result += pca_vectors[k].rgb * h[k];
    float sun_visible = pca_vectors[0].w;
    for (int g = 0; 4 * g < pca_components; ++g) {
      vec4 w = texture(pca_weights, vec3(lightmap_uv, float(pca_layer0 + g)));
      for (int c = 0; c < 4 && 4 * g + c < pca_components; ++c) {
        vec3 sum = vec3(0.0);
        for (int k = 0; k < 9; ++k) sum += pca_vectors[(4 * g + c + 1) * 9 + k].rgb * h[k];
        result += w[c] * sum;
        sun_visible += w[c] * pca_vectors[(4 * g + c + 1) * 9].w;
      }
    }
    result += sun_term(n, normalize(world_normal), sun_visible, true);
  } else if (method == METHOD_CPCA) {
    vec4 shaded = cpca_lookup(n, pca_layer0);
    result = shaded.rgb + sun_term(n, normalize(world_normal), shaded.w, true);
  } else if (method == METHOD_PCA) {
    float h[49];
    int terms = cosine_order * cosine_order;
    cosine_basis_any(n, cosine_order, h);
    for (int k = 0; k < terms; ++k) result += pca_vectors_high[k].rgb * h[k];
    float sun_visible = pca_vectors_high[0].w;
    for (int g = 0; 4 * g < pca_components; ++g) {
      vec4 w = texture(pca_weights, vec3(lightmap_uv, float(pca_layer0 + g)));
      for (int c = 0; c < 4 && 4 * g + c < pca_components; ++c) {
        vec3 sum = vec3(0.0);
        for (int k = 0; k < terms; ++k) sum += pca_vectors_high[(4 * g + c + 1) * terms + k].rgb * h[k];
        result += w[c] * sum;
        sun_visible += w[c] * pca_vectors_high[(4 * g + c + 1) * terms].w;
      }
    }
    result += sun_term(n, normalize(world_normal), sun_visible, true);
  } else {
    float h[9];
    cosine_basis(n, h);
    for (int k = 0; k < 9; ++k) result += irradiance_light[k] * h[k];
    result += sun_term(n, normalize(world_normal), 1.0, false);  // unshadowed: the sun unshadowed too
    if (method == METHOD_AMBIENT_OCCLUSION) {
      // cosine-weighted ambient occlusion about the geometric normal from the baked
      // visibility's first three bands (the order-3 cosine has no higher ones)
      float hg[9];
      cosine_basis(normalize(world_normal), hg);
      float ao = 0.0;
      for (int g = 0; g < visibility_layers && 4 * g < 9; ++g) {
        vec4 v = texture(visibility, vec3(lightmap_uv, float(visibility_layer0 + g)));
        for (int c = 0; c < 4 && 4 * g + c < min(9, visibility_order * visibility_order); ++c) ao += v[c] * hg[4 * g + c];
      }
      result *= clamp(ao / PI, 0.0, 1.0);
    }
  }
  if (indirect_enabled && indirect_components > 0) {
    vec3 bounced = indirect_vectors[0];
    for (int g = 0; 4 * g < indirect_components; ++g) {
      vec4 w = texture(indirect_transfer, vec3(lightmap_uv, float(g)));
      for (int lane = 0; lane < 4 && 4 * g + lane < indirect_components; ++lane)
        bounced += w[lane] * indirect_vectors[4 * g + lane + 1];
    }
    result += PI * bounced;
  } else if (indirect_enabled) {
    vec3 bounced = vec3(0.0);
    for (int g = 0; g < 7; ++g) {
      vec4 t = texture(indirect_transfer, vec3(lightmap_uv, float(g)));
      for (int lane = 0; lane < 4; ++lane) {
        int i = 4 * g + lane;
        if (i < 27) bounced[i / 9] += t[lane] * indirect_light[i % 9][i / 9];
      }
    }
    result += PI * bounced;  // I_ind = albedo Σ L' T: in `result`'s units, times π
  }
  radiance = vec4(rho / PI * result, 1.0);
}
