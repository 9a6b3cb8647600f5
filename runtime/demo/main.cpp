// prt-demo: draws a PRT bundle with every method.
//
//   prt-demo BUNDLE [--probes DIR] [--hour H]         GLFW window: orbit (arrows / drag), 1 raw,
//                                                    2 PCA, 3 unshadowed, L toggles the LH update,
//                                                    [ ] time of day, A animates the day, P cycles
//                                                    sky / each probe / probe day cycle,
//                                                    U toggles the analytic sun, M its shadow
//                                                    map, I the baked bounced light, S saves
//                                                    demo.png, Esc quits
//   prt-demo BUNDLE --headless --out frame.png [--size WxH] [--method auto|raw|pca|per_mesh|unshadowed]
//   sky options everywhere: --hour H --turbidity T --latitude L --day D --sun analytic|sh
//                           --shadow-map N --sun-window W
//   prt-demo BUNDLE [BUNDLE...] --bench [--frames N] [--size WxH] [--json FILE] [--markdown FILE] [--probes DIR]
//   (in the window, --frames N closes it after N frames and --out saves the last one)
//
// View: the bundle's camera hint, else the geometry framed (scene_view.h). Lighting: the
// Preetham sky at --hour (45N, midsummer, turbidity 3; order N + 2), its sun analytic
// (per pixel, Renderer::set_sun, its shadow from a 2048^2 shadow map unless --shadow-map
// says otherwise) or, with --sun sh, Hann-windowed in the SH; the window also offers the
// probes. --bench moves the camera and the sun (09:00 to
// 15:00) across its frames, with the SH lighting (the sky's, or with --probes the day
// cycle's blend) computed and timed before each timed frame. Frame time is the CPU wall
// clock around the LH update + draw + glFinish, with and without the update; then the
// frames pipelined (no glFinish), on the wall clock over the pass and on the GL timer
// queries read as they complete (on llvmpipe those cover part of the work only: the wall
// clock is trusted there).
#include <glad/gl.h>  // before GLFW: glad replaces GL/gl.h
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <png.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "prt/clamped_cosine.h"
#include "prt/gl_context.h"
#include "prt/day_cycle.h"
#include "prt/limits.h"
#include "prt/probe.h"
#include "prt/sh.h"
#include "prt/sh_projection.h"
#include "prt/sh_rotation.h"
#include "prt/sky.h"
#include "prt/renderer.h"
#include "prt/scene_view.h"

namespace {

struct Options {
  std::string bundle, out = "frame.png", json, markdown, method = "auto", probes;
  std::vector<std::string> more_bundles;  // --bench: every bundle's methods in one table
  double hour = 10.5;
  prt::SkySettings sky;  // turbidity, day, latitude, sun window; the hour comes from `hour`
  bool headless = false, bench = false, frames_given = false, out_given = false;
  bool analytic_sun = true;  // --sun analytic (the default) or sh: the sun per pixel, or in the SH lighting
  int shadow_map = 2048;     // --shadow-map N: the analytic sun's shadow from a map of N^2 texels (0: from the bake)
  bool aces = true;          // --tone aces (filmic, the default) or reinhard
  double exposure = -1.0;    // --exposure X; negative: auto, from the lighting (auto_exposure)
  bool background = true;    // --background sky|none: the environment drawn behind the scene
  int width = 960, height = 540, frames = 30, cosine_order = 3;
};

[[noreturn]] void usage(const char* message) {
  std::fprintf(stderr, "prt-demo: %s\nusage: prt-demo BUNDLE [--headless --out FILE.png] [BUNDLE... --bench [--frames N] [--json F] [--markdown F]] "
                       "[--size WxH] [--method auto|raw|pca|per_mesh|unshadowed] [--hour H] [--turbidity T] [--latitude L] [--day D] "
                       "[--sun analytic|sh] [--shadow-map N] [--sun-window none|hann|lanczos|sinc4|nonnegative] [--cosine-order 3|5|7] "
               "[--tone aces|reinhard] [--exposure auto|X] [--background sky|none] [--probes DIR]\n",
               message);
  std::exit(2);
}

double number(const std::string& text, const std::string& option) {
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !std::isfinite(value)) usage((option + " needs a number, got '" + text + "'").c_str());
  return value;
}

