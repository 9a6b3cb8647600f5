#include "prt/renderer.h"

#include "prt/gl_context.h"

#include "bindings.h"

namespace prt::python {

namespace {

RenderMethod parse_method(const std::string& name) {
  if (const auto method = parse_render_method(name)) return *method;
  throw py::value_error("method must be one of " + render_method_names() + "; got '" + name + "'");
}

// The context, the renderer and the bundle it draws, kept together and current.
struct PyRenderer {
  std::unique_ptr<GlContext> context;
  std::unique_ptr<Renderer> renderer;
  std::unique_ptr<BundleReader> bundle;

  // GL objects belong to this context: make it current before the renderer frees them
  // (another renderer's context may be current by then).
  ~PyRenderer() {
    if (renderer && context) {
      try {
        context->make_current();
      } catch (...) {
      }
      renderer.reset();
    }
  }

  Renderer& current() {
    context->make_current();
    return *renderer;
  }
};

py::array_t<float> read_pixels(const Renderer& r, bool alpha) {
  std::vector<float> rgba(std::size_t(r.width()) * r.height() * 4);
  r.read_pixels(rgba.data());
  const py::ssize_t channels = alpha ? 4 : 3;
  py::array_t<float> out({py::ssize_t(r.height()), py::ssize_t(r.width()), channels});
  float* o = out.mutable_data();
  for (std::size_t p = 0; p < std::size_t(r.width()) * r.height(); ++p)
    for (py::ssize_t c = 0; c < channels; ++c) o[p * std::size_t(channels) + std::size_t(c)] = rgba[p * 4 + std::size_t(c)];
  return out;
}

Camera make_camera(std::array<float, 3> eye, std::array<float, 3> target, std::array<float, 3> up, float fov,
                   float near_plane, float far_plane) {
  Camera camera;
  camera.eye = eye;
  camera.target = target;
  camera.up = up;
  camera.vertical_fov_degrees = fov;
  camera.near_plane = near_plane;
  camera.far_plane = far_plane;
  return camera;
}

std::string format_vector(const std::array<float, 3>& v) {
  return "(" + py::repr(py::float_(v[0])).cast<std::string>() + ", " + py::repr(py::float_(v[1])).cast<std::string>() +
         ", " + py::repr(py::float_(v[2])).cast<std::string>() + ")";
}

}  // namespace

void bind_camera(py::module_& m) {
  py::class_<Camera>(m, "Camera", "A perspective camera (renderer.h): eye, target, up, vertical field of view, clip planes.")
      .def(py::init(&make_camera),
           py::kw_only(), py::arg("eye") = Camera{}.eye, py::arg("target") = Camera{}.target,
           py::arg("up") = Camera{}.up, py::arg("vertical_fov_degrees") = Camera{}.vertical_fov_degrees,
           py::arg("near_plane") = Camera{}.near_plane, py::arg("far_plane") = Camera{}.far_plane)
      .def_readwrite("eye", &Camera::eye)
      .def_readwrite("target", &Camera::target)
      .def_readwrite("up", &Camera::up)
      .def_readwrite("vertical_fov_degrees", &Camera::vertical_fov_degrees)
      .def_readwrite("near_plane", &Camera::near_plane)
      .def_readwrite("far_plane", &Camera::far_plane)
      .def("__repr__", [](const Camera& c) {
        return "Camera(eye=" + format_vector(c.eye) + ", target=" + format_vector(c.target) + ", up=" + format_vector(c.up) +
               ", vertical_fov_degrees=" + py::repr(py::float_(c.vertical_fov_degrees)).cast<std::string>() + ")";
      });
}

void bind_renderer(py::module_& m) {
  py::tuple names(std::size(kRenderMethods));
  for (std::size_t i = 0; i < std::size(kRenderMethods); ++i) names[i] = kRenderMethods[i].name;
  m.attr("RENDER_METHODS") = names;
  py::class_<PyRenderer>(m, "Renderer",
                         "Headless OpenGL 4.5 renderer of PRT bundles (runtime/gl/include/prt/renderer.h).")
      .def(py::init([](int width, int height, const std::string& backend) {
             if (backend != "egl" && backend != "egl-device" && backend != "egl-surfaceless" && backend != "osmesa")
               throw py::value_error("backend must be 'egl' (the headless default: a hardware EGL device when there "
                                     "is one, else surfaceless), 'egl-device', 'egl-surfaceless' or 'osmesa'; got '" +
                                     backend + "'");
             auto self = std::make_unique<PyRenderer>();
             self->context = backend == "osmesa"           ? create_osmesa_context()
                             : backend == "egl-device"      ? create_egl_context(EglPlatform::device)
                             : backend == "egl-surfaceless" ? create_egl_context(EglPlatform::surfaceless)
                                                            : create_egl_context(EglPlatform::automatic);
             self->renderer = std::make_unique<Renderer>(width, height);
             return self;
           }),
           py::kw_only(), py::arg("width") = 640, py::arg("height") = 480, py::arg("backend") = "egl")
      .def_property_readonly("context_description", [](PyRenderer& self) {
        self.context->make_current();
        return self.context->description();
      })
      .def_property_readonly("width", [](PyRenderer& self) { return self.renderer->width(); })
      .def_property_readonly("height", [](PyRenderer& self) { return self.renderer->height(); })
      .def_property_readonly("visibility_order", [](PyRenderer& self) { return self.renderer->visibility_order(); })
      .def_property_readonly("pca_components", [](PyRenderer& self) { return self.renderer->pca_components(); })
      .def_property_readonly("has_raw", [](PyRenderer& self) { return self.renderer->has_raw(); })
      .def_property_readonly("has_indirect", [](PyRenderer& self) { return self.renderer->has_indirect(); },
                             "Whether the loaded bundle has the bounced-light transfer (chunk INDT, format 1.3).")
      .def_property("indirect", [](PyRenderer& self) { return self.renderer->indirect(); },
                    [](PyRenderer& self, bool value) { self.current().set_indirect(value); },
                    "Draw the bundle's bounced light (raw, pca, classic_prt, unoccluded): on by default where\n"
                    "the bundle has it; False draws direct light only (Renderer::set_indirect).")
      .def_property_readonly("has_representation_sets",
                             [](PyRenderer& self) { return self.renderer->has_representation_sets(); })
      .def_property_readonly("default_method",
                             [](PyRenderer& self) { return std::string(render_method_name(self.renderer->default_method())); },
                             "The method that means \"ours\" for the loaded bundle: per_mesh, raw or pca.")
      .def("load_bundle", [](PyRenderer& self, const std::string& path) {
        BundleResult result;
        std::unique_ptr<BundleReader> reader = BundleReader::open(path, &result);
        if (!reader) raise_bundle_error(path + ": " + result.message);
        if (BundleResult all = reader->validate_all(); !all) raise_bundle_error(path + ": " + all.message);
        try {
          self.current().load_bundle(*reader);
        } catch (const std::invalid_argument& error) {
          raise_bundle_error(path + ": " + error.what());
        }
        self.bundle = std::move(reader);
      }, py::arg("path"), "Open, validate and upload a bundle (raises prt.bundle.BundleError).")
      .def("set_camera", [](PyRenderer& self, const Camera& camera) { self.current().set_camera(camera); },
           py::arg("camera"))
      .def("set_camera", [](PyRenderer& self, std::array<float, 3> eye, std::array<float, 3> target,
                            std::array<float, 3> up, float fov, float near_plane, float far_plane) {
        self.current().set_camera(make_camera(eye, target, up, fov, near_plane, far_plane));
      }, py::kw_only(), py::arg("eye"), py::arg("target"), py::arg("up") = std::array<float, 3>{0, 1, 0},
         py::arg("fov") = 50.0f, py::arg("near") = 0.05f, py::arg("far") = 200.0f)
      .def("set_lighting", [](PyRenderer& self, const Array<float>& coefficients, bool update_tables) {
        if (coefficients.ndim() != 2 || coefficients.shape(1) != 3)
          throw py::value_error("lighting must have shape (order^2, 3)");
        const int order = order_of_count(coefficients.shape(0), "set_lighting");
        self.current().set_lighting(coefficients.data(), order, update_tables);
      }, py::arg("coefficients"), py::kw_only(), py::arg("update_tables") = true,
         "RGB SH lighting (order^2, 3); rebuilds the LH table and PCA vectors unless update_tables=False.")
      .def("set_sun", [](PyRenderer& self, std::array<float, 3> direction, std::array<float, 3> irradiance,
                         const std::string& window) {
        const auto kind = parse_sh_window(window);
        if (!kind) throw py::value_error(std::string("window must be one of ") + kShWindowNames + "; got '" + window + "'");
        try {
          self.current().set_sun(direction, irradiance, *kind);
        } catch (const std::invalid_argument& error) {
          throw py::value_error(error.what());
        }
      }, py::kw_only(), py::arg("direction"), py::arg("irradiance"), py::arg("window") = "none",
         "The analytic sun (Renderer::set_sun): direction towards it, irradiance = radiance x solid angle (RGB), "
         "the band window of its visibility reconstruction. Light the SH with the sky alone (sky_lighting(sun=False)).")
      .def("clear_sun", [](PyRenderer& self) { self.current().clear_sun(); }, "Turn the analytic sun off.")
      .def("set_environment", [](PyRenderer& self, const Array<float>& image) {
        if (image.ndim() != 3 || image.shape(2) != 3) throw py::value_error("the environment must be (height, width, 3)");
        try {
          self.current().set_environment(image.data(), int(image.shape(1)), int(image.shape(0)));
        } catch (const std::invalid_argument& error) {
          throw py::value_error(error.what());
        }
      }, py::arg("image"), "A lat-long radiance image (y_up, row 0 at the zenith) drawn behind the scene, "
                           "with the analytic sun's disc (Renderer::set_environment).")
      .def("clear_environment", [](PyRenderer& self) { self.current().clear_environment(); })
      .def_property_readonly("has_environment", [](PyRenderer& self) { return self.renderer->has_environment(); })
      .def_property_readonly("has_sun", [](PyRenderer& self) { return self.renderer->has_sun(); })
      .def_property("lh_parameterization",
                    [](PyRenderer& self) { return std::string(lh_parameterization_name(self.renderer->lh_parameterization())); },
                    [](PyRenderer& self, const std::string& name) {
                      const auto parsed = parse_lh_parameterization(name);
                      if (!parsed) throw py::value_error("lh_parameterization must be dual_paraboloid, octahedral, cube_map or latitude_longitude, got '" +
                                                         name + "'");
                      self.current().set_lh_parameterization(*parsed);
                    },
                    "The LH table's parameterisation: dual_paraboloid (default), octahedral, cube_map or\n"
                    "latitude_longitude (runtime/lh/include/prt/lh_parameterization.h).")
      .def_property("lh_resolution", [](PyRenderer& self) { return self.renderer->lh_resolution(); },
                    [](PyRenderer& self, int resolution) {
                      try {
                        self.current().set_lh_resolution(resolution);
                      } catch (const std::invalid_argument& error) {
                        throw py::value_error(error.what());
                      }
                    },
                    "Texels per tile side R of the LH table (2..256, default 32). Equal texel counts: dual_paraboloid\n"
                    "and latitude_longitude 32, octahedral 45, cube_map 18 (prt.render.EQUAL_TEXEL_RESOLUTION).")
      .def_property("lh_precision",
                    [](PyRenderer& self) { return std::string(self.renderer->lh_half_precision() ? "float16" : "float32"); },
                    [](PyRenderer& self, const std::string& name) {
                      if (name != "float32" && name != "float16")
                        throw py::value_error("lh_precision must be float32 or float16, got '" + name + "'");
                      self.current().set_lh_half_precision(name == "float16");
                    },
                    "Storage of the LH table: float32 (RGBA32F, the default) or float16 (RGBA16F), uploaded through\n"
                    "a persistently mapped buffer either way (Renderer::set_lh_half_precision).")
      .def_property("sun_shadow_map",
                    [](PyRenderer& self) { return self.renderer->sun_shadow_map_resolution(); },
                    [](PyRenderer& self, int resolution) {
                      try {
                        self.current().set_sun_shadow_map(resolution);
                      } catch (const std::invalid_argument& error) {
                        throw py::value_error(error.what());
                      }
                    },
                    "Texels per side of the sun's shadow map (Renderer::set_sun_shadow_map), 0: off (the default).")
      .def("render", [](PyRenderer& self, const std::string& method) { self.current().render(parse_method(method)); },
           py::arg("method") = "raw", "Draw one frame with a method of RENDER_METHODS, as Renderer::render in C++.")
      .def("read_pixels", [](PyRenderer& self, bool alpha) { return read_pixels(self.current(), alpha); },
           py::kw_only(), py::arg("alpha") = false,
           "The last frame's linear radiance (height, width, 3), top row first (alpha=True: 4 channels).")
      .def("render_image", [](PyRenderer& self, const std::string& method, bool alpha) {
        Renderer& r = self.current();
        r.render(parse_method(method));
        return read_pixels(r, alpha);
      }, py::arg("method") = "raw", py::kw_only(), py::arg("alpha") = false, "render(method), then read_pixels(alpha=alpha).")
      .def("draw", [](PyRenderer& self, const std::string& method) { self.current().render(parse_method(method)); },
           py::arg("method") = "raw", "Alias of render (kept for one release).")
      .def_property("base_level_only", [](PyRenderer& self) { return self.renderer->base_level_only(); },
                    [](PyRenderer& self, bool value) { self.current().set_base_level_only(value); },
                    "Sample material textures at mip level 0 (tests compare against a CPU evaluation).")
      .def_property_readonly("lighting_order", [](PyRenderer& self) { return self.renderer->lighting_order(); },
                             "The lighting order the tables use, N + N_H - 1 (0 before load_bundle).")
      .def_property("cosine_order", [](PyRenderer& self) { return self.renderer->cosine_order(); },
                    [](PyRenderer& self, int value) {
                      try {
                        self.current().set_cosine_order(value);
                      } catch (const std::invalid_argument& error) {
                        throw py::value_error(error.what());
                      }
                    },
                    "Order N_H of the clamped cosine in the LH table and the PCA vectors (3, 5 or 7; default 3);\n"
                    "the lighting used is of order N + N_H - 1. The unshadowed baseline stays order 3.")
      .def_property_readonly("timings", [](PyRenderer& self) {
        const FrameTimings& t = self.renderer->timings();
        py::dict d;
        d["lh_update_us"] = t.lh_update_us;
        d["pca_update_us"] = t.pca_update_us;
        d["draw_us"] = t.draw_us;
        d["gpu_draw_us"] = t.gpu_draw_us;
        d["frame"] = t.frame;
        d["gpu_frame"] = t.gpu_frame;
        return d;
      }, "The last frame's timings: lh_update_us, pca_update_us, draw_us (wall clock), frame (its\n"
         "number), gpu_draw_us of gpu_frame (the newest frame whose GL timer query has completed).")
      .def_property("finish_frames", [](PyRenderer& self) { return self.renderer->finish_frames(); },
                    [](PyRenderer& self, bool value) { self.current().set_finish_frames(value); },
                    "render() ends with glFinish (default True). False pipelines the frames: draw_us is the\n"
                    "submission, and the GL timer of each frame is read once it completes, never waited for.")
      .def("finish", [](PyRenderer& self) { self.current().finish(); },
           "glFinish, then every pending frame's GL timer query is read.")
      .def("take_gpu_frame_times", [](PyRenderer& self) {
        py::list times;
        for (const GpuFrameTime& t : self.current().take_gpu_frame_times()) times.append(py::make_tuple(t.frame, t.microseconds));
        return times;
      }, "[(frame, microseconds)] of the GL timer queries completed since the last call, in frame order.")
      .def("lh_texture", [](PyRenderer& self) {
        const LhTable* table = self.renderer->lh_table();
        if (!table) throw py::value_error("load a bundle first");
        const std::vector<float> layers = self.renderer->lh_texture_layers();
        const py::ssize_t count = py::ssize_t(layers.size() / (table->texel_count() * 4));
        py::array_t<float> out({count, py::ssize_t(table->layout().height), py::ssize_t(table->layout().width), py::ssize_t(4)});
        std::copy(layers.begin(), layers.end(), out.mutable_data());
        return out;
      }, "The LH texture's layers as uploaded, (3 * ceil(N^2/4), height, width, 4).");
}

}  // namespace prt::python
