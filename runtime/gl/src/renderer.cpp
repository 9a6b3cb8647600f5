#include "prt/renderer.h"

#include <glad/gl.h>

#include "prt/clamped_cosine.h"
#include "prt/frame_timer.h"
#include "prt/half_float.h"
#include "gl_program.h"
#include "prt/sh.h"
#include "prt/sky.h"
#include "prt/limits.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

namespace prt {
namespace shaders {
extern const char* const vertex;
extern const char* const fragment;
extern const char* const depth;
}  // namespace shaders

namespace {


// Per coefficient of the clamped cosine rotated to n, the factor that turns the shader's
// unnormalised product P~_l^|m|(z) (C or S)_|m|(x, y) into h_lm(n): h_lm = z_l sqrt(4 pi /
// (2l + 1)) y_lm(n), y_lm = sqrt(2)^[m != 0] K_l|m| P_l^|m| (cos or sin), K_lm = sqrt((2l + 1)
// / (4 pi) (l - m)! / (l + m)!), so the factor is z_l sqrt2^[m != 0] sqrt((l - m)! / (l + m)!).
std::vector<float> cosine_scales(int cosine_order) {
  const std::vector<double> zonal = clamped_cosine_zonal(cosine_order);
  std::vector<float> scales(std::size_t(kMaxCosineOrder) * kMaxCosineOrder, 0.0f);
  for (int l = 0; l < cosine_order; ++l)
    for (int m = -l; m <= l; ++m) {
      const int a = std::abs(m);
      double ratio = 1.0;  // (l - |m|)! / (l + |m|)!
      for (int k = l - a + 1; k <= l + a; ++k) ratio /= double(k);
      scales[std::size_t(l * (l + 1) + m)] = float(zonal[std::size_t(l)] * (a ? std::sqrt(2.0) : 1.0) * std::sqrt(ratio));
    }
  return scales;
}

double microseconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
}

// Uniforms of one program by name, set without binding it (GL 4.1 program uniforms), so
// that a frame's values go to the scene program and its vertex-set variant alike.
struct ProgramUniforms {
  unsigned program;
  GLint at(const char* name) const { return glGetUniformLocation(program, name); }
  void integer(const char* name, int value) const { glProgramUniform1i(program, at(name), value); }
  void real(const char* name, float value) const { glProgramUniform1f(program, at(name), value); }
  void reals(const char* name, int count, const float* values) const {
    glProgramUniform1fv(program, at(name), count, values);
  }
  void vec2s(const char* name, int count, const float* values) const {
    glProgramUniform2fv(program, at(name), count, values);
  }
  void vec3s(const char* name, int count, const float* values) const {
    glProgramUniform3fv(program, at(name), count, values);
  }
  void vec4s(const char* name, int count, const float* values) const {
    glProgramUniform4fv(program, at(name), count, values);
  }
  void matrix(const char* name, const float* values) const {
    glProgramUniformMatrix4fv(program, at(name), 1, GL_FALSE, values);
  }
};

void check_gl(const char* during) {
  const GLenum error = glGetError();
  if (error != GL_NO_ERROR) throw std::runtime_error(std::string("OpenGL error 0x") + std::to_string(error) + " during " + during);
}

ChunkView require(const BundleReader& bundle, std::uint32_t fourcc) {
  ChunkView view;
  const BundleResult result = bundle.chunk(fourcc, &view);
  if (!result) throw std::invalid_argument(result.message);
  return view;
}

// Everything load_bundle needs of the bundle and of this GL implementation, checked before
// any GL object changes, so that a refused bundle leaves the renderer as it was.
void check_drawable(const BundleReader& bundle) {
  for (std::uint32_t fourcc : {chunk::positions, chunk::normals, chunk::tangents, chunk::uv0, chunk::uv1, chunk::indices,
                               chunk::submeshes, chunk::materials})
    require(bundle, fourcc);
  GLint max_size = 0, max_layers = 0;
  glGetIntegerv(GL_MAX_TEXTURE_SIZE, &max_size);
  glGetIntegerv(GL_MAX_ARRAY_TEXTURE_LAYERS, &max_layers);
  auto fits = [&](std::uint64_t width, std::uint64_t height, std::uint64_t layers, const std::string& what) {
    if (width > std::uint64_t(max_size) || height > std::uint64_t(max_size) || layers > std::uint64_t(max_layers))
      throw std::invalid_argument(what + " is " + std::to_string(width) + "x" + std::to_string(height) + " x " +
                                  std::to_string(layers) + " layers, beyond this GL's limits (" +
                                  std::to_string(max_size) + " texels per side, " + std::to_string(max_layers) +
                                  " layers)");
  };
  if (bundle.has(chunk::textures)) {
    const ChunkView records = require(bundle, chunk::textures);
    require(bundle, chunk::texel_data);
    for (std::uint64_t t = 0; t < records.rows; ++t) {
      const TextureRecord& r = records.as<TextureRecord>()[t];
      fits(r.width, r.height, 1, "texture " + std::to_string(t));
    }
  }
  const LightmapRecord& lightmap = bundle.lightmap();
  const std::uint64_t order = std::max<std::uint64_t>(lightmap.visibility_order, kMinVisibilityOrder);
  const std::uint64_t coefficients = order * order;
  if (bundle.has_representation_sets()) {
    for (std::uint32_t fourcc : {chunk::validity, chunk::vertex_pages, chunk::visibility_raw, chunk::pca_mean,
                                 chunk::pca_basis, chunk::pca_weights, chunk::cpca_clusters, chunk::vertex_visibility})
      if (bundle.has(fourcc)) require(bundle, fourcc);
    GLint max_block = 0;
    glGetIntegerv(GL_MAX_SHADER_STORAGE_BLOCK_SIZE, &max_block);
    const std::vector<RepresentationSet>& sets = bundle.representation_sets();
    for (std::size_t i = 0; i < sets.size(); ++i) {
      const RepresentationSetRecord& r = sets[i].record;
      if (r.kind == std::uint32_t(RepresentationKind::none)) continue;
      if (r.kind == std::uint32_t(RepresentationKind::vertex)) {  // float32 groups of four in a storage buffer
        const std::uint64_t bytes = layer_count(std::uint64_t(r.visibility_order) * r.visibility_order) * r.height * 16;
        if (bytes > std::uint64_t(std::uint32_t(max_block)))
          throw std::invalid_argument("representation set " + std::to_string(i) + " has " + std::to_string(bytes) +
                                      " bytes of vertex visibility, beyond this GL's storage-block limit of " +
                                      std::to_string(max_block));
        continue;
      }
      const std::uint64_t values = r.kind == std::uint32_t(RepresentationKind::raw)
                                       ? std::uint64_t(r.visibility_order) * r.visibility_order
                                       : r.components;
      fits(r.width, r.height, layer_count(values) * r.pages, "representation set " + std::to_string(i));
    }
    fits(1, 1, 3 * layer_count(coefficients), "the LH table");
    return;
  }
  if (bundle.has(chunk::visibility_raw))
    fits(lightmap.width, lightmap.height, layer_count(coefficients) * bundle.page_count(), "the raw visibility");
  if (bundle.has(chunk::indirect_transfer)) require(bundle, chunk::indirect_transfer);
  if (bundle.has(chunk::pca_mean)) {
    require(bundle, chunk::pca_mean);
    const ChunkView basis = require(bundle, chunk::pca_basis);
    if (basis.rows > std::uint64_t(kMaxPcaComponents))
      throw std::invalid_argument("the renderer draws at most " + std::to_string(kMaxPcaComponents) +
                                  " PCA components, this bundle has " + std::to_string(basis.rows));
    require(bundle, chunk::pca_weights);
    fits(lightmap.width, lightmap.height, layer_count(basis.rows) * bundle.page_count(), "the PCA weights");
  }
  fits(1, 1, 3 * layer_count(coefficients), "the LH table");
}

// A lightmap's layers as one texture array, uploaded straight from the bundle (slice page *
// layers_per_page + layer: docs/bundle-format.md), bilinear, clamped at the edges.
void make_layer_array(unsigned& texture, const std::uint8_t* data, ElementType type, std::uint32_t width,
                      std::uint32_t height, int layers) {
  if (texture) glDeleteTextures(1, &texture);
  glCreateTextures(GL_TEXTURE_2D_ARRAY, 1, &texture);
  const bool half = type == ElementType::f16;
  glTextureStorage3D(texture, 1, half ? GL_RGBA16F : GL_RGBA32F, GLsizei(width), GLsizei(height), layers);
  glTextureSubImage3D(texture, 0, 0, 0, 0, GLsizei(width), GLsizei(height), layers, GL_RGBA,
                      half ? GL_HALF_FLOAT : GL_FLOAT, data);
  for (GLenum wrap : {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T}) glTextureParameteri(texture, wrap, GL_CLAMP_TO_EDGE);
  glTextureParameteri(texture, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTextureParameteri(texture, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
}

// The inverse of a column-major 4x4 matrix by cofactors (the view-projection is invertible:
// a perspective with near > 0 times a rigid view).
void inverse4(const float* m, float* out) {
  double inv[16];
  inv[0] = m[5] * m[10] * m[15] - m[5] * m[11] * m[14] - m[9] * m[6] * m[15] + m[9] * m[7] * m[14] + m[13] * m[6] * m[11] - m[13] * m[7] * m[10];
  inv[4] = -m[4] * m[10] * m[15] + m[4] * m[11] * m[14] + m[8] * m[6] * m[15] - m[8] * m[7] * m[14] - m[12] * m[6] * m[11] + m[12] * m[7] * m[10];
  inv[8] = m[4] * m[9] * m[15] - m[4] * m[11] * m[13] - m[8] * m[5] * m[15] + m[8] * m[7] * m[13] + m[12] * m[5] * m[11] - m[12] * m[7] * m[9];
  inv[12] = -m[4] * m[9] * m[14] + m[4] * m[10] * m[13] + m[8] * m[5] * m[14] - m[8] * m[6] * m[13] - m[12] * m[5] * m[10] + m[12] * m[6] * m[9];
  inv[1] = -m[1] * m[10] * m[15] + m[1] * m[11] * m[14] + m[9] * m[2] * m[15] - m[9] * m[3] * m[14] - m[13] * m[2] * m[11] + m[13] * m[3] * m[10];
  inv[5] = m[0] * m[10] * m[15] - m[0] * m[11] * m[14] - m[8] * m[2] * m[15] + m[8] * m[3] * m[14] + m[12] * m[2] * m[11] - m[12] * m[3] * m[10];
  inv[9] = -m[0] * m[9] * m[15] + m[0] * m[11] * m[13] + m[8] * m[1] * m[15] - m[8] * m[3] * m[13] - m[12] * m[1] * m[11] + m[12] * m[3] * m[9];
  inv[13] = m[0] * m[9] * m[14] - m[0] * m[10] * m[13] - m[8] * m[1] * m[14] + m[8] * m[2] * m[13] + m[12] * m[1] * m[10] - m[12] * m[2] * m[9];
  inv[2] = m[1] * m[6] * m[15] - m[1] * m[7] * m[14] - m[5] * m[2] * m[15] + m[5] * m[3] * m[14] + m[13] * m[2] * m[7] - m[13] * m[3] * m[6];
  inv[6] = -m[0] * m[6] * m[15] + m[0] * m[7] * m[14] + m[4] * m[2] * m[15] - m[4] * m[3] * m[14] - m[12] * m[2] * m[7] + m[12] * m[3] * m[6];
  inv[10] = m[0] * m[5] * m[15] - m[0] * m[7] * m[13] - m[4] * m[1] * m[15] + m[4] * m[3] * m[13] + m[12] * m[1] * m[7] - m[12] * m[3] * m[5];
  inv[14] = -m[0] * m[5] * m[14] + m[0] * m[6] * m[13] + m[4] * m[1] * m[14] - m[4] * m[2] * m[13] - m[12] * m[1] * m[6] + m[12] * m[2] * m[5];
  inv[3] = -m[1] * m[6] * m[11] + m[1] * m[7] * m[10] + m[5] * m[2] * m[11] - m[5] * m[3] * m[10] - m[9] * m[2] * m[7] + m[9] * m[3] * m[6];
  inv[7] = m[0] * m[6] * m[11] - m[0] * m[7] * m[10] - m[4] * m[2] * m[11] + m[4] * m[3] * m[10] + m[8] * m[2] * m[7] - m[8] * m[3] * m[6];
  inv[11] = -m[0] * m[5] * m[11] + m[0] * m[7] * m[9] + m[4] * m[1] * m[11] - m[4] * m[3] * m[9] - m[8] * m[1] * m[7] + m[8] * m[3] * m[5];
  inv[15] = m[0] * m[5] * m[10] - m[0] * m[6] * m[9] - m[4] * m[1] * m[10] + m[4] * m[2] * m[9] + m[8] * m[1] * m[6] - m[8] * m[2] * m[5];
  const double determinant = m[0] * inv[0] + m[1] * inv[4] + m[2] * inv[8] + m[3] * inv[12];
  for (int i = 0; i < 16; ++i) out[i] = float(inv[i] / determinant);
}

// Column-major 4x4 perspective x look-at, as GL expects.
void view_projection(const Camera& c, float aspect, float* out) {
  auto sub = [](const std::array<float, 3>& a, const std::array<float, 3>& b) {
    return std::array<float, 3>{a[0] - b[0], a[1] - b[1], a[2] - b[2]};
  };
  auto cross = [](const std::array<float, 3>& a, const std::array<float, 3>& b) {
    return std::array<float, 3>{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
  };
  auto normalize = [](std::array<float, 3> a) {
    const float n = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    return std::array<float, 3>{a[0] / n, a[1] / n, a[2] / n};
  };
  const auto f = normalize(sub(c.target, c.eye));
  const auto s = normalize(cross(f, c.up));
  const auto u = cross(s, f);
  float view[16] = {s[0], u[0], -f[0], 0, s[1], u[1], -f[1], 0, s[2], u[2], -f[2], 0, 0, 0, 0, 1};
  view[12] = -(s[0] * c.eye[0] + s[1] * c.eye[1] + s[2] * c.eye[2]);
  view[13] = -(u[0] * c.eye[0] + u[1] * c.eye[1] + u[2] * c.eye[2]);
  view[14] = f[0] * c.eye[0] + f[1] * c.eye[1] + f[2] * c.eye[2];
  const float t = 1.0f / std::tan(c.vertical_fov_degrees * 3.14159265f / 360.0f);
  const float n = c.near_plane, fa = c.far_plane;
  const float projection[16] = {t / aspect, 0, 0, 0, 0, t, 0, 0, 0, 0, (fa + n) / (n - fa), -1, 0, 0, 2 * fa * n / (n - fa), 0};
  for (int col = 0; col < 4; ++col)
    for (int row = 0; row < 4; ++row) {
      float sum = 0;
      for (int k = 0; k < 4; ++k) sum += projection[k * 4 + row] * view[col * 4 + k];
      out[col * 4 + row] = sum;
    }
}

}  // namespace

Renderer::Renderer(int width, int height) : width_(width), height_(height) {
  if (width < 1 || height < 1 || width > 8192 || height > 8192)
    throw std::invalid_argument("renderer size must be 1..8192 per side");
  if (!GLAD_GL_VERSION_4_5) throw std::runtime_error("the renderer needs an OpenGL 4.5 core context made current first");
  // The fragment shader's constants come from the C++ definitions (render_method.h, renderer.h).
  program_ = link_program(shaders::vertex, shaders::fragment, scene_defines(), "the scene program");
  depth_program_ = link_program(shaders::vertex, shaders::depth, "", "the shadow-map program");
  glCreateTextures(GL_TEXTURE_2D, 1, &colour_);
  glTextureStorage2D(colour_, 1, GL_RGBA32F, width, height);
  glCreateRenderbuffers(1, &depth_);
  glNamedRenderbufferStorage(depth_, GL_DEPTH_COMPONENT24, width, height);
  glCreateFramebuffers(1, &framebuffer_);
  glNamedFramebufferTexture(framebuffer_, GL_COLOR_ATTACHMENT0, colour_, 0);
  glNamedFramebufferRenderbuffer(framebuffer_, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_);
  if (glCheckNamedFramebufferStatus(framebuffer_, GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    throw std::runtime_error("the RGBA32F framebuffer is not complete");
  glCreateVertexArrays(1, &vertex_array_);
  frame_timer_ = std::make_unique<FrameTimer>();
  set_camera(Camera{});
  check_gl("renderer creation");
}

std::string Renderer::scene_defines() {
  return render_method_glsl_defines() + "#define MAX_PCA_COMPONENTS " + std::to_string(kMaxPcaComponents) + "\n";
}

// The variant for vertex sets, made the first time a bundle has one (most bundles never need it).
void Renderer::ensure_vertex_program() {
  if (vertex_program_) return;
  vertex_program_ = link_program(shaders::vertex, shaders::fragment,
                                 scene_defines() + "#define VERTEX_VISIBILITY 1\n#define VERTEX_VISIBILITY_LAYERS " +
                                     std::to_string(layer_count(std::uint64_t(kMaxVertexVisibilityOrder) *
                                                                kMaxVertexVisibilityOrder)) + "\n",
                                 "the vertex-set program");
}

Renderer::~Renderer() {
  release_sets();
  if (vertex_program_) glDeleteProgram(vertex_program_);
  release_lh_upload();
  sun_shadow_.reset();
  glDeleteProgram(depth_program_);
  frame_timer_.reset();
  glDeleteBuffers(7, buffers_);
  if (pca_buffer_) glDeleteBuffers(1, &pca_buffer_);
  for (unsigned t : {visibility_texture_, lh_texture_, pca_texture_, indirect_texture_, colour_})
    if (t) glDeleteTextures(1, &t);
  if (!textures_.empty()) glDeleteTextures(GLsizei(textures_.size()), textures_.data());
  glDeleteRenderbuffers(1, &depth_);
  glDeleteFramebuffers(1, &framebuffer_);
  glDeleteVertexArrays(1, &vertex_array_);
  glDeleteProgram(program_);
}

void Renderer::load_bundle(const BundleReader& bundle) {
  check_drawable(bundle);
  const LightmapRecord& lightmap = bundle.lightmap();
  // with representation sets: the largest order of the sets, the LH table's (0 when every set is none)
  visibility_order_ = std::max(int(lightmap.visibility_order), kMinVisibilityOrder);
  const std::uint32_t attributes[5] = {chunk::positions, chunk::normals, chunk::tangents, chunk::uv0, chunk::uv1};
  const int components[5] = {3, 3, 4, 2, 2};
  glDeleteBuffers(7, buffers_);
  glCreateBuffers(7, buffers_);
  for (int a = 0; a < 5; ++a) {
    const ChunkView view = require(bundle, attributes[a]);
    glNamedBufferStorage(buffers_[a], GLsizeiptr(view.size), view.data, 0);
    glVertexArrayVertexBuffer(vertex_array_, GLuint(a), buffers_[a], 0, GLsizei(components[a] * sizeof(float)));
    glVertexArrayAttribFormat(vertex_array_, GLuint(a), components[a], GL_FLOAT, GL_FALSE, 0);
    glVertexArrayAttribBinding(vertex_array_, GLuint(a), GLuint(a));
    glEnableVertexArrayAttrib(vertex_array_, GLuint(a));
  }
  {  // the bounding sphere of the finite positions (the sun's shadow map is fitted to it)
    const ChunkView positions = require(bundle, chunk::positions);
    const float* p = positions.as<float>();
    const float far = std::numeric_limits<float>::infinity();
    float low[3] = {far, far, far}, high[3] = {-far, -far, -far};
    for (std::uint64_t v = 0; v < positions.rows; ++v)
      for (int c = 0; c < 3; ++c) low[c] = std::min(low[c], p[3 * v + c]), high[c] = std::max(high[c], p[3 * v + c]);
    float radius = 0.0f;
    for (int c = 0; c < 3; ++c) {
      bounds_centre_[std::size_t(c)] = 0.5f * (low[c] + high[c]);
      radius += 0.25f * (high[c] - low[c]) * (high[c] - low[c]);
    }
    bounds_radius_ = std::sqrt(radius);
  }
  const ChunkView indices = require(bundle, chunk::indices);
  glNamedBufferStorage(buffers_[5], GLsizeiptr(indices.size), indices.data, 0);
  glVertexArrayElementBuffer(vertex_array_, buffers_[5]);
  // Page of each vertex as an integer attribute; a one-page bundle has none, so zeros.
  const std::vector<std::uint16_t> first_page(bundle.has(chunk::vertex_pages) ? 0 : bundle.vertex_count(), 0);
  const ChunkView pages = bundle.has(chunk::vertex_pages)
                              ? require(bundle, chunk::vertex_pages)
                              : ChunkView{chunk::vertex_pages, ElementType::u16, 1, first_page.size(),
                                          reinterpret_cast<const std::uint8_t*>(first_page.data()),
                                          first_page.size() * sizeof(std::uint16_t)};
  glNamedBufferStorage(buffers_[6], GLsizeiptr(pages.size), pages.data, 0);
  glVertexArrayVertexBuffer(vertex_array_, 5, buffers_[6], 0, GLsizei(sizeof(std::uint16_t)));
  glVertexArrayAttribIFormat(vertex_array_, 5, 1, GL_UNSIGNED_SHORT, 0);
  glVertexArrayAttribBinding(vertex_array_, 5, 5);
  glEnableVertexArrayAttrib(vertex_array_, 5);

  const ChunkView submeshes = require(bundle, chunk::submeshes), materials = require(bundle, chunk::materials);
  submeshes_.clear();
  for (std::uint64_t s = 0; s < submeshes.rows; ++s) {
    const SubmeshRecord& r = submeshes.as<SubmeshRecord>()[s];
    submeshes_.push_back({3 * r.first_triangle, 3 * r.triangle_count, r.material,
                          bundle.has_representation_sets() ? r.reserved : 0u});  // 1.2: the set index
  }
  materials_.assign(materials.as<MaterialRecord>(), materials.as<MaterialRecord>() + materials.rows);

  if (!textures_.empty()) glDeleteTextures(GLsizei(textures_.size()), textures_.data());
  textures_.clear();
  if (bundle.has(chunk::textures)) {
    const ChunkView records = require(bundle, chunk::textures), data = require(bundle, chunk::texel_data);
    for (std::uint64_t t = 0; t < records.rows; ++t) {
      const TextureRecord& r = records.as<TextureRecord>()[t];
      unsigned texture = 0;
      glCreateTextures(GL_TEXTURE_2D, 1, &texture);
      const GLenum format = r.format == std::uint32_t(TextureFormat::albedo_srgb8) ? GL_SRGB8_ALPHA8 : GL_RGBA8;
      glTextureStorage2D(texture, GLsizei(r.levels), format, GLsizei(r.width), GLsizei(r.height));
      std::uint64_t offset = 0;
      for (std::uint32_t level = 0; level < r.levels; ++level) {
        const std::uint32_t w = std::max(1u, r.width >> level), h = std::max(1u, r.height >> level);
        glTextureSubImage2D(texture, GLint(level), 0, 0, GLsizei(w), GLsizei(h), GL_RGBA, GL_UNSIGNED_BYTE,
                            data.data + r.data_offset + offset);
        offset = align_up(offset + std::uint64_t(w) * h * 4);
      }
      glTextureParameteri(texture, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
      glTextureParameteri(texture, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
      glTextureParameteri(texture, GL_TEXTURE_WRAP_S, GL_REPEAT);
      glTextureParameteri(texture, GL_TEXTURE_WRAP_T, GL_REPEAT);
      textures_.push_back(texture);
    }
  }

  // Every page's layers in one array: slice page * layers + layer (docs/bundle-format.md).
  auto make_array = [&](unsigned& texture, const ChunkView& view, int layers_per_page) {
    make_layer_array(texture, view.data, view.element_type, lightmap.width, lightmap.height,
                     layers_per_page * int(bundle.page_count()));
  };
  const int coefficients = visibility_order_ * visibility_order_;
  release_sets();
  has_raw_ = bundle.has(chunk::visibility_raw) && !bundle.has_representation_sets();
  if (has_raw_) make_array(visibility_texture_, require(bundle, chunk::visibility_raw), int(layer_count(coefficients)));
  // the reader allows the transfer with one unpaged lightmap only
  has_indirect_ = bundle.has(chunk::indirect_transfer) || bundle.has(chunk::indirect_mean);
  indirect_components_ = 0;
  indirect_mean_basis_.clear();
  if (bundle.has(chunk::indirect_transfer)) {
    const ChunkView transfer = require(bundle, chunk::indirect_transfer);
    make_layer_array(indirect_texture_, transfer.data, transfer.element_type, lightmap.width,
                     lightmap.height, int(layer_count(27)));
  } else if (has_indirect_) {
    const ChunkView mean = require(bundle, chunk::indirect_mean), basis = require(bundle, chunk::indirect_basis);
    const ChunkView weights = require(bundle, chunk::indirect_weights);
    indirect_components_ = int(basis.rows);
    indirect_mean_basis_.assign(mean.as<float>(), mean.as<float>() + 27);
    indirect_mean_basis_.insert(indirect_mean_basis_.end(), basis.as<float>(), basis.as<float>() + basis.rows * 27);
    make_layer_array(indirect_texture_, weights.data, weights.element_type, lightmap.width, lightmap.height,
                     int(layer_count(basis.rows)));
  }
  pca_components_ = 0;
  if (bundle.has_representation_sets()) {
    load_sets(bundle);
  } else if (bundle.has(chunk::pca_mean)) {
    const ChunkView mean = require(bundle, chunk::pca_mean), basis = require(bundle, chunk::pca_basis);
    pca_components_ = int(basis.rows);
    make_array(pca_texture_, require(bundle, chunk::pca_weights), int(layer_count(basis.rows)));
    pca_vectors_input_.assign(mean.as<float>(), mean.as<float>() + coefficients);
    pca_vectors_input_.insert(pca_vectors_input_.end(), basis.as<float>(), basis.as<float>() + basis.rows * coefficients);
  }

  create_lh_texture();
  lighting_.clear();
  sun_enabled_ = false;  // a new bundle starts unlit, the analytic sun off as well as the SH lighting
  sun_irradiance_ = {0, 0, 0};
  build_lh_table();
  check_gl("bundle upload");
}

void Renderer::load_sets(const BundleReader& bundle) {
  // Each set's slice of the shared chunks starts at the row the reader derived for it.
  auto slice = [&](std::uint32_t fourcc, std::uint64_t row) {
    const ChunkView view = require(bundle, fourcc);
    return view.data + row * view.columns * element_size(std::uint16_t(view.element_type));
  };
  for (const RepresentationSet& set : bundle.representation_sets()) {
    SetResources resources;
    const RepresentationSetRecord& r = set.record;
    resources.kind = RepresentationKind(r.kind);
    resources.visibility_order = int(r.visibility_order);
    resources.components = int(r.components);
    const int coefficients = resources.visibility_order * resources.visibility_order;
    if (resources.kind == RepresentationKind::vertex) {
      // float32 in the storage buffer whatever VTXV stores (float16 is widened here, once)
      resources.layers_per_page = int(layer_count(std::uint64_t(coefficients)));
      resources.first_vertex = int(r.width);
      const ChunkView values = require(bundle, chunk::vertex_visibility);
      const std::size_t count = std::size_t(r.height) * std::size_t(resources.layers_per_page) * 4;
      std::vector<float> widened(count);
      const std::uint8_t* start = slice(chunk::vertex_visibility, set.vertex_row);
      if (values.element_type == ElementType::f16) {
        for (std::size_t i = 0; i < count; ++i) {
          std::uint16_t bits;
          std::memcpy(&bits, start + 2 * i, 2);
          widened[i] = half_to_float(bits);
        }
      } else {
        std::memcpy(widened.data(), start, count * sizeof(float));
      }
      glCreateBuffers(1, &resources.vertex_buffer);
      glNamedBufferStorage(resources.vertex_buffer, GLsizeiptr(count * sizeof(float)), widened.data(), 0);
      ensure_vertex_program();
    } else if (resources.kind == RepresentationKind::raw) {
      resources.layers_per_page = int(layer_count(std::uint64_t(coefficients)));
      make_layer_array(resources.texture, slice(chunk::visibility_raw, set.visibility_row),
                       require(bundle, chunk::visibility_raw).element_type, r.width, r.height,
                       resources.layers_per_page * int(r.pages));
    } else if (resources.kind == RepresentationKind::pca || resources.kind == RepresentationKind::cpca) {
      resources.layers_per_page = int(layer_count(r.components));
      make_layer_array(resources.texture, slice(chunk::pca_weights, set.pca_weights_row), ElementType::f16,
                       r.width, r.height, resources.layers_per_page * int(r.pages));
      // PCA: the mean, then M basis rows; CPCA: that for each cluster in turn (PCAM holds the
      // K means one after another, PCAB the K bases)
      resources.clusters = resources.kind == RepresentationKind::cpca ? int(r.clusters) : 1;
      const float* mean = reinterpret_cast<const float*>(slice(chunk::pca_mean, set.pca_mean_row));
      const float* basis = reinterpret_cast<const float*>(slice(chunk::pca_basis, set.pca_basis_row));
      const std::size_t basis_values = std::size_t(r.components) * coefficients;
      for (int k = 0; k < resources.clusters; ++k) {
        resources.pca_vectors_input.insert(resources.pca_vectors_input.end(), mean + k * coefficients,
                                           mean + (k + 1) * coefficients);
        resources.pca_vectors_input.insert(resources.pca_vectors_input.end(), basis + k * basis_values,
                                           basis + (k + 1) * basis_values);
      }
      glCreateBuffers(1, &resources.pca_buffer);
      if (resources.kind == RepresentationKind::cpca) {
        glCreateTextures(GL_TEXTURE_2D_ARRAY, 1, &resources.cluster_texture);
        glTextureStorage3D(resources.cluster_texture, 1, GL_R8UI, GLsizei(r.width), GLsizei(r.height), GLsizei(r.pages));
        glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
        glTextureSubImage3D(resources.cluster_texture, 0, 0, 0, 0, GLsizei(r.width), GLsizei(r.height),
                            GLsizei(r.pages), GL_RED_INTEGER, GL_UNSIGNED_BYTE,
                            slice(chunk::cpca_clusters, set.cluster_row));
        glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
        for (GLenum wrap : {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T})
          glTextureParameteri(resources.cluster_texture, wrap, GL_CLAMP_TO_EDGE);
        glTextureParameteri(resources.cluster_texture, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
        glTextureParameteri(resources.cluster_texture, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
      }
    }
    sets_.push_back(std::move(resources));
  }
}

void Renderer::release_sets() {
  for (SetResources& set : sets_) {
    if (set.texture) glDeleteTextures(1, &set.texture);
    if (set.cluster_texture) glDeleteTextures(1, &set.cluster_texture);
    if (set.pca_buffer) glDeleteBuffers(1, &set.pca_buffer);
    if (set.vertex_buffer) glDeleteBuffers(1, &set.vertex_buffer);
  }
  sets_.clear();
}

RenderMethod Renderer::default_method() const {
  if (!sets_.empty()) return RenderMethod::per_mesh;
  return has_raw_ ? RenderMethod::raw : RenderMethod::pca;
}

void Renderer::create_lh_texture() {
  if (lh_texture_) glDeleteTextures(1, &lh_texture_);
  glCreateTextures(GL_TEXTURE_2D_ARRAY, 1, &lh_texture_);
  const LhLayout layout = make_lh_layout(lh_parameterization_, lh_resolution_);
  const std::uint64_t coefficients = std::uint64_t(visibility_order_) * visibility_order_;
  const GLsizei layers = GLsizei(3 * layer_count(coefficients));
  glTextureStorage3D(lh_texture_, 1, lh_half_ ? GL_RGBA16F : GL_RGBA32F, layout.width, layout.height, layers);
  for (GLenum wrap : {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T}) glTextureParameteri(lh_texture_, wrap, GL_CLAMP_TO_EDGE);
  glTextureParameteri(lh_texture_, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTextureParameteri(lh_texture_, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  // the upload buffer: two regions of one table each, mapped once for the renderer's life
  release_lh_upload();
  lh_plane_stride_ = lh_upload_plane_stride(layout, lh_half_);
  lh_region_bytes_ = lh_plane_stride_ * std::size_t(layers) * 4 * (lh_half_ ? 2 : 4);
  lh_region_bytes_ = (lh_region_bytes_ + 255) & ~std::size_t(255);
  const GLbitfield flags = GL_MAP_WRITE_BIT | GL_MAP_PERSISTENT_BIT | GL_MAP_COHERENT_BIT;
  glCreateBuffers(1, &lh_upload_buffer_);
  glNamedBufferStorage(lh_upload_buffer_, GLsizeiptr(2 * lh_region_bytes_), nullptr, flags);
  lh_upload_mapping_ = glMapNamedBufferRange(lh_upload_buffer_, 0, GLsizeiptr(2 * lh_region_bytes_), flags);
  if (!lh_upload_mapping_) throw std::runtime_error("the LH table's upload buffer could not be mapped");
  lh_region_ = 0;
}

void Renderer::release_lh_upload() {
  for (void*& fence : lh_fences_)
    if (fence) {
      glDeleteSync(static_cast<GLsync>(fence));
      fence = nullptr;
    }
  if (lh_upload_buffer_) {
    if (lh_upload_mapping_) glUnmapNamedBuffer(lh_upload_buffer_);
    glDeleteBuffers(1, &lh_upload_buffer_);
  }
  lh_upload_buffer_ = 0;
  lh_upload_mapping_ = nullptr;
}

void Renderer::set_lh_half_precision(bool half) {
  if (half == lh_half_) return;
  lh_half_ = half;
  rebuild_lh_table("the LH table's precision");
}

void Renderer::set_lh_parameterization(LhParameterization parameterization) {
  if (parameterization == lh_parameterization_) return;
  lh_parameterization_ = parameterization;
  rebuild_lh_table("the LH table's parameterisation");
}

void Renderer::set_lh_resolution(int resolution) {
  if (resolution < 2 || resolution > 256)
    throw std::invalid_argument("LH table resolution must be 2..256 texels per tile side, got " +
                                std::to_string(resolution));
  if (resolution == lh_resolution_) return;
  lh_resolution_ = resolution;
  rebuild_lh_table("the LH table's resolution");
}

// After a change of the table's layout, size or precision: its texture and table made
// again for the loaded bundle (none yet: nothing to do), the lighting kept.
void Renderer::rebuild_lh_table(const char* what) {
  if (!lh_table_) return;
  create_lh_texture();
  build_lh_table();
  check_gl(what);
}

void Renderer::build_lh_table() {
  // Keep the lighting across a change of cosine order (it is re-cut to the new order).
  const std::vector<float> previous = lighting_;
  const int previous_order = lh_table_ ? lh_table_->lighting_order() : 0;
  lh_table_ = std::make_unique<LhTable>(make_lh_layout(lh_parameterization_, lh_resolution_),
                                        visibility_order_, cosine_order_);
  cosine_scales_ = cosine_scales(cosine_order_);
  // PCA with N_H = 3: the shader's uniform block of (kMaxPcaComponents + 1) x 9 vec4; higher
  // orders, and CPCA at every order: a storage buffer of its vectors
  auto allocate = [&](unsigned buffer, int vectors, bool uniform_block) {
    const GLsizeiptr bytes = uniform_block ? (kMaxPcaComponents + 1) * 9 * 16
                                           : GLsizeiptr(vectors) * cosine_order_ * cosine_order_ * 16;
    glNamedBufferData(buffer, bytes, nullptr, GL_DYNAMIC_DRAW);
  };
  if (pca_components_ > 0) {
    if (!pca_buffer_) glCreateBuffers(1, &pca_buffer_);
    allocate(pca_buffer_, pca_components_ + 1, cosine_order_ == 3);
  }
  for (const SetResources& set : sets_)
    if (set.pca_buffer)
      allocate(set.pca_buffer, set.clusters * (set.components + 1),
               cosine_order_ == 3 && set.kind == RepresentationKind::pca);
  if (previous.empty()) {
    lighting_.assign(std::size_t(lh_table_->lighting_order()) * lh_table_->lighting_order() * 3, 0.0f);
    set_lighting(lighting_.data(), lh_table_->lighting_order());
  } else {
    set_lighting(previous.data(), previous_order);
  }
}

void Renderer::set_cosine_order(int cosine_order) {
  if (!is_cosine_order(cosine_order))
    throw std::invalid_argument("cosine order must be 3, 5 or 7, got " + std::to_string(cosine_order));
  if (cosine_order == cosine_order_) return;
  cosine_order_ = cosine_order;
  if (lh_table_) build_lh_table();
}

void Renderer::set_camera(const Camera& camera) {
  view_projection(camera, float(width_) / float(height_), view_projection_);
  eye_ = camera.eye;
}

void Renderer::set_environment(const float* rgb, int width, int height) {
  auto environment = std::make_unique<EnvironmentBackground>(rgb, width, height);  // throws for a bad size
  environment_ = std::move(environment);
  check_gl("the environment upload");
}

std::vector<float> Renderer::lh_texture_layers() const {
  if (!lh_table_) return {};
  const std::size_t layers = 3 * layer_count(std::uint64_t(visibility_order_) * visibility_order_);
  std::vector<float> out(layers * lh_table_->texel_count() * 4);
  glGetTextureImage(lh_texture_, 0, GL_RGBA, GL_FLOAT, GLsizei(out.size() * sizeof(float)), out.data());
  return out;
}

void Renderer::upload_lh_table() {
  // The update writes the table once, in the texture's layers (colour * L + g, texel, 4) and
  // precision, straight into this frame's region of the mapped upload buffer
  // (LhTable::update_layers); the region's last upload must be done with it first (its fence).
  const std::size_t layers = lh_table_->plane_count();
  if (void*& fence = lh_fences_[lh_region_]) {
    glClientWaitSync(static_cast<GLsync>(fence), GL_SYNC_FLUSH_COMMANDS_BIT, GLuint64(1000000000));
    glDeleteSync(static_cast<GLsync>(fence));
    fence = nullptr;
  }
  unsigned char* region = static_cast<unsigned char*>(lh_upload_mapping_) + std::size_t(lh_region_) * lh_region_bytes_;
  lh_table_->update_layers(lighting_.data(), region, lh_half_, lh_path_, lh_plane_stride_);
  glBindBuffer(GL_PIXEL_UNPACK_BUFFER, lh_upload_buffer_);
  // planes lh_plane_stride_ texels apart: whole rows past the layout's height
  glPixelStorei(GL_UNPACK_IMAGE_HEIGHT, GLint(lh_plane_stride_ / std::size_t(lh_table_->layout().width)));
  glTextureSubImage3D(lh_texture_, 0, 0, 0, 0, lh_table_->layout().width, lh_table_->layout().height,
                      GLsizei(layers), GL_RGBA, lh_half_ ? GL_HALF_FLOAT : GL_FLOAT,
                      reinterpret_cast<const void*>(std::uintptr_t(lh_region_) * lh_region_bytes_));
  glPixelStorei(GL_UNPACK_IMAGE_HEIGHT, 0);
  glBindBuffer(GL_PIXEL_UNPACK_BUFFER, 0);
  lh_fences_[lh_region_] = glFenceSync(GL_SYNC_GPU_COMMANDS_COMPLETE, 0);
  lh_region_ = 1 - lh_region_;
}

void Renderer::set_lighting(const float* coefficients, int order, bool update_tables) {
  if (!lh_table_) throw std::runtime_error("set_lighting: load a bundle first");
  const int needed = lh_table_->lighting_order() * lh_table_->lighting_order();
  const int given = order * order;
  std::vector<float> lighting(std::size_t(needed) * 3, 0.0f);
  std::copy(coefficients, coefficients + std::size_t(std::min(needed, given)) * 3, lighting.begin());
  lighting_ = lighting;
  std::fill(irradiance_, irradiance_ + 27, 0.0f);
  std::copy(lighting.begin(), lighting.begin() + std::min(9, needed) * 3, irradiance_);
  if (!update_tables) return;
  auto start = std::chrono::steady_clock::now();
  upload_lh_table();
  timings_.lh_update_us = microseconds_since(start);
  start = std::chrono::steady_clock::now();
  update_sun_buffers();
  timings_.pca_update_us = microseconds_since(start);
}

void Renderer::update_sun_buffers() {
  if (pca_components_ > 0) update_pca_buffer(pca_buffer_, visibility_order_, pca_components_ + 1, pca_vectors_input_);
  for (const SetResources& set : sets_)
    if (set.pca_buffer)
      update_pca_buffer(set.pca_buffer, set.visibility_order, set.clusters * (set.components + 1),
                        set.pca_vectors_input);
}

void Renderer::set_sun(const std::array<float, 3>& direction, const std::array<float, 3>& irradiance,
                       ShWindowKind window) {
  if (window == ShWindowKind::nonnegative)
    throw std::invalid_argument("set_sun: the visibility window must be none, hann, lanczos or sinc4");
  for (float value : direction)
    if (!std::isfinite(value)) throw std::invalid_argument("set_sun: the direction must be finite");
  for (float value : irradiance)
    if (!std::isfinite(value) || value < 0.0f) throw std::invalid_argument("set_sun: the irradiance must be finite and >= 0");
  const double length = std::sqrt(double(direction[0]) * direction[0] + double(direction[1]) * direction[1] +
                                  double(direction[2]) * direction[2]);
  sun_enabled_ = (irradiance[0] > 0.0f || irradiance[1] > 0.0f || irradiance[2] > 0.0f) && length > 0.0;
  sun_irradiance_ = sun_enabled_ ? irradiance : std::array<float, 3>{0, 0, 0};
  sun_window_ = window;
  if (length > 0.0)
    for (int a = 0; a < 3; ++a) sun_direction_[std::size_t(a)] = float(direction[std::size_t(a)] / length);
  // w_l y_i(s) at every visibility order: a set of order n uses its own window, not the bundle's
  std::vector<double> y(64);
  sh_evaluate<double>(kMaxVisibilityOrder, sun_direction_[0], sun_direction_[1], sun_direction_[2], y.data());
  for (int order = kMinVisibilityOrder; order <= kMaxVisibilityOrder; ++order) {
    const std::vector<double> weights = sh_window_weights(window, order);
    std::array<float, 64>& out = sun_sh_[std::size_t(order)];
    out.fill(0.0f);
    for (int l = 0; l < order; ++l)
      for (int i = l * l; i < (l + 1) * (l + 1); ++i) out[std::size_t(i)] = float(weights[std::size_t(l)] * y[std::size_t(i)]);
  }
  if (lh_table_) update_sun_buffers();
}

void Renderer::set_sun_shadow_map(int resolution) {
  if (resolution == 0) {
    sun_shadow_.reset();
    return;
  }
  if (!sun_shadow_ || sun_shadow_->resolution() != resolution) {
    auto map = std::make_unique<SunShadowMap>(resolution);  // throws std::invalid_argument for a bad size
    sun_shadow_ = std::move(map);
  }
  check_gl("the sun's shadow map");
}

int Renderer::sun_shadow_map_resolution() const { return sun_shadow_ ? sun_shadow_->resolution() : 0; }

void Renderer::draw_sun_shadow_map() {
  sun_shadow_->fit(bounds_centre_, bounds_radius_, sun_direction_);
  glBindFramebuffer(GL_FRAMEBUFFER, sun_shadow_->framebuffer());
  glViewport(0, 0, sun_shadow_->resolution(), sun_shadow_->resolution());
  glEnable(GL_DEPTH_TEST);
  glClear(GL_DEPTH_BUFFER_BIT);
  glEnable(GL_POLYGON_OFFSET_FILL);
  glPolygonOffset(2.0f, 2.0f);  // slope-scaled: surfaces seen at a grazing angle from the sun need the most
  glUseProgram(depth_program_);
  glBindVertexArray(vertex_array_);
  glUniformMatrix4fv(glGetUniformLocation(depth_program_, "view_projection"), 1, GL_FALSE, sun_shadow_->light_matrix());
  for (const Submesh& s : submeshes_)
    glDrawElements(GL_TRIANGLES, GLsizei(s.index_count), GL_UNSIGNED_INT,
                   reinterpret_cast<const void*>(std::uintptr_t(s.first_index) * sizeof(std::uint32_t)));
  glDisable(GL_POLYGON_OFFSET_FILL);
}

const float* Renderer::sun_visibility_sh(int visibility_order) const {
  return sun_sh_[std::size_t(std::clamp(visibility_order, kMinVisibilityOrder, kMaxVisibilityOrder))].data();
}

// c_m = M_L^T b_m for the mean and every basis vector of order `visibility_order`: the
// lighting's first (N + N_H - 1)^2 coefficients are the lighting of that order, so a set of
// a lower order than the table's reads a prefix of the same lighting.
// A CPCA set's K (M + 1) vectors are computed alike, cluster after cluster.
void Renderer::update_pca_buffer(unsigned buffer, int visibility_order, int vector_count, const std::vector<float>& input) {
  const std::size_t count = std::size_t(vector_count), terms = std::size_t(cosine_order_) * cosine_order_;
  std::vector<float> vectors(count * terms * 3);
  pca_lighting_vectors(lighting_.data(), visibility_order, cosine_order_, input.data(), count, vectors.data());
  std::vector<float> packed(count * terms * 4, 0.0f);
  for (std::size_t e = 0; e < count * terms; ++e)
    for (int c = 0; c < 3; ++c) packed[e * 4 + std::size_t(c)] = vectors[e * 3 + std::size_t(c)];
  // the sun's visibility, V(s) = c_0 + Σ_m w_m c_m with c_m = b_m . (w y(s)): in the unused
  // fourth lane of each vector's first term (b_0 is the mean)
  if (sun_enabled_) {
    const std::size_t coefficients = std::size_t(visibility_order) * visibility_order;
    const float* sun = sun_visibility_sh(visibility_order);
    for (std::size_t m = 0; m < count; ++m) {
      double dot = 0.0;
      for (std::size_t i = 0; i < coefficients; ++i) dot += double(input[m * coefficients + i]) * sun[i];
      packed[m * terms * 4 + 3] = float(dot);
    }
  }
  glNamedBufferSubData(buffer, 0, GLsizeiptr(packed.size() * sizeof(float)), packed.data());
}

// The frame's uniforms of `program` (the scene program, or its vertex-set variant): the same
// values for both, so that a per-mesh frame draws every set under one lighting and camera.
void Renderer::set_frame_uniforms(unsigned program, RenderMethod method, bool shadow_mapped, bool bounced) {
  const ProgramUniforms u{program};
  u.integer("method", int(method));
  u.matrix("view_projection", view_projection_);
  u.integer("visibility_order", visibility_order_);
  u.integer("pca_components", pca_components_);
  u.integer("lh_resolution", lh_table_->layout().resolution);
  u.integer("lh_layout", int(lh_parameterization_));  // the shader's numbering
  const int lh_layers = int(layer_count(std::uint64_t(visibility_order_) * visibility_order_));
  u.integer("lh_layers", lh_layers);
  u.integer("visibility_layers", lh_layers);
  u.integer("representation_set", 0);
  u.integer("sun_enabled", sun_enabled_ ? 1 : 0);
  u.vec3s("sun_direction", 1, sun_direction_.data());
  u.vec3s("sun_irradiance", 1, sun_irradiance_.data());
  u.vec4s("sun_visibility", 16, sun_visibility_sh(visibility_order_));
  u.integer("sun_shadow_mapped", shadow_mapped ? 1 : 0);
  if (shadow_mapped) {
    u.matrix("sun_light_matrix", sun_shadow_->light_matrix());
    u.real("sun_shadow_normal_offset", sun_shadow_->normal_offset());
  }
  u.integer("base_level_only", base_level_only_ ? 1 : 0);
  u.vec3s("irradiance_light", 9, irradiance_);
  u.integer("indirect_enabled", bounced ? 1 : 0);
  if (bounced) {
    // the bounced light sees the whole lighting: the SH and, when it is separate, the sun
    float light[27];
    std::copy(irradiance_, irradiance_ + 27, light);
    if (sun_enabled_) {
      double y[9];
      sh_evaluate<double>(3, sun_direction_[0], sun_direction_[1], sun_direction_[2], y);
      for (int j = 0; j < 9; ++j)
        for (int c = 0; c < 3; ++c) light[3 * j + c] += float(sun_irradiance_[std::size_t(c)] * y[j]);
    }
    u.vec3s("indirect_light", 9, light);
    u.integer("indirect_components", indirect_components_);
    if (indirect_components_ > 0) {
      // d_m,c = Σ_j L'_cj v_m,(9c + j) for the mean (m = 0) and each basis row
      std::vector<float> vectors(std::size_t(indirect_components_ + 1) * 3, 0.0f);
      for (int m = 0; m <= indirect_components_; ++m)
        for (int c = 0; c < 3; ++c) {
          double sum = 0.0;
          for (int j = 0; j < 9; ++j)
            sum += double(light[3 * j + c]) * indirect_mean_basis_[std::size_t(m) * 27 + std::size_t(9 * c + j)];
          vectors[std::size_t(m) * 3 + std::size_t(c)] = float(sum);
        }
      u.vec3s("indirect_vectors", indirect_components_ + 1, vectors.data());
    }
  }
  u.integer("cosine_order", cosine_order_);
  u.reals("cosine_scale", int(cosine_scales_.size()), cosine_scales_.data());
}

void Renderer::render(RenderMethod method) {
  if (!lh_table_) throw std::runtime_error("render: load a bundle first");
  const bool needs_raw =
      method == RenderMethod::raw || method == RenderMethod::ambient_occlusion || method == RenderMethod::classic_prt;
  if (!sets_.empty() && (needs_raw || method == RenderMethod::pca))
    throw std::runtime_error("render: this bundle stores a representation per mesh (format 1.2): draw per_mesh");
  if (sets_.empty() && method == RenderMethod::per_mesh)
    throw std::runtime_error("render: per_mesh needs a bundle with representation sets; draw raw or pca");
  if (needs_raw && !has_raw_) throw std::runtime_error("render: this bundle has no raw visibility");
  if (method == RenderMethod::pca && pca_components_ == 0) throw std::runtime_error("render: this bundle has no PCA visibility");
  const auto start = std::chrono::steady_clock::now();
  timings_.frame += 1;
  frame_timer_->begin(timings_.frame);
  // only the methods with visibility take the sun's V from the map (unshadowed, AO and the
  // debug outputs never read it: no depth pass for them)
  const bool shadow_mapped = sun_enabled_ && sun_shadow_ &&
                             (method == RenderMethod::raw || method == RenderMethod::pca ||
                              method == RenderMethod::classic_prt || method == RenderMethod::unoccluded ||
                              method == RenderMethod::per_mesh);
  if (shadow_mapped) draw_sun_shadow_map();
  glBindFramebuffer(GL_FRAMEBUFFER, framebuffer_);
  glViewport(0, 0, width_, height_);
  glEnable(GL_DEPTH_TEST);
  glEnable(GL_FRAMEBUFFER_SRGB);  // no effect on a float target: output stays linear
  const float clear[4] = {0, 0, 0, 0};
  glClearBufferfv(GL_COLOR, 0, clear);
  glClear(GL_DEPTH_BUFFER_BIT);
  const bool bounced = indirect() && (method == RenderMethod::raw || method == RenderMethod::pca ||
                                      method == RenderMethod::classic_prt || method == RenderMethod::unoccluded);
  set_frame_uniforms(program_, method, shadow_mapped, bounced);
  if (vertex_program_ && method == RenderMethod::per_mesh) set_frame_uniforms(vertex_program_, method, shadow_mapped, false);
  if (shadow_mapped) glBindTextureUnit(5, sun_shadow_->texture());
  if (bounced) glBindTextureUnit(6, indirect_texture_);
  glUseProgram(program_);
  glBindVertexArray(vertex_array_);
  glBindTextureUnit(2, visibility_texture_);
  glBindTextureUnit(3, lh_texture_);
  glBindTextureUnit(4, pca_texture_);
  if (pca_buffer_) {
    if (cosine_order_ == 3) glBindBufferBase(GL_UNIFORM_BUFFER, 0, pca_buffer_);
    else glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, pca_buffer_);
  }
  unsigned current = program_;
  for (const Submesh& s : submeshes_) {
    if (method == RenderMethod::per_mesh) {
      // this submesh's set: its lightmap (or vertices), its representation, its PCA lighting vectors
      const SetResources& set = sets_[s.representation_set];
      const unsigned program = set.kind == RepresentationKind::vertex ? vertex_program_ : program_;
      if (program != current) glUseProgram(current = program);
      const ProgramUniforms uniforms{program};
      const int drawn = set.kind == RepresentationKind::raw || set.kind == RepresentationKind::vertex
                            ? int(RenderMethod::raw)
                        : set.kind == RepresentationKind::pca  ? int(RenderMethod::pca)
                        : set.kind == RepresentationKind::cpca ? kCpcaSetShaderCode
                                                               : int(RenderMethod::unoccluded);
      uniforms.integer("method", drawn);
      uniforms.integer("visibility_order", set.visibility_order);
      uniforms.integer("visibility_layers", set.layers_per_page);
      uniforms.integer("pca_components", set.components);
      uniforms.vec4s("sun_visibility", 16, sun_visibility_sh(set.visibility_order));
      if (set.kind == RepresentationKind::vertex) {
        uniforms.integer("vertex_first", set.first_vertex);
        glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3, set.vertex_buffer);
      } else {
        glBindTextureUnit(set.kind == RepresentationKind::raw ? 2 : 4, set.texture);
      }
      if (set.kind == RepresentationKind::cpca) {
        glBindTextureUnit(7, set.cluster_texture);
        glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, set.pca_buffer);
      } else if (set.pca_buffer) {
        if (cosine_order_ == 3) glBindBufferBase(GL_UNIFORM_BUFFER, 0, set.pca_buffer);
        else glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, set.pca_buffer);
      }
    }
    ProgramUniforms{current}.integer("representation_set", int(s.representation_set));
    draw_submesh(s, current);
  }
  if (environment_ && int(method) < int(RenderMethod::uv0)) {  // the shading methods, not the debug outputs
    float inverse[16];
    inverse4(view_projection_, inverse);
    // the disc's radiance: its irradiance over its solid angle (sky.h's, 0.53 degrees across)
    const std::array<float, 3> disc = {float(sun_irradiance_[0] / kSunSolidAngle), float(sun_irradiance_[1] / kSunSolidAngle),
                                       float(sun_irradiance_[2] / kSunSolidAngle)};
    environment_->draw(inverse, eye_, sun_direction_, disc, float(1.0 - kSunSolidAngle / (2.0 * 3.14159265358979)));
  }
  frame_timer_->end();
  if (finish_frames_) glFinish();
  else glFlush();  // the frame starts on the GPU now, not when the next one fills the queue
  timings_.draw_us = microseconds_since(start);
  frame_timer_->poll(finish_frames_);
  timings_.gpu_draw_us = frame_timer_->latest().microseconds;
  timings_.gpu_frame = frame_timer_->latest().frame;
  check_gl("render");
}

void Renderer::finish() {
  glFinish();
  frame_timer_->poll(true);
  timings_.gpu_draw_us = frame_timer_->latest().microseconds;
  timings_.gpu_frame = frame_timer_->latest().frame;
}

std::vector<GpuFrameTime> Renderer::take_gpu_frame_times() { return frame_timer_->take_completed(); }

void Renderer::draw_submesh(const Submesh& s, unsigned program) {
  const MaterialRecord& m = materials_[s.material];
  const ProgramUniforms u{program};
  u.integer("material_index", int(s.material));
  u.vec4s("albedo_colour", 1, m.albedo);
  u.vec2s("uv_scale", 1, m.uv_scale);
  u.vec2s("uv_offset", 1, m.uv_offset);
  u.integer("has_albedo_map", m.albedo_texture >= 0);
  u.integer("has_normal_map", m.normal_texture >= 0);
  u.real("normal_strength", m.normal_strength);
  glBindTextureUnit(0, m.albedo_texture >= 0 ? textures_[std::size_t(m.albedo_texture)] : 0);
  glBindTextureUnit(1, m.normal_texture >= 0 ? textures_[std::size_t(m.normal_texture)] : 0);
  glDrawElements(GL_TRIANGLES, GLsizei(s.index_count), GL_UNSIGNED_INT,
                 reinterpret_cast<const void*>(std::uintptr_t(s.first_index) * sizeof(std::uint32_t)));
}

void Renderer::read_pixels(float* rgba) const {
  std::vector<float> rows(std::size_t(width_) * height_ * 4);
  glNamedFramebufferReadBuffer(framebuffer_, GL_COLOR_ATTACHMENT0);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, framebuffer_);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, width_, height_, GL_RGBA, GL_FLOAT, rows.data());
  const std::size_t row = std::size_t(width_) * 4;
  for (int y = 0; y < height_; ++y)  // GL's first row is the bottom one
    std::memcpy(rgba + std::size_t(y) * row, &rows[std::size_t(height_ - 1 - y) * row], row * sizeof(float));
}

}  // namespace prt
