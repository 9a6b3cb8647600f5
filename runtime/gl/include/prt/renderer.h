// The OpenGL 4.5 renderer of PRT bundles: normal-mapped surfaces with precomputed
// visibility, drawn by every method of render_method.h (ours raw and PCA, the baselines,
// the debug outputs) from the same shaders (runtime/gl/shaders/prt.frag).
//
// Linear radiance goes to an RGBA32F framebuffer; read it back as float rows, top first.
// A GL context must be current (gl_context.h) for every call, the destructor included.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "prt/bundle_reader.h"
#include "prt/environment.h"
#include "prt/frame_timer.h"
#include "prt/lh_table.h"
#include "prt/render_method.h"
#include "prt/sh_window.h"
#include "prt/sun_shadow.h"

namespace prt {


// PCA components the renderer draws: with N_H = 3 the shader's uniform block holds the mean
// and up to 64 basis vectors (65 x 9 RGB vectors).
inline constexpr int kMaxPcaComponents = 64;

struct Camera {
  std::array<float, 3> eye{0, 1.5f, 4}, target{0, 0.5f, 0}, up{0, 1, 0};
  float vertical_fov_degrees = 50.0f, near_plane = 0.05f, far_plane = 200.0f;
};

struct FrameTimings {
  // CPU wall clock. draw_us includes the frame's glFinish unless the renderer pipelines its
  // frames (set_finish_frames(false)): then it is the time to submit the frame's commands.
  double lh_update_us = 0, pca_update_us = 0, draw_us = 0;
  std::int64_t frame = -1;  // this frame's number (render() counts from 0)
  // The draw on the GL's own clock: a GL_TIME_ELAPSED query around a frame's commands
  // (shadow map, scene, background), of frame gpu_frame, the newest whose query has
  // completed (frame_timer.h: never waited for). With glFinish after every frame that is
  // this frame; pipelined it is a frame or two before it (-1 while none has completed). On a
  // GPU that is the GPU's time; on llvmpipe it covers only part of the work (2.7 ms of a
  // 40 ms frame in one measurement): trust draw_us there (prt.render.trusted_clock).
  double gpu_draw_us = 0;
  std::int64_t gpu_frame = -1;
};


class Renderer {
 public:
  Renderer(int width, int height);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Uploads everything the methods need. A bundle this renderer cannot draw (a missing
  // chunk, more than kMaxPcaComponents components, textures beyond the GL's limits) throws
  // std::invalid_argument naming the problem before anything changes: the renderer keeps
  // the bundle it had. GL failures during the upload throw std::runtime_error.
  void load_bundle(const BundleReader& bundle);
  void set_camera(const Camera& camera);
  // RGB SH lighting, `order` bands (any order; coefficients past what the table needs are
  // ignored, missing ones are zero). Rebuilds the LH table and the PCA vectors unless
  // `update_tables` is false (the benchmark's "without LH update").
  void set_lighting(const float* coefficients, int order, bool update_tables = true);
  // The sun as a light of its own (analytic sun): per pixel, beside the SH lighting (which
  // should then hold the sky without its sun, sky.h include_sun = false),
  //   I_sun = albedo/pi E max(n.s, 0) [n_g.s > 0] clamp(V(s), 0, 1),
  //   V(s) = Σ_i w_l(i) v_i y_i(s)
  // with s the unit direction towards the sun, E its irradiance (radiance x solid angle,
  // RGB), v the baked visibility of the drawn representation (PCA: mean + Σ w_m b_m) and
  // w the band weights of `window` at the representation's order: none by default, the
  // clamp alone keeping V in [0, 1] (measured on the house against the ground truth, raw
  // order 4 at 07:00: relative RMSE 0.119 unwindowed, 0.152 Lanczos, 0.171 Hann: a window
  // blurs the sun's shadow edge further; docs/accuracy.md). Methods
  // without visibility (unshadowed, unoccluded, a none set) use V = 1; classic PRT the
  // geometric normal for n. A zero irradiance (or clear_sun) turns the term off, and so
  // does load_bundle (which also zeroes the SH lighting).
  void set_sun(const std::array<float, 3>& direction, const std::array<float, 3>& irradiance,
               ShWindowKind window = ShWindowKind::none);
  void clear_sun() { set_sun({0, 1, 0}, {0, 0, 0}); }
  bool has_sun() const { return sun_enabled_; }
  const std::array<float, 3>& sun_direction() const { return sun_direction_; }
  const std::array<float, 3>& sun_irradiance() const { return sun_irradiance_; }
  // The sun's shadow map (sun_shadow.h) in place of the reconstructed V(s) for the methods
  // with visibility (unoccluded and a "none" set included: they are open to the sky, not
  // to the sun): `resolution` texels per side (64..8192), 0 turns it off (the default).
  // Drawn each frame the sun is on, before the scene.
  void set_sun_shadow_map(int resolution);
  int sun_shadow_map_resolution() const;

  // Bounced light (a bundle with chunk INDT, or INDM/INDB/INDW, format 1.3): raw, PCA, classic
  // PRT and unoccluded add I_ind = albedo Σ_j L'_cj T_cj(uv1), T the baked order-3 transfer of
  // diffusely bounced light (docs/baker.md, "Indirect light") and L' the first nine lighting
  // coefficients plus, with the analytic sun on, the sun's own projection E y_j(s) (the sun is
  // not in the SH then, but its light bounces). PCA-compressed, T = mean + Σ_m w_m basis_m, so
  // per frame d_m,c = Σ_j L'_cj basis_m,cj and per pixel I_ind = albedo (d_0 + Σ_m w_m d_m).
  // On by default where the bundle has the transfer.
  void set_indirect(bool enabled) { indirect_enabled_ = enabled; }
  bool indirect() const { return indirect_enabled_ && has_indirect_; }
  bool has_indirect() const { return has_indirect_; }

  // The environment behind the scene (environment.h): a lat-long radiance image (height x
  // width x 3 floats, width = 2 height), plus the analytic sun's disc, drawn after the scene
  // where nothing else was, by the shading methods (not the debug outputs), with alpha 0.
  // Off by default (the tests' and the benches' images are the scene alone).
  void set_environment(const float* rgb, int width, int height);
  void clear_environment() { environment_.reset(); }
  bool has_environment() const { return bool(environment_); }

  // Order N_H of the clamped cosine in the LH table and the PCA vectors: 3 (the default),
  // 5 or 7; the lighting used is then of order N + N_H - 1. The current lighting is kept
  // (cut to the new order, or padded with zeros) and the tables rebuilt. The unshadowed baseline stays order 3.
  // Throws std::invalid_argument for other orders.
  void set_cosine_order(int cosine_order);
  int cosine_order() const { return cosine_order_; }
  // The lighting order the tables use, N + N_H - 1 (0 before a bundle is loaded).
  int lighting_order() const { return lh_table_ ? lh_table_->lighting_order() : 0; }
  void set_base_level_only(bool enabled) { base_level_only_ = enabled; }
  bool base_level_only() const { return base_level_only_; }
  void set_lh_path(LhPath path) { lh_path_ = path; }
  // The LH table's parameterisation (lh_parameterization.h): the dual paraboloid (default,
  // 2R x R texels), the octahedral map (R x R), the cube map (3R x 2R) or latitude-longitude
  // (2R x R); the table is rebuilt, the lighting kept.
  void set_lh_parameterization(LhParameterization parameterization);
  LhParameterization lh_parameterization() const { return lh_parameterization_; }
  // Texels per tile side R of the LH table (2..256; default 32, the dual paraboloid's
  // 2 x 32 x 32 = 2,048 texels). Equal texel counts across layouts: dual paraboloid and
  // latitude-longitude 32, octahedral 45, cube map 18 (docs/runtime.md). The lighting is kept.
  void set_lh_resolution(int resolution);
  int lh_resolution() const { return lh_resolution_; }
  // Storage of the LH table: float32 (RGBA32F, the default) or half (RGBA16F: half the bytes
  // to write and fetch, entries rounded to float16, relative step 2^-11). Either way the
  // update's rows are repacked once, straight into a persistently mapped, double-buffered
  // pixel-unpack buffer (converted to half there), and the texture is filled from it on the
  // GPU side: no intermediate CPU copy, no driver-side copy of a client array.
  void set_lh_half_precision(bool half);
  bool lh_half_precision() const { return lh_half_; }

  void render(RenderMethod method);
  void read_pixels(float* rgba) const;  // height x width x 4, top row first

  int width() const { return width_; }
  int height() const { return height_; }
  int visibility_order() const { return visibility_order_; }
  int pca_components() const { return pca_components_; }
  bool has_raw() const { return has_raw_; }
  // A bundle of format 1.2 with representation sets: drawn by per_mesh (and the methods
  // that need no visibility: unshadowed, unoccluded, the debug outputs).
  bool has_representation_sets() const { return !sets_.empty(); }
  // The method "ours" means for the loaded bundle: per_mesh with representation sets, else
  // raw when the bundle has it, else pca.
  RenderMethod default_method() const;
  const FrameTimings& timings() const { return timings_; }
  // Whether render() ends with glFinish (the default: draw_us is then the frame's whole
  // cost). Without it frames overlap as a game's do: the CPU submits the next while the GPU
  // draws this one, and the GL timer is read a frame or more late, never stalling.
  void set_finish_frames(bool finish) { finish_frames_ = finish; }
  bool finish_frames() const { return finish_frames_; }
  // glFinish, then every pending frame's GL time is read.
  void finish();
  // The GL times of the frames completed since the last call, in frame order.
  std::vector<GpuFrameTime> take_gpu_frame_times();
  const LhTable* lh_table() const { return lh_table_.get(); }
  std::vector<float> lh_texture_layers() const;  // what the LH texture holds, read back (for tests)

 private:
  struct Submesh {
    std::uint32_t first_index, index_count, material, representation_set;
  };
  // One representation set's GPU data: its own texture array (raw coefficients or PCA
  // weights, page-major layers) and, for PCA, its basis and per-frame lighting vectors.
  struct SetResources {
    RepresentationKind kind = RepresentationKind::none;
    int visibility_order = 0, components = 0, layers_per_page = 0;
    int clusters = 0;                      // CPCA: K
    unsigned texture = 0, pca_buffer = 0;
    unsigned cluster_texture = 0;          // CPCA: R8UI, a cluster number a texel, a layer a page
    unsigned vertex_buffer = 0;            // vertex set: float32 groups of four a vertex (storage buffer 3)
    int first_vertex = 0;                  // vertex set: the vertex its buffer starts at
    std::vector<float> pca_vectors_input;  // (M + 1) x N^2: mean, then the basis; CPCA: that per cluster
  };
  void upload_lh_table();
  void build_lh_table();
  void create_lh_texture();
  void rebuild_lh_table(const char* what);
  void load_sets(const BundleReader& bundle);
  void release_sets();
  // `vector_count` = M + 1 for PCA, K (M + 1) for CPCA
  void update_pca_buffer(unsigned buffer, int visibility_order, int vector_count, const std::vector<float>& input);
  void update_sun_buffers();
  const float* sun_visibility_sh(int visibility_order) const;
  void draw_submesh(const Submesh& submesh, unsigned program);
  void set_frame_uniforms(unsigned program, RenderMethod method, bool shadow_mapped, bool bounced);
  static std::string scene_defines();
  void ensure_vertex_program();
  void draw_sun_shadow_map();

  int width_, height_;
  unsigned depth_program_ = 0;
  std::unique_ptr<FrameTimer> frame_timer_;
  bool finish_frames_ = true;
  std::unique_ptr<SunShadowMap> sun_shadow_;
  std::unique_ptr<EnvironmentBackground> environment_;
  std::array<float, 3> eye_{0, 1.5f, 4};
  std::array<float, 3> bounds_centre_{0, 0, 0};
  float bounds_radius_ = 1.0f;  // the bounding sphere the sun's shadow map is fitted to
  unsigned vertex_program_ = 0;  // the scene program's variant for vertex sets (VERTEX_VISIBILITY), made when needed
  unsigned program_ = 0, framebuffer_ = 0, colour_ = 0, depth_ = 0, vertex_array_ = 0;
  unsigned buffers_[7] = {0, 0, 0, 0, 0, 0, 0};  // five attributes, indices, lightmap pages
  unsigned visibility_texture_ = 0, lh_texture_ = 0, pca_texture_ = 0, pca_buffer_ = 0, indirect_texture_ = 0;
  bool has_indirect_ = false, indirect_enabled_ = true;
  int indirect_components_ = 0;              // > 0: the transfer is PCA-compressed
  std::vector<float> indirect_mean_basis_;   // (1 + M) x 27: mean, then the basis rows
  std::vector<unsigned> textures_;
  std::vector<Submesh> submeshes_;
  std::vector<SetResources> sets_;
  std::vector<MaterialRecord> materials_;
  int visibility_order_ = 0, pca_components_ = 0, cosine_order_ = 3;
  std::vector<float> cosine_scales_;       // the shader's h_lm factors (renderer.cpp)
  bool has_raw_ = false, base_level_only_ = false;
  std::vector<float> pca_vectors_input_;  // (M + 1) x N^2: mean, then the basis
  std::unique_ptr<LhTable> lh_table_;
  bool lh_half_ = false;
  unsigned lh_upload_buffer_ = 0;       // persistently mapped, two regions of region_bytes_
  void* lh_upload_mapping_ = nullptr;
  std::size_t lh_region_bytes_ = 0;
  std::size_t lh_plane_stride_ = 0;     // texels from one plane to the next (lh_upload_plane_stride)
  int lh_region_ = 0;                   // the region the next upload writes
  void* lh_fences_[2] = {nullptr, nullptr};  // GLsync of each region's last upload
  void release_lh_upload();
  std::vector<float> lighting_;            // lighting_order^2 x 3
  float irradiance_[27] = {0};
  float view_projection_[16] = {0};
  LhPath lh_path_ = LhPath::best;
  LhParameterization lh_parameterization_ = LhParameterization::dual_paraboloid;
  int lh_resolution_ = 32;  // enough for N_H = 3, 5, 7 (docs/runtime.md)
  bool sun_enabled_ = false;
  std::array<float, 3> sun_direction_{0, 1, 0}, sun_irradiance_{0, 0, 0};
  ShWindowKind sun_window_ = ShWindowKind::none;
  // per visibility order N (index N): w_l y_i(s) for i < N^2, padded to 64, the raw path's
  // uniform and the PCA paths' per-component scalars b_m . (w y(s))
  std::array<std::array<float, 64>, 9> sun_sh_{};
  FrameTimings timings_;
};

}  // namespace prt