prt::ShWindowKind sun_window_of(const std::string& name) {
  if (const auto window = prt::parse_sh_window(name)) return *window;
  usage((std::string("--sun-window must be one of ") + prt::kShWindowNames).c_str());
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage(("missing value after " + a).c_str());
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      std::printf("usage: prt-demo BUNDLE [--headless --out FILE.png] [BUNDLE... --bench [--frames N] [--json F] "
                  "[--markdown F]] [--size WxH] "
                  "[--method auto|raw|pca|per_mesh|unshadowed]\n"
                  "                [--hour H] [--turbidity T] [--latitude L] [--day D] [--sun analytic|sh] [--shadow-map N]\n"
                  "                [--sun-window W] [--tone aces|reinhard] [--exposure auto|X] [--background sky|none]\n"
                  "                [--probes DIR]\n"
                  "                [--cosine-order 3|5|7]   (clamped-cosine order of the LH table and PCA vectors)\n"
                  "Sky: Preetham 1999 at solar time H (default 10.5), turbidity T (3, in 1.7..12), latitude L\n"
                  "(45), day of year D (172). The sun: analytic (default: per pixel, exact cosine, its shadow from the\n"
                  "baked visibility, or from a shadow map of N x N texels: --shadow-map, default 2048, 0 for the bake's)\n"
                  "or sh (in the SH lighting, windowed by W, default hann). The window also offers the probes in DIR;\n"
                  "keys: U toggles the analytic sun, M its shadow map, I the bundle's baked bounced light (format 1.3).\n"
                  "Display: the filmic ACES fit (Narkowicz 2015) or\n"
                  "Reinhard after an exposure that puts a white up-facing surface at middle grey (auto) or X; the sky\n"
                  "(or the probe) with the sun's disc behind the scene unless --background none.\n");
      std::exit(0);
    } else if (a == "--headless") o.headless = true;
    else if (a == "--bench") o.bench = true;
    else if (a == "--out") o.out = value(), o.out_given = true;
    else if (a == "--json") o.json = value();
    else if (a == "--markdown") o.markdown = value();
    else if (a == "--method") o.method = value();
    else if (a == "--probes") o.probes = value();
    else if (a == "--hour") o.hour = number(value(), a);
    else if (a == "--turbidity") o.sky.turbidity = number(value(), a);
    else if (a == "--latitude") o.sky.latitude_degrees = number(value(), a);
    else if (a == "--day") o.sky.day_of_year = number(value(), a);
    else if (a == "--sun-window") o.sky.sun_window = sun_window_of(value());
    else if (a == "--tone") {
      const std::string curve = value();
      if (curve != "aces" && curve != "reinhard") usage("--tone must be aces or reinhard");
      o.aces = curve == "aces";
    } else if (a == "--exposure") {
      const std::string text = value();
      o.exposure = text == "auto" ? -1.0 : number(text, a);
      if (text != "auto" && !(o.exposure > 0.0)) usage("--exposure must be auto or a positive number");
    } else if (a == "--background") {
      const std::string kind = value();
      if (kind != "sky" && kind != "none") usage("--background must be sky or none");
      o.background = kind == "sky";
    } else if (a == "--shadow-map") {
      const double n = number(value(), a);
      if (n != std::floor(n) || (n != 0 && (n < 64 || n > 8192))) usage("--shadow-map must be 0 or 64..8192");
      o.shadow_map = int(n);
    } else if (a == "--sun") {
      const std::string kind = value();
      if (kind != "analytic" && kind != "sh") usage("--sun must be analytic or sh");
      o.analytic_sun = kind == "analytic";
    }
    else if (a == "--cosine-order") {
      const double n = number(value(), a);
      if (!prt::is_cosine_order(int(n)) || n != std::floor(n)) usage("--cosine-order must be 3, 5 or 7");
      o.cosine_order = int(n);
    }
    else if (a == "--frames") o.frames = std::max(1, std::atoi(value().c_str())), o.frames_given = true;
    else if (a == "--size") {
      const std::string s = value();
      if (std::sscanf(s.c_str(), "%dx%d", &o.width, &o.height) != 2 || o.width < 1 || o.height < 1)
        usage("--size must look like 1280x720");
    } else if (!a.empty() && a[0] == '-') usage(("unknown option " + a).c_str());
    else if (o.bundle.empty()) o.bundle = a;
    else o.more_bundles.push_back(a);
  }
  if (!o.more_bundles.empty() && !o.bench) usage("several bundles are for --bench only (the talk's table)");
  if (o.bundle.empty()) usage("no bundle given");
  if (!o.probes.empty() && o.headless)
    usage("--probes lights the window (key P) and --bench (the day cycle's blend); --headless renders the sky at --hour");
  try {
    double direction[3];
    prt::sun_direction(o.sky, direction);  // checks the sky settings
  } catch (const std::invalid_argument& error) {
    usage(error.what());
  }
  return o;
}

// "auto" (the default): ours as the bundle stores it: per_mesh for a bundle with
// representation sets, raw where it has raw visibility, else PCA.
prt::RenderMethod method_of(const std::string& name, const prt::Renderer& renderer) {
  if (name == "auto") return renderer.default_method();
  const auto method = prt::parse_render_method(name);
  if (method == prt::RenderMethod::raw || method == prt::RenderMethod::pca || method == prt::RenderMethod::unshadowed ||
      method == prt::RenderMethod::per_mesh)
    return *method;
  usage("--method must be auto, raw, pca, per_mesh or unshadowed");
}

std::vector<float> daylight(int order, prt::SkySettings sky, double hour, bool analytic_sun = false) {
  sky.hour = hour;
  sky.include_sun = !analytic_sun;
  const std::vector<double> c = prt::sky_lighting(sky, order, 64);
  return std::vector<float>(c.begin(), c.end());
}

