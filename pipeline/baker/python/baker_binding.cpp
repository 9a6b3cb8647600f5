// prt._baker: the Embree visibility baker, re-exported by prt.baker.
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <chrono>
#include <exception>
#include <memory>
#include <optional>
#include <thread>

#include "albedo_arrays.h"
#include "prt_baker/baker.h"
#include "prt_raytrace/threads.h"

namespace py = pybind11;

namespace prt::baker {
namespace {

template <class T>
using Array = py::array_t<T, py::array::c_style | py::array::forcecast>;

struct MeshArrays {
  Array<float> positions, normals, uvs;
  Array<std::uint32_t> indices;
  TriangleMesh mesh() const {
    TriangleMesh m;
    m.positions = positions.data();
    m.normals = normals.data();
    m.lightmap_uvs = uvs.data();
    m.indices = indices.data();
    m.vertex_count = std::size_t(positions.shape(0));
    m.triangle_count = std::size_t(indices.shape(0));
    return m;
  }
};

MeshArrays check_mesh(Array<float> positions, Array<float> normals, Array<float> uvs, Array<std::uint32_t> indices) {
  auto shape_ok = [](const py::array& a, py::ssize_t columns) { return a.ndim() == 2 && a.shape(1) == columns; };
  if (!shape_ok(positions, 3)) throw py::value_error("bake: positions must have shape (V, 3)");
  if (!shape_ok(normals, 3) || normals.shape(0) != positions.shape(0))
    throw py::value_error("bake: normals must have shape (V, 3) like positions");
  if (!shape_ok(uvs, 2) || uvs.shape(0) != positions.shape(0))
    throw py::value_error("bake: lightmap_uvs must have shape (V, 2) like positions");
  if (!shape_ok(indices, 3)) throw py::value_error("bake: indices must have shape (T, 3)");
  return {positions, normals, uvs, indices};
}

BakeSettings make_settings(std::pair<int, int> lightmap_size, int order, int rays, std::uint32_t seed, int supersamples,
                           float bias_scale, bool push_out, int classification_rays, float invalid_threshold,
                           int gutter, bool stitch_seams, float seam_regularization, int threads,
                           const std::string& embree_config, const std::string& seam_solver = "direct",
                           float noise_tolerance = 0.0f, int seam_direct_limit = 8192,
                           double seam_direct_work = 2e9) {
  BakeSettings s;
  s.noise_tolerance = noise_tolerance;
  if (seam_direct_limit < 0) throw py::value_error("bake: seam_direct_limit must be >= 0");
  s.seam_direct_limit = seam_direct_limit;
  if (!(seam_direct_work >= 0.0)) throw py::value_error("bake: seam_direct_work must be >= 0");
  s.seam_direct_work = seam_direct_work;
  s.lightmap_width = lightmap_size.first;
  s.lightmap_height = lightmap_size.second;
  s.visibility_order = order;
  s.rays_per_texel = rays;
  s.seed = seed;
  s.supersamples = supersamples;
  s.bias_scale = bias_scale;
  s.push_out = push_out;
  s.classification_rays = std::min(classification_rays, rays);
  s.invalid_threshold = invalid_threshold;
  s.gutter = gutter;
  s.stitch_seams = stitch_seams;
  s.seam_regularization = seam_regularization;
  if (seam_solver == "direct") s.seam_solver = SeamSolver::direct;
  else if (seam_solver == "cg") s.seam_solver = SeamSolver::conjugate_gradient;
  else throw py::value_error("bake: seam_solver must be 'direct' or 'cg', got '" + seam_solver + "'");
  s.threads = threads;
  s.embree_config = embree_config;
  return s;
}

void set_pages(BakeSettings& settings, const std::optional<Array<std::uint32_t>>& triangle_pages, std::uint32_t page,
               const Array<std::uint32_t>& indices) {
  if (!triangle_pages) return;
  if (triangle_pages->ndim() != 1 || triangle_pages->shape(0) != indices.shape(0))
    throw py::value_error("bake: triangle_pages must have shape (T,), one page per triangle");
  settings.triangle_pages.assign(triangle_pages->data(), triangle_pages->data() + triangle_pages->shape(0));
  settings.page = page;
}

const char* phase_name(int phase) {
  static const char* names[] = {"raster", "placement", "classification", "occlusion", "filters", "finished"};
  return names[std::min(std::max(phase, 0), 5)];
}

// Runs `work` (which sets progress.phase to 5 when it ends) on its own thread without the
// GIL; this thread reports progress to the callback and turns Ctrl-C into a cancel. The
// worker stores its exception, then raises `failed` (release); this thread reads `failure`
// only after seeing `failed` (acquire) or after joining.
void run_with_progress(BakeProgress& progress,
                       const std::function<void(std::uint64_t, std::uint64_t, const char*)>& progress_callback,
                       const std::function<void()>& work) {
  std::exception_ptr failure;
  std::atomic<bool> failed{false};
  bool finished = false;
  {
    py::gil_scoped_release release;
    std::thread worker([&] {
      try {
        work();
      } catch (...) {
        failure = std::current_exception();
        failed.store(true, std::memory_order_release);
      }
    });
    while (!finished) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      finished = progress.phase.load() == 5 || failed.load(std::memory_order_acquire);
      py::gil_scoped_acquire acquire;
      if (PyErr_CheckSignals() != 0) {
        progress.cancel = true;
        worker.join();
        throw py::error_already_set();
      }
      if (progress_callback) {
        try {
          progress_callback(progress.done.load(), progress.total.load(), phase_name(progress.phase.load()));
        } catch (...) {
          progress.cancel = true;
          py::gil_scoped_release again;
          worker.join();
          throw;
        }
      }
    }
    worker.join();
  }
  if (failure) std::rethrow_exception(failure);
}

template <class T>
py::array_t<T> to_array(std::vector<T>&& values, std::vector<py::ssize_t> shape) {
  // The array takes the vector over (no copy: a 2048² page at order 8 is 1 GiB of float32),
  // and the capsule frees it with the last reference.
  auto* owned = new std::vector<T>(std::move(values));
  py::capsule free_when_done(owned, [](void* data) { delete static_cast<std::vector<T>*>(data); });
  return py::array_t<T>(shape, owned->data(), free_when_done);
}

py::dict bake(Array<float> positions, Array<float> normals, Array<float> lightmap_uvs, Array<std::uint32_t> indices,
              std::pair<int, int> lightmap_size, int order, int rays_per_texel, std::uint32_t seed, int supersamples,
              float bias_scale, bool push_out, int classification_rays, float invalid_threshold, int gutter,
              bool stitch_seams, float seam_regularization, int threads, const std::string& embree_config,
              std::function<void(std::uint64_t, std::uint64_t, const char*)> progress_callback,
              const std::string& seam_solver, std::optional<Array<std::uint32_t>> triangle_pages,
              std::uint32_t page, float noise_tolerance, int seam_direct_limit, double seam_direct_work,
              const PrebuiltScene* scene) {
  const MeshArrays arrays = check_mesh(positions, normals, lightmap_uvs, indices);
  BakeSettings settings =
      make_settings(lightmap_size, order, rays_per_texel, seed, supersamples, bias_scale, push_out,
                    classification_rays, invalid_threshold, gutter, stitch_seams, seam_regularization, threads,
                    embree_config, seam_solver, noise_tolerance, seam_direct_limit, seam_direct_work);
  set_pages(settings, triangle_pages, page, indices);
  const TriangleMesh mesh = arrays.mesh();
  BakeProgress progress;
  BakeResult result;
  run_with_progress(progress, progress_callback, [&] { result = bake_visibility(mesh, settings, &progress, scene); });

  const py::ssize_t h = result.height, w = result.width, n = result.coefficient_count;
  py::dict stats;
  const BakeStats& s = result.stats;
  stats["covered_texels"] = s.covered_texels;
  stats["valid_texels"] = s.valid_texels;
  stats["invalid_texels"] = s.invalid_texels;
  stats["unfilled_texels"] = s.unfilled_texels;
  stats["samples"] = s.samples;
  stats["pushed_samples"] = s.pushed_samples;
  stats["occlusion_rays"] = s.occlusion_rays;
  stats["classification_rays"] = s.classification_rays;
  stats["placement_rays"] = s.placement_rays;
  stats["degenerate_uv_triangles"] = s.degenerate_uv_triangles;
  stats["nan_triangles"] = s.nan_triangles;
  stats["seam_edges"] = s.seam_edges;
  stats["shared_footprint_texels"] = s.shared_footprint_texels;
  stats["footprint_texels"] = s.footprint_texels;
  stats["seam_constraints"] = s.seam_constraints;
  stats["seam_mismatch_before"] = s.seam_mismatch_before;
  stats["seam_mismatch_after"] = s.seam_mismatch_after;
  stats["raster_seconds"] = s.raster_seconds;
  stats["placement_seconds"] = s.placement_seconds;
  stats["classification_seconds"] = s.classification_seconds;
  stats["occlusion_seconds"] = s.occlusion_seconds;
  stats["filter_seconds"] = s.filter_seconds;
  stats["total_seconds"] = s.total_seconds;
  stats["occlusion_rays_per_second"] = s.occlusion_seconds > 0 ? double(s.occlusion_rays) / s.occlusion_seconds : 0.0;

  py::dict out;
  out["coefficients"] = to_array(std::move(result.coefficients), {h, w, n});
  out["validity"] = to_array(std::move(result.validity), {h, w}).attr("astype")("bool");
  out["coverage"] = to_array(std::move(result.coverage), {h, w}).attr("astype")("bool");
  out["charts"] = to_array(std::move(result.charts), {h, w});
  out["sample_positions"] = to_array(std::move(result.sample_positions), {h, w, 3});
  out["sample_normals"] = to_array(std::move(result.sample_normals), {h, w, 3});
  out["stats"] = stats;
  return out;
}

py::dict point_bake(Array<float> positions, Array<float> normals, Array<std::uint32_t> indices,
                    Array<float> sample_positions, Array<float> sample_normals, int order, int rays_per_point,
                    std::uint32_t seed, float bias_scale, float noise_tolerance, int threads,
                    const std::string& embree_config,
                    std::function<void(std::uint64_t, std::uint64_t, const char*)> progress_callback,
                    const PrebuiltScene* scene) {
  Array<float> no_uvs(std::vector<py::ssize_t>{positions.ndim() == 2 ? positions.shape(0) : 0, 2});
  std::fill(no_uvs.mutable_data(), no_uvs.mutable_data() + no_uvs.size(), 0.0f);
  const MeshArrays arrays = check_mesh(positions, normals, no_uvs, indices);
  if (sample_positions.ndim() != 2 || sample_positions.shape(1) != 3)
    throw py::value_error("point bake: sample_positions must have shape (S, 3)");
  if (sample_normals.ndim() != 2 || sample_normals.shape(1) != 3 || sample_normals.shape(0) != sample_positions.shape(0))
    throw py::value_error("point bake: sample_normals must have shape (S, 3) like sample_positions");
  BakeSettings settings;
  settings.visibility_order = order;
  settings.rays_per_texel = rays_per_point;
  settings.seed = seed;
  settings.bias_scale = bias_scale;
  settings.noise_tolerance = noise_tolerance;
  settings.threads = threads;
  settings.embree_config = embree_config;
  const TriangleMesh mesh = arrays.mesh();
  const std::size_t count = std::size_t(sample_positions.shape(0));
  BakeProgress progress;
  PointBakeResult result;
  run_with_progress(progress, progress_callback, [&] {
    result = bake_point_visibility(mesh, sample_positions.data(), sample_normals.data(), count, settings, &progress,
                                   scene);
  });
  py::dict out;
  out["coefficients"] = to_array(std::move(result.coefficients), {py::ssize_t(count), py::ssize_t(order * order)});
  out["occlusion_rays"] = result.occlusion_rays;
  out["seconds"] = result.seconds;
  return out;
}

py::dict raw_throughput(Array<float> positions, Array<float> normals, Array<float> lightmap_uvs,
                        Array<std::uint32_t> indices, std::pair<int, int> lightmap_size, int rays_per_texel,
                        std::uint32_t seed, int threads, std::optional<Array<std::uint32_t>> triangle_pages,
                        std::uint32_t page) {
  const MeshArrays arrays = check_mesh(positions, normals, lightmap_uvs, indices);
  BakeSettings settings = make_settings(lightmap_size, 4, rays_per_texel, seed, 1, 1.0f, true, 0, 0.5f, 0,
                                        false, 1e-3f, threads, "");
  set_pages(settings, triangle_pages, page, indices);
  std::uint64_t rays = 0;
  double per_second;
  {
    py::gil_scoped_release release;
    per_second = raw_occlusion_throughput(arrays.mesh(), settings, &rays);
  }
  py::dict out;
  out["rays"] = rays;
  out["rays_per_second"] = per_second;
  return out;
}

py::dict indirect(Array<float> positions, Array<float> normals, Array<float> lightmap_uvs, Array<std::uint32_t> indices,
              Array<float> sample_positions, Array<float> sample_normals, Array<bool> validity,
              Array<std::uint32_t> triangle_material, Array<float> material_colour,
              std::optional<Array<float>> material_uv, std::optional<Array<std::int32_t>> material_texture,
              std::vector<Array<std::uint8_t>> textures, std::optional<Array<float>> uvs, int rays_per_texel,
              int bounces, std::uint32_t seed, float bias_scale, int threads, const std::string& embree_config,
              std::function<void(std::uint64_t, std::uint64_t, const char*)> progress_callback) {
  const MeshArrays arrays = check_mesh(positions, normals, lightmap_uvs, indices);
  if (validity.ndim() != 2) throw py::value_error("indirect bake: validity must have shape (H, W)");
  const py::ssize_t h = validity.shape(0), w = validity.shape(1);
  for (const auto* samples : {&sample_positions, &sample_normals})
    if (samples->ndim() != 3 || samples->shape(0) != h || samples->shape(1) != w || samples->shape(2) != 3)
      throw py::value_error("indirect bake: sample_positions and sample_normals must have shape (H, W, 3) like validity");
  const SceneAlbedo albedo = raytrace::scene_albedo_from_arrays(
      "indirect bake", indices.shape(0), positions.shape(0), triangle_material, material_colour, material_uv,
      material_texture, textures, uvs);
  IndirectSettings settings;
  settings.rays_per_texel = rays_per_texel;
  settings.bounces = bounces;
  settings.seed = seed;
  settings.bias_scale = bias_scale;
  settings.threads = threads;
  settings.embree_config = embree_config;
  const TriangleMesh mesh = arrays.mesh();
  const auto* valid = reinterpret_cast<const std::uint8_t*>(validity.data());
  BakeProgress progress;
  IndirectResult result;
  run_with_progress(progress, progress_callback, [&] {
    result = bake_indirect(mesh, albedo, sample_positions.data(), sample_normals.data(), valid, int(w), int(h),
                           settings, &progress);
  });
  py::dict out;
  out["direct"] = to_array(std::move(result.direct), {h, w, 9});
  out["transfer"] = to_array(std::move(result.transfer), {h, w, 3, 9});
  out["rays"] = result.rays;
  out["hits"] = result.hits;
  out["unlit_hits"] = result.unlit_hits;
  out["seconds"] = result.seconds;
  return out;
}

std::unique_ptr<PrebuiltScene> prebuilt_scene(Array<float> positions, Array<std::uint32_t> indices,
                                              const std::string& embree_config) {
  if (positions.ndim() != 2 || positions.shape(1) != 3)
    throw py::value_error("PrebuiltScene: positions must have shape (V, 3)");
  if (indices.ndim() != 2 || indices.shape(1) != 3) throw py::value_error("PrebuiltScene: indices must have shape (T, 3)");
  TriangleMesh mesh;
  mesh.positions = positions.data();
  mesh.indices = indices.data();
  mesh.vertex_count = std::size_t(positions.shape(0));
  mesh.triangle_count = std::size_t(indices.shape(0));
  py::gil_scoped_release release;  // the BVH build (0.7 s at 1M triangles) need not hold other threads
  return std::make_unique<PrebuiltScene>(mesh, embree_config);
}

py::dict footprints(Array<float> uvs, Array<std::uint32_t> indices, std::pair<int, int> lightmap_size,
                    std::optional<Array<std::uint32_t>> triangle_pages, std::uint32_t page, int threads) {
  if (uvs.ndim() != 2 || uvs.shape(1) != 2) throw py::value_error("footprint_stats: lightmap_uvs must have shape (V, 2)");
  if (indices.ndim() != 2 || indices.shape(1) != 3) throw py::value_error("footprint_stats: indices must have shape (T, 3)");
  TriangleMesh mesh;
  mesh.lightmap_uvs = uvs.data();
  mesh.indices = indices.data();
  mesh.vertex_count = std::size_t(uvs.shape(0));
  mesh.triangle_count = std::size_t(indices.shape(0));
  BakeSettings settings;
  settings.lightmap_width = lightmap_size.first;
  settings.lightmap_height = lightmap_size.second;
  settings.threads = threads;
  set_pages(settings, triangle_pages, page, indices);
  FootprintStats stats;
  try {
    py::gil_scoped_release release;
    stats = footprint_stats(mesh, settings);
  } catch (const std::invalid_argument& error) {
    throw py::value_error(error.what());
  }
  py::dict result;
  result["footprint_texels"] = stats.footprint_texels;
  result["shared_footprint_texels"] = stats.shared_footprint_texels;
  return result;
}

}  // namespace

}  // namespace prt::baker

