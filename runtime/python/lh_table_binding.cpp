#include "prt/lh_table.h"

#include "prt/sh.h"

#include "bindings.h"

namespace prt::python {

namespace {

LhPath parse_path(const std::string& name) {
  if (const auto path = parse_lh_path(name)) return *path;
  throw py::value_error("LH path must be one of scalar, sse, avx2, avx512, best; got '" + name + "'");
}

LhParameterization parse_parameterization(const std::string& name) {
  if (const auto parameterization = parse_lh_parameterization(name)) return *parameterization;
  throw py::value_error("parameterization must be 'dual_paraboloid', 'octahedral', 'cube_map' or 'latitude_longitude', got '" + name + "'");
}

const float* check_lighting(const LhTable& table, const Array<float>& lighting) {
  const py::ssize_t count = py::ssize_t(table.lighting_order()) * table.lighting_order();
  if (lighting.ndim() != 2 || lighting.shape(0) != count || lighting.shape(1) != 3)
    throw py::value_error("lighting must have shape (" + std::to_string(count) + ", 3): order " +
                          std::to_string(table.lighting_order()) + " = visibility + cosine - 1, RGB");
  return lighting.data();
}

py::array_t<float> product_matrix(const LhTable& table, const Array<float>& lighting) {
  const float* light = check_lighting(table, lighting);
  py::array_t<float> out({py::ssize_t(table.cosine_order()) * table.cosine_order(), py::ssize_t(table.row_stride())});
  table.build_product_matrix(light, out.mutable_data());
  return out;
}

}  // namespace

void bind_lh_table(py::module_& m) {
  py::class_<LhTable>(m, "LhTable",
                      "Per-frame lighting x clamped-cosine table LH(n) = M_L h(n) over a parameterisation\n"
                      "of normals (runtime/lh/include/prt/lh_table.h).")
      .def(py::init([](const std::string& parameterization, int resolution, int visibility_order, int cosine_order) {
             return LhTable(make_lh_layout(parse_parameterization(parameterization), resolution), visibility_order,
                            cosine_order);
           }),
           py::kw_only(), py::arg("parameterization") = "dual_paraboloid", py::arg("resolution") = 32,
           py::arg("visibility_order") = 6, py::arg("cosine_order") = 3)
      .def_property_readonly("width", [](const LhTable& t) { return t.layout().width; })
      .def_property_readonly("height", [](const LhTable& t) { return t.layout().height; })
      .def_property_readonly("resolution", [](const LhTable& t) { return t.layout().resolution; })
      .def_property_readonly("texel_count", &LhTable::texel_count)
      .def_property_readonly("row_stride", &LhTable::row_stride)
      .def_property_readonly("visibility_order", &LhTable::visibility_order)
      .def_property_readonly("cosine_order", &LhTable::cosine_order)
      .def_property_readonly("lighting_order", &LhTable::lighting_order)
      .def("texel_directions", [](const LhTable& t) {
        const std::vector<float> d = lh_texel_directions(t.layout());
        py::array_t<float> out({py::ssize_t(t.layout().height), py::ssize_t(t.layout().width), py::ssize_t(3)});
        std::copy(d.begin(), d.end(), out.mutable_data());
        return out;
      }, "Unit direction of every texel centre, (height, width, 3).")
      .def("cosine_basis", [](const LhTable& t) {
        const py::ssize_t k = py::ssize_t(t.cosine_order()) * t.cosine_order();
        py::array_t<float> out({py::ssize_t(t.texel_count()), k});
        std::copy(t.cosine_basis().begin(), t.cosine_basis().end(), out.mutable_data());
        return out;
      }, "h(n) of every texel, (texels, cosine_order^2).")
      .def("build_product_matrix", &product_matrix, py::arg("lighting"),
           "M_L as the kernel's right-hand side, (cosine_order^2, row_stride).")
      .def("product_matrix", &product_matrix, py::arg("lighting"), "Alias of build_product_matrix (kept for one release).")
      .def("update", [](const LhTable& t, const Array<float>& lighting, const std::string& path, int threads) {
        const float* light = check_lighting(t, lighting);
        std::vector<float> rows(t.texel_count() * t.row_stride());
        {
          py::gil_scoped_release release;
          t.update(light, rows.data(), parse_path(path), threads);
        }
        const py::ssize_t n = py::ssize_t(t.visibility_order()) * t.visibility_order();
        py::array_t<float> out({py::ssize_t(t.layout().height), py::ssize_t(t.layout().width), n, py::ssize_t(3)});
        float* o = out.mutable_data();
        for (std::size_t texel = 0; texel < t.texel_count(); ++texel)
          std::copy(&rows[texel * t.row_stride()], &rows[texel * t.row_stride()] + n * 3, o + texel * n * 3);
        return out;
      }, py::arg("lighting"), py::kw_only(), py::arg("path") = "best", py::arg("threads") = 1,
         "LH of every texel, (height, width, visibility_order^2, 3).")
      .def("update_into", [](const LhTable& t, const Array<float>& lighting, py::array_t<float, py::array::c_style> out,
                             const std::string& path, int threads) {
        const float* light = check_lighting(t, lighting);
        if (out.ndim() != 2 || out.shape(0) != py::ssize_t(t.texel_count()) || out.shape(1) != py::ssize_t(t.row_stride()))
          throw py::value_error("out must be a C-contiguous float32 array of shape (texel_count, row_stride)");
        const LhPath chosen = parse_path(path);
        float* o = out.mutable_data();
        py::gil_scoped_release release;
        t.update(light, o, chosen, threads);
      }, py::arg("lighting"), py::arg("out"), py::kw_only(), py::arg("path") = "best", py::arg("threads") = 1,
         "The update into padded rows, without allocation.")
      .def("update_layers_into", [](const LhTable& t, const Array<float>& lighting, py::array out, const std::string& path) {
        const float* light = check_lighting(t, lighting);
        const bool half = out.dtype().kind() == 'f' && out.itemsize() == 2;
        const bool single = out.dtype().kind() == 'f' && out.itemsize() == 4;
        const py::ssize_t planes = py::ssize_t(t.plane_count()), texels = py::ssize_t(t.texel_count());
        if ((!half && !single) || !(out.flags() & py::array::c_style) || !out.writeable() || out.ndim() != 3 ||
            out.shape(0) != planes || out.shape(1) < texels || out.shape(2) != 4)
          throw py::value_error("out must be a writeable C-contiguous float32 or float16 array of shape (plane_count, "
                                "S, 4), S >= texel_count");
        const LhPath chosen = parse_path(path);
        void* o = out.mutable_data();
        const std::size_t plane_stride = std::size_t(out.shape(1));
        py::gil_scoped_release release;
        t.update_layers(light, o, half, chosen, plane_stride);
      }, py::arg("lighting"), py::arg("out"), py::kw_only(), py::arg("path") = "best",
         "The update written once in the texture's layout (what the renderer uploads each frame): planes\n"
         "colour * L + g of RGBA texels, lane l = coefficient 4g + l; float16 `out` rounds to half.\n"
         "out[:, :texel_count] is written; planes padded past it (upload_plane_stride) keep their padding.")
      .def("upload_plane_stride", [](const LhTable& t, bool half) { return lh_upload_plane_stride(t.layout(), half); },
           py::kw_only(), py::arg("half") = false,
           "Texels from one plane to the next in the renderer's upload buffer (whole rows; more than\n"
           "texel_count where packed planes would lie a multiple of 2 KiB apart).")
      .def_property_readonly("plane_count", &LhTable::plane_count)
      .def("lookup_coordinates", [](const LhTable& t, const Array<float>& directions) {
        const py::ssize_t count = check_directions(directions, "lookup_coordinates");
        py::array_t<float> out(shape_with_last(directions, 2));
        float* o = out.mutable_data();
        for (py::ssize_t i = 0; i < count; ++i)
          lh_lookup_coordinates(t.layout(), directions.data() + 3 * i, o + 2 * i, o + 2 * i + 1);
        return out;
      }, py::arg("directions"), "Continuous texel coordinates (x, y) of unit directions (texel centres at integers).");
  m.def("lh_path_available", [](const std::string& path) { return lh_path_available(parse_path(path)); },
        py::arg("path"));
  m.def("lh_measure_fma_peak", [](const std::string& path) {
    py::gil_scoped_release release;
    return lh_measure_fma_peak(parse_path(path));
  }, py::arg("path"), "Measured single-thread GFLOP/s of a path's own instruction mix (lh_table.h).");
  m.def("lh_measure_store_bandwidth", [](std::size_t bytes) {
    py::gil_scoped_release release;
    return lh_measure_store_bandwidth(bytes);
  }, py::arg("bytes"), "Measured single-thread store bandwidth (GB/s) into a buffer of that many bytes.");
  m.def("pca_lighting_vectors", [](const Array<float>& lighting, const Array<float>& vectors, int visibility_order,
                                   int cosine_order) {
    const int lighting_order = visibility_order + cosine_order - 1;
    if (lighting.ndim() != 2 || lighting.shape(0) != lighting_order * lighting_order || lighting.shape(1) != 3)
      throw py::value_error("lighting must have shape (" + std::to_string(lighting_order * lighting_order) + ", 3)");
    if (vectors.ndim() != 2 || vectors.shape(1) != visibility_order * visibility_order)
      throw py::value_error("vectors must have shape (count, visibility_order^2)");
    py::array_t<float> out({vectors.shape(0), py::ssize_t(cosine_order) * cosine_order, py::ssize_t(3)});
    pca_lighting_vectors(lighting.data(), visibility_order, cosine_order, vectors.data(), std::size_t(vectors.shape(0)),
                         out.mutable_data());
    return out;
  }, py::arg("lighting"), py::arg("vectors"), py::kw_only(), py::arg("visibility_order"), py::arg("cosine_order") = 3,
     "PCA path: c_m = M_L^T b_m for each row b_m of vectors, (count, cosine_order^2, 3).");
}

}  // namespace prt::python