// The sky at `hour` (`lighting`: daylight of the same settings): with the analytic sun, the
// dome in the SH and the sun per pixel (Renderer::set_sun, irradiance = radiance x solid
// angle); else all of it in the SH.
void light_sky(prt::Renderer& renderer, const std::vector<float>& lighting, prt::SkySettings sky, double hour,
               bool analytic_sun, bool update = true) {
  renderer.set_lighting(lighting.data(), renderer.lighting_order(), update);
  if (!analytic_sun) {
    renderer.clear_sun();
    return;
  }
  if (!update && renderer.has_sun()) return;  // "without the LH update": the sun's vectors kept too
  sky.hour = hour;
  double direction[3], radiance[3];
  prt::sun_direction(sky, direction);
  prt::sun_radiance(sky, radiance);
  renderer.set_sun({float(direction[0]), float(direction[1]), float(direction[2])},
                   {float(prt::kSunSolidAngle * radiance[0]), float(prt::kSunSolidAngle * radiance[1]),
                    float(prt::kSunSolidAngle * radiance[2])});
}

// The window's lighting: the Preetham sky at `hour`, one of the probes, or the probes
// blended through the day (when all six of the day's probes loaded).
struct DemoLighting {
  std::vector<std::string> names;                 // probe names, in load order
  std::vector<std::vector<double>> probes;        // SH per probe (order^2 x 3)
  std::vector<prt::LatLongImage> images;          // the probes themselves, for the background
  std::vector<prt::ExtractedLight> lights;        // each probe's dominant light (probe.h), for the analytic sun
  std::vector<std::vector<double>> residuals;     // SH of each probe without it (empty: no light to take out)
  std::unique_ptr<prt::DayCycle> day_cycle;       // when all of the day's probes loaded (day_cycle.h)
  int mode = 0;                                   // 0 sky, 1..n probe n-1, n+1 day cycle

  int mode_count() const { return 1 + int(probes.size()) + (day_cycle ? 1 : 0); }

  static DemoLighting load(const std::string& directory, int order, const prt::SkySettings& sky) {
    DemoLighting d;
    if (directory.empty()) return d;
    std::vector<std::string> names;
    for (const prt::DayCycleKey& key : prt::kDayCycleKeys) names.push_back(key.probe);
    names.insert(names.end(), {"studio", "interior"});
    std::vector<prt::LatLongImage> day_images;
    for (const std::string& name : names) {
      const std::string path = directory + "/" + name + ".exr";
      try {
        prt::ProbeRepairs repairs;
        prt::LatLongImage image = prt::load_exr_probe(path, &repairs);
        d.probes.push_back(prt::project_probe(image, order));
        d.names.push_back(name);
        prt::ExtractedLight light = prt::extract_dominant_light(image);
        d.residuals.push_back(light.has_light ? prt::project_probe(light.image, order) : std::vector<double>{});
        light.image = prt::LatLongImage{};  // only its direction and irradiance are needed
        d.lights.push_back(light);
        d.images.push_back(image);
        if (day_images.size() < prt::kDayCycleKeyCount && name == prt::kDayCycleKeys[day_images.size()].probe)
          day_images.push_back(std::move(image));
      } catch (const std::exception& error) {
        std::fprintf(stderr, "prt-demo: skipping probe: %s\n", error.what());
      }
    }
    if (day_images.size() == prt::kDayCycleKeyCount) d.day_cycle = std::make_unique<prt::DayCycle>(day_images, order, sky);
    return d;
  }

  std::string label(double hour) const {
    char text[64];
    if (mode == 0) std::snprintf(text, sizeof(text), "sky %05.2fh", hour);
    else if (mode <= int(names.size())) std::snprintf(text, sizeof(text), "probe %s", names[std::size_t(mode - 1)].c_str());
    else std::snprintf(text, sizeof(text), "probe day cycle %05.2fh", hour);
    return text;
  }

  // The probe drawn behind the scene in this mode (none for the sky and the day cycle).
  const prt::LatLongImage* image() const {
    return mode >= 1 && mode <= int(images.size()) ? &images[std::size_t(mode - 1)] : nullptr;
  }

  // The probe's dominant light in this mode, when it has one (the analytic sun of a probe).
  const prt::ExtractedLight* light() const {
    return mode >= 1 && mode <= int(lights.size()) && lights[std::size_t(mode - 1)].has_light
               ? &lights[std::size_t(mode - 1)] : nullptr;
  }

  // The SH of this mode's probe without its dominant light.
  std::vector<float> residual() const {
    const std::vector<double>& c = residuals[std::size_t(mode - 1)];
    return std::vector<float>(c.begin(), c.end());
  }

  std::vector<float> at(int order, const prt::SkySettings& sky, double hour) const {
    if (mode == 0) return daylight(order, sky, hour);
    const std::vector<double> c = mode <= int(probes.size()) ? probes[std::size_t(mode - 1)] : day_cycle->lighting(hour);
    return std::vector<float>(c.begin(), c.end());
  }
};

// Linear radiance to 8-bit sRGB as prt.render.tone_map: the exposure, then the ACES fit of
// Narkowicz (2015), x (2.51 x + 0.03) / (x (2.43 x + 0.59) + 0.14), or Reinhard x / (1 + x),
// then the sRGB transfer function. `channels`: 4 for RGBA8 (alpha 255), 3 for RGB8.
std::vector<unsigned char> tone_mapped(const std::vector<float>& rgba, int width, int height, double exposure,
                                       bool aces, int channels = 3) {
  std::vector<unsigned char> pixels(std::size_t(width) * height * std::size_t(channels), 255);
  for (std::size_t p = 0; p < std::size_t(width) * height; ++p)
    for (int c = 0; c < 3; ++c) {
      double x = std::max(double(rgba[p * 4 + std::size_t(c)]) * exposure, 0.0);
      x = aces ? std::clamp(x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0) : x / (1.0 + x);
      x = x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1.0 / 2.4) - 0.055;
      pixels[p * std::size_t(channels) + std::size_t(c)] =
          static_cast<unsigned char>(std::lround(std::min(x, 1.0) * 255.0));
    }
  return pixels;
}