PYBIND11_MODULE(_baker, m) {
  using namespace prt::baker;
  m.doc() = "Embree visibility baker (re-exported by prt.baker)";
  m.attr("MAX_THREADS") = prt::raytrace::kMaxThreads;
  py::class_<PrebuiltScene>(m, "PrebuiltScene",
                            "An Embree scene built once from positions (V, 3) float32 and indices (T, 3) uint32 (both\n"
                            "copied), for several bakes of that geometry: pass it as `scene=` to bake_visibility or\n"
                            "bake_point_visibility with the same positions, indices and embree_config (checked).")
      .def(py::init(&prebuilt_scene), py::arg("positions"), py::arg("indices"), py::kw_only(),
           py::arg("embree_config") = "")
      .def_property_readonly("vertex_count", &PrebuiltScene::vertex_count)
      .def_property_readonly("triangle_count", &PrebuiltScene::triangle_count);
  m.def("bake_visibility", &bake, py::arg("positions"), py::arg("normals"), py::arg("lightmap_uvs"), py::arg("indices"),
        py::kw_only(), py::arg("lightmap_size"), py::arg("order") = 4, py::arg("rays_per_texel") = 256,
        py::arg("seed") = 0, py::arg("supersamples") = 1, py::arg("bias_scale") = 1.0f, py::arg("push_out") = true,
        py::arg("classification_rays") = 64, py::arg("invalid_threshold") = 0.5f, py::arg("gutter") = 2,
        py::arg("stitch_seams") = true, py::arg("seam_regularization") = 1e-3f, py::arg("threads") = 0,
        py::arg("embree_config") = "", py::arg("progress") = nullptr, py::arg("seam_solver") = "direct",
        py::arg("triangle_pages") = py::none(), py::arg("page") = 0, py::arg("noise_tolerance") = 0.0f,
        py::arg("seam_direct_limit") = 8192, py::arg("seam_direct_work") = 2e9, py::arg("scene") = nullptr,
        "Bake SH visibility per lightmap texel; returns a dict of arrays and stats (see prt.baker).");
  m.def("bake_point_visibility", &point_bake, py::arg("positions"), py::arg("normals"), py::arg("indices"),
        py::kw_only(), py::arg("sample_positions"), py::arg("sample_normals"), py::arg("order") = 4,
        py::arg("rays_per_point") = 256, py::arg("seed") = 0, py::arg("bias_scale") = 1.0f,
        py::arg("noise_tolerance") = 0.0f, py::arg("threads") = 0, py::arg("embree_config") = "",
        py::arg("progress") = nullptr, py::arg("scene") = nullptr,
        "Visibility at points (a vertex set's vertices): per point the SH projection of binary visibility,\n"
        "traced from the point along its normal against the scene's triangles. Returns coefficients (S, N^2)\n"
        "float32, occlusion_rays and seconds.");
  m.def("raw_occlusion_throughput", &raw_throughput, py::arg("positions"), py::arg("normals"), py::arg("lightmap_uvs"),
        py::arg("indices"), py::kw_only(), py::arg("lightmap_size"), py::arg("rays_per_texel") = 256,
        py::arg("seed") = 0, py::arg("threads") = 0, py::arg("triangle_pages") = py::none(), py::arg("page") = 0,
        "Benchmark reference: the occlusion pass's rays traced by a minimal rtcOccluded1 loop.");
  m.def("footprint_stats", &footprints, py::arg("lightmap_uvs"), py::arg("indices"), py::kw_only(),
        py::arg("lightmap_size"), py::arg("triangle_pages") = py::none(), py::arg("page") = 0, py::arg("threads") = 0,
        "The lightmap's bilinear footprints from its UVs alone: {'footprint_texels': texels some lookup in a\n"
        "triangle reads, 'shared_footprint_texels': texels lookups in two charts read}.");
  m.def("bake_indirect", &indirect, py::arg("positions"), py::arg("normals"), py::arg("lightmap_uvs"), py::arg("indices"),
        py::kw_only(), py::arg("sample_positions"), py::arg("sample_normals"), py::arg("validity"),
        py::arg("triangle_material"), py::arg("material_colour"), py::arg("material_uv") = py::none(),
        py::arg("material_texture") = py::none(), py::arg("textures") = std::vector<Array<std::uint8_t>>{},
        py::arg("uvs") = py::none(), py::arg("rays_per_texel") = 128, py::arg("bounces") = 1, py::arg("seed") = 0,
        py::arg("bias_scale") = 1.0f, py::arg("threads") = 0, py::arg("embree_config") = "",
        py::arg("progress") = nullptr,
        "Order-3 transfer of diffusely bounced light per valid texel of a bake (prt_baker/baker.h):\n"
        "{'direct': (H, W, 9), 'transfer': (H, W, 3, 9) colour-major, 'rays', 'hits', 'unlit_hits', 'seconds'}.");
}
