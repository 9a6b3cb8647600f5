// prt._ground_truth: the Monte Carlo reference (prt_ground_truth/ground_truth.h), re-exported by prt.ground_truth.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <array>
#include <atomic>
#include <chrono>
#include <exception>
#include <thread>
#include <optional>
#include <stdexcept>

#include "albedo_arrays.h"
#include "prt_ground_truth/ground_truth.h"

namespace py = pybind11;

namespace prt::ground_truth {

namespace {

template <class T>
using Array = py::array_t<T, py::array::c_style | py::array::forcecast>;

py::dict ground_truth(Array<float> positions, Array<std::uint32_t> indices, Array<float> points,
                      Array<float> geometric_normals, Array<float> shading_normals, Array<float> environment,
                      std::optional<std::array<float, 3>> sun_direction, std::optional<std::array<float, 3>> sun_irradiance,
                      int samples, std::uint32_t seed, float bias_scale, int threads, int bounces,
                      std::optional<Array<std::uint32_t>> triangle_material, std::optional<Array<float>> material_colour,
                      std::optional<Array<float>> material_uv, std::optional<Array<std::int32_t>> material_texture,
                      std::vector<Array<std::uint8_t>> textures, std::optional<Array<float>> uvs) {
  auto rows_of = [](const py::array& a, py::ssize_t columns, const char* name) {
    if (a.ndim() != 2 || a.shape(1) != columns)
      throw py::value_error(std::string("ground truth: ") + name + " must have shape (n, " + std::to_string(columns) + ")");
    return a.shape(0);
  };
  const py::ssize_t vertices = rows_of(positions, 3, "positions");
  const py::ssize_t triangles = rows_of(indices, 3, "indices");
  const py::ssize_t count = rows_of(points, 3, "points");
  if (rows_of(geometric_normals, 3, "geometric_normals") != count || rows_of(shading_normals, 3, "shading_normals") != count)
    throw py::value_error("ground truth: points and both normals need one row per point");
  if (environment.ndim() != 3 || environment.shape(2) != 3)
    throw py::value_error("ground truth: environment must have shape (H, 2H, 3)");
  if (sun_direction.has_value() != sun_irradiance.has_value())
    throw py::value_error("ground truth: give both sun_direction and sun_irradiance, or neither");
  TriangleMesh mesh;
  mesh.positions = positions.data();
  mesh.indices = indices.data();
  mesh.vertex_count = std::size_t(vertices);
  mesh.triangle_count = std::size_t(triangles);
  Environment env;
  env.rgb = environment.data();
  env.height = int(environment.shape(0));
  env.width = int(environment.shape(1));
  if (sun_direction) {
    env.has_sun = true;
    for (int a = 0; a < 3; ++a) env.sun_direction[a] = (*sun_direction)[std::size_t(a)];
    for (int a = 0; a < 3; ++a) env.sun_irradiance[a] = (*sun_irradiance)[std::size_t(a)];
  }
  const SceneAlbedo albedo = raytrace::scene_albedo_from_arrays("ground truth", triangles, vertices, triangle_material,
                                                               material_colour, material_uv, material_texture,
                                                               textures, uvs);
  GroundTruthSettings settings;
  settings.samples = samples;
  settings.bounces = bounces;
  settings.albedo = triangle_material ? &albedo : nullptr;
  settings.seed = seed;
  settings.bias_scale = bias_scale;
  settings.threads = threads;
  // The estimate runs on its own thread without the GIL; this thread turns Ctrl-C into a
  // cancel. The worker stores its result or exception, then raises `done` (release).
  std::atomic<bool> cancel{false}, done{false};
  settings.cancel = &cancel;
  GroundTruthResult result;
  std::exception_ptr failure;
  {
    py::gil_scoped_release release;
    std::thread worker([&] {
      try {
        result = ground_truth_shading(mesh, points.data(), geometric_normals.data(), shading_normals.data(),
                                      std::size_t(count), env, settings);
      } catch (...) {
        failure = std::current_exception();
      }
      done.store(true, std::memory_order_release);
    });
    while (!done.load(std::memory_order_acquire)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      py::gil_scoped_acquire acquire;
      if (PyErr_CheckSignals() != 0) {
        cancel = true;
        {
          py::gil_scoped_release again;
          worker.join();
        }
        throw py::error_already_set();
      }
    }
    worker.join();
  }
  if (failure) {
    try {
      std::rethrow_exception(failure);
    } catch (const std::invalid_argument& error) {
      throw py::value_error(error.what());
    }
  }
  auto to_array = [&](const std::vector<float>& values) {
    py::array_t<float> out({count, py::ssize_t(3)});
    std::copy(values.begin(), values.end(), out.mutable_data());
    return out;
  };
  py::dict out;
  out["mean"] = to_array(result.mean);
  out["standard_error"] = to_array(result.standard_error);
  out["rays"] = result.rays;
  out["seconds"] = result.seconds;
  return out;
}

}  // namespace

}  // namespace prt::ground_truth

PYBIND11_MODULE(_ground_truth, m) {
  using namespace prt::ground_truth;
  m.doc() = "Monte Carlo ground truth of the shading the runtime approximates (re-exported by prt.ground_truth)";
  m.def("ground_truth_shading", &ground_truth, py::arg("positions"), py::arg("indices"), py::arg("points"),
        py::arg("geometric_normals"), py::arg("shading_normals"), py::arg("environment"), py::kw_only(),
        py::arg("sun_direction") = py::none(), py::arg("sun_irradiance") = py::none(), py::arg("samples") = 256,
        py::arg("seed") = 0, py::arg("bias_scale") = 1.0f, py::arg("threads") = 0, py::arg("bounces") = 0,
        py::arg("triangle_material") = py::none(), py::arg("material_colour") = py::none(),
        py::arg("material_uv") = py::none(), py::arg("material_texture") = py::none(),
        py::arg("textures") = std::vector<Array<std::uint8_t>>{}, py::arg("uvs") = py::none(),
        "Monte Carlo S(x) = 1/pi ∫ L V max(n_s.w, 0) dw at each point, with its standard error:\n"
        "{'mean': (n, 3), 'standard_error': (n, 3), 'rays', 'seconds'} (prt_ground_truth/ground_truth.h).\n"
        "With bounces > 0, a blocked direction sees the hit surface's albedo x S there (diffuse paths; the\n"
        "albedo per triangle's material: colour x sRGB texture at uvs x scale + offset).");
}