// prt.render.auto_exposure: key pi / E, E the luminance of a white up-facing surface's
// irradiance, Σ_k L_k h_k(up) (order-3 cosine, h_lm = z_l sqrt(4 pi / (2l + 1)) y_lm) plus
// the analytic sun's E_sun max(s_y, 0).
double auto_exposure(const std::vector<float>& lighting, const prt::Renderer& renderer, double key = 0.18) {
  const std::vector<double> zonal = prt::clamped_cosine_zonal(3);
  double y[9];
  prt::sh_evaluate<double>(3, 0.0, 1.0, 0.0, y);
  const double luminance[3] = {0.2126, 0.7152, 0.0722};
  double irradiance = 0.0;
  for (int i = 0; i < 9 && std::size_t(3 * i + 2) < lighting.size(); ++i) {
    const int l = i < 1 ? 0 : i < 4 ? 1 : 2;
    const double h = zonal[std::size_t(l)] * std::sqrt(4.0 * 3.14159265358979 / (2 * l + 1)) * y[i];
    for (int c = 0; c < 3; ++c) irradiance += h * lighting[std::size_t(3 * i + c)] * luminance[c];
  }
  if (renderer.has_sun()) {
    const std::array<float, 3> s = renderer.sun_direction(), e = renderer.sun_irradiance();
    irradiance += std::max(double(s[1]), 0.0) * (e[0] * luminance[0] + e[1] * luminance[1] + e[2] * luminance[2]);
  }
  return irradiance > 0.0 ? key * 3.14159265358979 / irradiance : 1.0;
}

// The sky at `hour` as a lat-long image (the Preetham radiance, sky.h) for the background.
std::vector<float> sky_image(prt::SkySettings sky, double hour, int height = 128) {
  sky.hour = hour;
  const int width = 2 * height;
  const std::vector<double> directions = prt::latlong_directions(height, width, prt::LatLongFrame::y_up);
  std::vector<float> image(std::size_t(width) * height * 3);
  for (std::size_t p = 0; p < std::size_t(width) * height; ++p) {
    double rgb[3];
    prt::sky_radiance(sky, &directions[3 * p], rgb);
    for (int c = 0; c < 3; ++c) image[3 * p + std::size_t(c)] = float(rgb[c]);
  }
  return image;
}

void write_png(const std::string& path, const std::vector<float>& rgba, int width, int height, double exposure,
               bool aces) {
  const std::vector<unsigned char> pixels = tone_mapped(rgba, width, height, exposure, aces);
  const std::string temporary = path + ".tmp";
  FILE* file = std::fopen(temporary.c_str(), "wb");
  if (!file) throw std::runtime_error("cannot write " + path);
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    std::fclose(file);
    std::remove(temporary.c_str());
    throw std::runtime_error("PNG encoding failed for " + path);
  }
  png_init_io(png, file);
  png_set_IHDR(png, info, png_uint_32(width), png_uint_32(height), 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_sRGB(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
  png_write_info(png, info);
  for (int y = 0; y < height; ++y) png_write_row(png, &pixels[std::size_t(y) * width * 3]);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  std::fclose(file);
  if (std::rename(temporary.c_str(), path.c_str()) != 0) throw std::runtime_error("cannot write " + path);
}

// Whole or not at all, as write_png: through path.tmp, renamed when complete, so that a
// stopped bench leaves no half table where the last one was.
void write_text(const std::string& path, const std::string& text) {
  const std::string temporary = path + ".tmp";
  FILE* file = std::fopen(temporary.c_str(), "w");
  if (!file) throw std::runtime_error("cannot write " + path);
  const bool written = std::fputs(text.c_str(), file) >= 0;
  if (std::fclose(file) != 0 || !written || std::rename(temporary.c_str(), path.c_str()) != 0) {
    std::remove(temporary.c_str());
    throw std::runtime_error("cannot write " + path);
  }
}

std::unique_ptr<prt::BundleReader> open_bundle(const std::string& path) {
  prt::BundleResult result;
  auto reader = prt::BundleReader::open(path, &result);
  if (reader) result = reader->validate_all();
  if (!reader || !result) throw std::runtime_error(path + ": " + result.message);
  return reader;
}

// The bundle every mode draws, loaded as the options say, and the view it is seen from.
// A GL context must be current.
struct Scene {
  std::unique_ptr<prt::BundleReader> reader;
  prt::Renderer renderer;
  prt::OrbitView view;

  explicit Scene(const Options& o) : reader(open_bundle(o.bundle)), renderer(o.width, o.height) {
    renderer.load_bundle(*reader);
    renderer.set_cosine_order(o.cosine_order);
    renderer.set_sun_shadow_map(o.shadow_map);
    view = prt::bundle_view(*reader, float(o.width) / float(o.height));
  }
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// What a bundle's methods are called in the table: "raw order N", "PCA M (order N)",
// "per mesh (format 1.2)"; the unshadowed baseline once.
std::vector<std::pair<std::string, prt::RenderMethod>> bench_methods(const prt::Renderer& renderer, bool first) {
  std::vector<std::pair<std::string, prt::RenderMethod>> methods;
  if (first) methods.push_back({"unshadowed", prt::RenderMethod::unshadowed});
  const std::string order = std::to_string(renderer.visibility_order());
  if (renderer.has_raw()) methods.push_back({"raw order " + order, prt::RenderMethod::raw});
  if (renderer.pca_components() > 0)
    methods.push_back({"PCA " + std::to_string(renderer.pca_components()) + " (order " + order + ")",
                       prt::RenderMethod::pca});
  if (renderer.has_representation_sets()) methods.push_back({"per mesh (format 1.2)", prt::RenderMethod::per_mesh});
  return methods;
}

int bench(const Options& o) {
  // the lighting of each frame: the day cycle's blend of its two probes when --probes holds
  // all six of the day's, else the sky projected at the frame's hour
  const bool day_cycle = !o.probes.empty();
  if (day_cycle && !DemoLighting::load(o.probes, 2, o.sky).day_cycle)
    usage(("--bench --probes needs the day's six probes in " + o.probes + " (day_cycle.h)").c_str());
  auto context = prt::create_egl_context();
  // which clock to trust: a CPU rasteriser's timer query covers only part of the work
  const std::string description = context->description();
  const bool software = description.find("llvmpipe") != std::string::npos ||
                        description.find("softpipe") != std::string::npos;
  std::vector<std::string> bundles = {o.bundle};
  bundles.insert(bundles.end(), o.more_bundles.begin(), o.more_bundles.end());
  std::printf("prt-demo --bench: %zu bundle(s), %dx%d, %d frames per figure, %s\n", bundles.size(), o.width, o.height,
              o.frames, description.c_str());
  const char* source = day_cycle ? "the day cycle's probe blend" : "the sky's SH projection";
  std::printf("  lighting per frame: %s; LH update: Renderer::set_lighting (table written into the upload buffer, "
              "PCA vectors)\n", source);
  std::printf("  %-24s %22s %22s %22s %14s %8s %10s %10s   (trusted: %s)\n", "method", "with LH update",
              "without LH update", "pipelined", "GL timer", "update", "LH us", "light us",
              software ? "wall clock, a CPU rasteriser" : "GL timer query, a GPU");
  std::string json = "{\"size\": [" + std::to_string(o.width) + ", " + std::to_string(o.height) + "], \"methods\": {";
  std::string markdown = "| method | with LH update (ms) | fps | without LH update (ms) | fps | pipelined (ms) | fps | "
                         "GL timer (ms) | update share | LH update (µs) | lighting (µs) |\n"
                         "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  bool first = true;
  std::vector<std::string> used;  // a row name twice (two bundles of one kind) gets its file's name
  for (std::size_t b = 0; b < bundles.size(); ++b) {
    Options one = o;
    one.bundle = bundles[b];
    Scene scene(one);
    prt::Renderer& renderer = scene.renderer;
    const prt::OrbitView& view = scene.view;
    const int order = renderer.lighting_order();
    const DemoLighting probes = day_cycle ? DemoLighting::load(o.probes, order, o.sky) : DemoLighting{};
    for (auto [name, method] : bench_methods(renderer, b == 0)) {
      if (std::find(used.begin(), used.end(), name) != used.end())
        name += " [" + bundles[b].substr(bundles[b].find_last_of('/') + 1) + "]";
      used.push_back(name);
      // Three passes over the same frames: with the LH update and without it, each frame
      // ended by glFinish (its whole cost on the wall clock); then with the update and the
      // frames pipelined as a game draws them (no glFinish: the CPU submits the next frame
      // while the GPU draws this one), timed as the passes' wall clock over its frames and by
      // the GL timer queries, read as each completes (frame_timer.h).
      double results[2] = {0, 0}, pipelined_ms = 0, gpu_ms = 0, finished_gpu_ms = 0;
      std::vector<double> lighting_us, update_us;  // per frame with the update: what the frame's lighting cost
      for (int pass = 0; pass < 3; ++pass) {
        const bool update = pass != 1, pipelined = pass == 2;
        renderer.set_finish_frames(!pipelined);
        std::vector<double> frames, gpu_frames;
        std::chrono::steady_clock::time_point timed_start;
        for (int f = 0; f < o.frames + 2; ++f) {  // two warm-up frames (shader compilation)
          if (f == 2) {
            renderer.finish();
            renderer.take_gpu_frame_times();  // the warm-up frames' times
            timed_start = std::chrono::steady_clock::now();
          }
          const float t = float(f) / float(o.frames);
          renderer.set_camera(prt::orbit_camera(view, view.yaw - 0.4f + 0.8f * t, view.pitch));
          const double hour = 9.0 + 6.0 * double(t);
          const auto lit = std::chrono::steady_clock::now();
          std::vector<float> lighting;
          if (probes.day_cycle) {
            const std::vector<double> blend = probes.day_cycle->lighting(hour);
            lighting.assign(blend.begin(), blend.end());
          } else {
            lighting = daylight(order, o.sky, hour, o.analytic_sun);
          }
          const double lighting_time = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - lit).count();
          const auto start = std::chrono::steady_clock::now();
          if (day_cycle) {  // all of the blend's light in its SH, as the window's day cycle
            renderer.set_lighting(lighting.data(), order, update || f == 0);
            renderer.clear_sun();
          } else {
            light_sky(renderer, lighting, o.sky, hour, o.analytic_sun, update || f == 0);
          }
          renderer.render(method);
          if (f >= 2) {
            frames.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
            if (pass == 0) {
              lighting_us.push_back(lighting_time);
              update_us.push_back(renderer.timings().lh_update_us + renderer.timings().pca_update_us);
            }
          }
        }
        renderer.finish();
        for (const prt::GpuFrameTime& g : renderer.take_gpu_frame_times()) gpu_frames.push_back(g.microseconds / 1000.0);
        if (pipelined) {
          // the pass's frames end when the GPU has drawn its last: the wall clock to there
          const double pass_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - timed_start).count();
          pipelined_ms = pass_ms / double(o.frames);
          gpu_ms = median(gpu_frames);
        } else {
          results[pass] = median(frames);
          if (pass == 0) finished_gpu_ms = median(gpu_frames);
        }
      }
      renderer.set_finish_frames(true);
      const double lh_us = median(update_us), light_us = median(lighting_us);
      // the update's share of the frame: what the frame loses without it (noise can make it < 0)
      const double update_share = 1.0 - results[1] / results[0];
      std::printf("  %-24s %10.2f ms %6.1f fps %10.2f ms %6.1f fps %10.2f ms %6.1f fps %11.2f ms %7.0f%% %10.0f %10.0f\n",
                  name.c_str(), results[0], 1000.0 / results[0], results[1], 1000.0 / results[1], pipelined_ms,
                  1000.0 / pipelined_ms, gpu_ms, 100.0 * update_share, lh_us, light_us);
      json += std::string(first ? "" : ", ") + "\"" + name + "\": {\"with_lh_update_ms\": " +
              std::to_string(results[0]) + ", \"without_lh_update_ms\": " + std::to_string(results[1]) +
              ", \"pipelined_ms\": " + std::to_string(pipelined_ms) + ", \"gl_timer_draw_ms\": " +
              std::to_string(gpu_ms) + ", \"gl_timer_finished_draw_ms\": " + std::to_string(finished_gpu_ms) +
              ", \"update_share\": " + std::to_string(update_share) + ", \"lh_update_us\": " + std::to_string(lh_us) +
              ", \"lighting_us\": " + std::to_string(light_us) + ", \"bundle\": \"" + bundles[b] + "\"}";
      char line[400];
      std::snprintf(line, sizeof(line), "| %s | %.2f | %.1f | %.2f | %.1f | %.2f | %.1f | %.2f | %.0f%% | %.0f | %.0f |\n",
                    name.c_str(), results[0], 1000.0 / results[0], results[1], 1000.0 / results[1], pipelined_ms,
                    1000.0 / pipelined_ms, gpu_ms, 100.0 * update_share, lh_us, light_us);
      markdown += line;
      first = false;
    }
  }
  json += std::string("}, \"trusted_clock\": \"") + (software ? "wall" : "gl_timer") + "\", \"lighting\": \"" +
          (day_cycle ? "day_cycle" : "sky") + "\", \"context\": \"" + description + "\"}\n";
  markdown += "\n" + std::to_string(o.width) + " x " + std::to_string(o.height) + ", median of " +
              std::to_string(o.frames) + " frames each ended by glFinish, with and without the LH update; pipelined: "
              "the same frames with the update and no glFinish, the pass's wall clock over its frames; GL timer: the "
              "pipelined frames' median GL_TIME_ELAPSED. " + description + "; trusted clock: " +
              (software ? "wall (a CPU rasteriser)" : "the GL timer query (a GPU)") + ".\n";
  for (const auto& [path, text] : {std::pair{o.json, json}, std::pair{o.markdown, markdown}})
    if (!path.empty()) write_text(path, text);
  return 0;
}

int headless(const Options& o) {
  auto context = prt::create_egl_context();
  Scene scene(o);
  prt::Renderer& renderer = scene.renderer;
  const prt::OrbitView& view = scene.view;
  const std::vector<float> lighting = daylight(renderer.lighting_order(), o.sky, o.hour, o.analytic_sun);
  light_sky(renderer, lighting, o.sky, o.hour, o.analytic_sun);
  if (o.background) renderer.set_environment(sky_image(o.sky, o.hour).data(), 256, 128);
  const double exposure = o.exposure > 0.0 ? o.exposure : auto_exposure(lighting, renderer);
  if (!view.note.empty()) std::printf("prt-demo: %s: %s; framing the geometry\n", o.bundle.c_str(), view.note.c_str());
  renderer.set_camera(prt::orbit_camera(view, view.yaw, view.pitch));
  renderer.render(method_of(o.method, renderer));
  std::vector<float> rgba(std::size_t(o.width) * o.height * 4);
  renderer.read_pixels(rgba.data());
  write_png(o.out, rgba, o.width, o.height, exposure, o.aces);
  std::printf("prt-demo: wrote %s (%dx%d, %s, draw %.1f ms, exposure %.6g %s)\n", o.out.c_str(), o.width, o.height,
              o.method.c_str(), renderer.timings().draw_us / 1000.0, exposure, o.aces ? "ACES" : "Reinhard");
  return 0;
}

int window(const Options& o) {
  if (!glfwInit()) {
    std::fprintf(stderr, "prt-demo: no display available (GLFW could not initialise); "
                         "try --headless --out frame.png, or run under Xvfb\n");
    return 1;
  }
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 4);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 5);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  GLFWwindow* handle = glfwCreateWindow(o.width, o.height, "prt-demo", nullptr, nullptr);
  if (!handle) {
    glfwTerminate();
    std::fprintf(stderr, "prt-demo: cannot open an OpenGL 4.5 window; try --headless --out frame.png\n");
    return 1;
  }
  glfwMakeContextCurrent(handle);
  glfwSwapInterval(0);
  int status = 0;
  try {
    prt::load_gl_functions(reinterpret_cast<prt::GlProcAddress>(&glfwGetProcAddress), "GLFW");
    Scene scene(o);
    prt::Renderer& renderer = scene.renderer;
    const prt::OrbitView& view = scene.view;
    const int order = renderer.lighting_order();
    float yaw = view.yaw, pitch = view.pitch;
    double hour = o.hour;
    bool update = true, animate = false, analytic_sun = o.analytic_sun;
    DemoLighting lighting_source = DemoLighting::load(o.probes, order, o.sky);
    prt::RenderMethod method = method_of(o.method, renderer);
    double last_x = 0, last_y = 0, exposure = 1.0, background_hour = -1.0;
    int background_mode = -1;
    bool dragging = false;
    // the tone-mapped frame goes to the window through a texture (the renderer's output is linear)
    unsigned display_texture = 0, display_framebuffer = 0;
    glCreateTextures(GL_TEXTURE_2D, 1, &display_texture);
    glTextureStorage2D(display_texture, 1, GL_RGBA8, o.width, o.height);
    glCreateFramebuffers(1, &display_framebuffer);
    glNamedFramebufferTexture(display_framebuffer, GL_COLOR_ATTACHMENT0, display_texture, 0);
    std::vector<float> rgba(std::size_t(o.width) * o.height * 4);
    for (int frame = 0; !glfwWindowShouldClose(handle); ++frame) {
      if (o.frames_given && frame >= o.frames) {
        if (o.out_given) {
          write_png(o.out, rgba, o.width, o.height, exposure, o.aces);
          std::printf("prt-demo: wrote %s after %d frames in a window (%s)\n", o.out.c_str(), frame,
                      reinterpret_cast<const char*>(glGetString(GL_RENDERER)));
        }
        break;
      }
      glfwPollEvents();
      if (glfwGetKey(handle, GLFW_KEY_ESCAPE) == GLFW_PRESS) break;
      if (glfwGetKey(handle, GLFW_KEY_1) == GLFW_PRESS && (renderer.has_raw() || renderer.has_representation_sets()))
        method = renderer.has_raw() ? prt::RenderMethod::raw : prt::RenderMethod::per_mesh;
      if (glfwGetKey(handle, GLFW_KEY_2) == GLFW_PRESS && renderer.pca_components() > 0) method = prt::RenderMethod::pca;
      if (glfwGetKey(handle, GLFW_KEY_3) == GLFW_PRESS) method = prt::RenderMethod::unshadowed;
      static bool l_down = false;
      const bool l_now = glfwGetKey(handle, GLFW_KEY_L) == GLFW_PRESS;
      if (l_now && !l_down) update = !update;
      l_down = l_now;
      yaw += 0.02f * float((glfwGetKey(handle, GLFW_KEY_RIGHT) == GLFW_PRESS) - (glfwGetKey(handle, GLFW_KEY_LEFT) == GLFW_PRESS));
      pitch = std::clamp(pitch + 0.02f * float((glfwGetKey(handle, GLFW_KEY_UP) == GLFW_PRESS) -
                                               (glfwGetKey(handle, GLFW_KEY_DOWN) == GLFW_PRESS)), -0.2f, 1.4f);
      hour += 0.05 * double((glfwGetKey(handle, GLFW_KEY_RIGHT_BRACKET) == GLFW_PRESS) -
                            (glfwGetKey(handle, GLFW_KEY_LEFT_BRACKET) == GLFW_PRESS));
      static bool u_down = false, m_down = false;
      const bool u_now = glfwGetKey(handle, GLFW_KEY_U) == GLFW_PRESS, m_now = glfwGetKey(handle, GLFW_KEY_M) == GLFW_PRESS;
      if (u_now && !u_down) analytic_sun = !analytic_sun;
      if (m_now && !m_down) renderer.set_sun_shadow_map(renderer.sun_shadow_map_resolution() ? 0 : 2048);
      u_down = u_now;
      m_down = m_now;
      static bool i_down = false;
      const bool i_now = glfwGetKey(handle, GLFW_KEY_I) == GLFW_PRESS;
      if (i_now && !i_down) renderer.set_indirect(!renderer.indirect());
      i_down = i_now;
      static bool a_down = false, p_down = false;
      const bool a_now = glfwGetKey(handle, GLFW_KEY_A) == GLFW_PRESS, p_now = glfwGetKey(handle, GLFW_KEY_P) == GLFW_PRESS;
      if (a_now && !a_down) animate = !animate;
      if (p_now && !p_down && !lighting_source.probes.empty())
        lighting_source.mode = (lighting_source.mode + 1) % lighting_source.mode_count();
      a_down = a_now;
      p_down = p_now;
      if (animate) hour += 0.02;
      hour = std::fmod(std::fmod(hour, 24.0) + 24.0, 24.0);
      double x, y;
      glfwGetCursorPos(handle, &x, &y);
      const bool pressed = glfwGetMouseButton(handle, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS;
      if (pressed && dragging) {
        yaw += 0.005f * float(x - last_x);
        pitch = std::clamp(pitch + 0.005f * float(y - last_y), -0.2f, 1.4f);
      }
      dragging = pressed;
      last_x = x;
      last_y = y;
      renderer.set_camera(prt::orbit_camera(view, yaw, pitch));
      const auto start = std::chrono::steady_clock::now();
      std::vector<float> lighting;
      if (lighting_source.mode == 0) {
        lighting = daylight(order, o.sky, hour, analytic_sun);
        light_sky(renderer, lighting, o.sky, hour, analytic_sun, update);
      } else if (const prt::ExtractedLight* light = analytic_sun ? lighting_source.light() : nullptr) {
        // the probe's dominant light drawn as the analytic sun, the rest of it in the SH
        lighting = lighting_source.residual();
        renderer.set_lighting(lighting.data(), order, update);
        renderer.set_sun({float(light->direction[0]), float(light->direction[1]), float(light->direction[2])},
                         {float(light->irradiance[0]), float(light->irradiance[1]), float(light->irradiance[2])});
      } else {
        lighting = lighting_source.at(order, o.sky, hour);
        renderer.set_lighting(lighting.data(), order, update);
        renderer.clear_sun();  // all of the probe's light in its SH (the day cycle, or --sun sh)
      }
      // the environment behind the scene, renewed when the hour or the lighting changes
      if (o.background && (lighting_source.mode != background_mode || std::abs(hour - background_hour) > 0.01)) {
        const prt::LatLongImage* probe = lighting_source.image();
        if (lighting_source.mode == 0) renderer.set_environment(sky_image(o.sky, hour).data(), 256, 128);
        else if (probe) renderer.set_environment(probe->rgb.data(), probe->width, probe->height);
        else renderer.clear_environment();
        background_mode = lighting_source.mode;
        background_hour = hour;
      }
      exposure = o.exposure > 0.0 ? o.exposure : auto_exposure(lighting, renderer);
      renderer.render(method);
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
      renderer.read_pixels(rgba.data());
      if (glfwGetKey(handle, GLFW_KEY_S) == GLFW_PRESS) write_png("demo.png", rgba, o.width, o.height, exposure, o.aces);
      // read_pixels gives rows top first; the texture's first row is GL's bottom one: flip
      const std::vector<unsigned char> shown = tone_mapped(rgba, o.width, o.height, exposure, o.aces, 4);
      const std::size_t row = std::size_t(o.width) * 4;
      std::vector<unsigned char> flipped(shown.size());
      for (int y = 0; y < o.height; ++y)
        std::memcpy(&flipped[std::size_t(y) * row], &shown[std::size_t(o.height - 1 - y) * row], row);
      glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
      glTextureSubImage2D(display_texture, 0, 0, 0, o.width, o.height, GL_RGBA, GL_UNSIGNED_BYTE, flipped.data());
      glBindFramebuffer(GL_READ_FRAMEBUFFER, display_framebuffer);
      glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
      glDisable(GL_FRAMEBUFFER_SRGB);  // already sRGB-encoded by tone_mapped
      glBlitFramebuffer(0, 0, o.width, o.height, 0, 0, o.width, o.height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
      glfwSwapBuffers(handle);
      char title[200];
      std::snprintf(title, sizeof(title), "prt-demo — %s, %s, %.1f ms/frame%s", method == prt::RenderMethod::raw ? "raw"
                    : method == prt::RenderMethod::pca ? "PCA" : method == prt::RenderMethod::per_mesh ? "per mesh"
                    : "unshadowed", lighting_source.label(hour).c_str(), ms,
                    update ? "" : " (LH update off)");
      glfwSetWindowTitle(handle, title);
    }
    glDeleteFramebuffers(1, &display_framebuffer);
    glDeleteTextures(1, &display_texture);
  } catch (const std::exception& error) {
    std::fprintf(stderr, "prt-demo: %s\n", error.what());
    status = 1;
  }
  glfwDestroyWindow(handle);
  glfwTerminate();
  return status;
}

}  // namespace

int main(int argc, char** argv) {
  const Options options = parse(argc, argv);
  try {
    if (options.bench) return bench(options);
    if (options.headless) return headless(options);
    return window(options);
  } catch (const std::exception& error) {
    std::fprintf(stderr, "prt-demo: %s\n", error.what());
    return 1;
  }
}
