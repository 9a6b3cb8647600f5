#include "prt/gl_context.h"

#include <glad/gl.h>
// After glad: EGL and OSMesa headers must not pull in another GL header first.
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/osmesa.h>
#include <dlfcn.h>

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <type_traits>
#include <vector>

namespace prt {
namespace {

const char* g_loaded_backend = nullptr;  // the backend whose entry points glad holds

std::string gl_description(const char* backend) {
  return std::string(backend) + ": " + reinterpret_cast<const char*>(glGetString(GL_RENDERER)) + " | " +
         reinterpret_cast<const char*>(glGetString(GL_VERSION));
}

bool has_extension(const char* list, const char* name) {
  if (!list) return false;
  const std::size_t length = std::strlen(name);
  for (const char* at = std::strstr(list, name); at; at = std::strstr(at + 1, name))
    if ((at == list || at[-1] == ' ') && (at[length] == ' ' || at[length] == '\0')) return true;
  return false;
}

// The EGL devices (EGL_EXT_device_enumeration), hardware ones first: a device that
// announces EGL_MESA_device_software is Mesa's CPU rasteriser.
struct EglDevice {
  EGLDeviceEXT device;
  bool software;
};

std::vector<EglDevice> egl_devices() {
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (!has_extension(client, "EGL_EXT_platform_device") ||
      !(has_extension(client, "EGL_EXT_device_enumeration") || has_extension(client, "EGL_EXT_device_base")))
    return {};
  auto query_devices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
  auto query_string = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(eglGetProcAddress("eglQueryDeviceStringEXT"));
  if (!query_devices || !query_string) return {};
  EGLDeviceEXT found[16];
  EGLint count = 0;
  if (!query_devices(16, found, &count)) return {};
  std::vector<EglDevice> devices;
  for (EGLint i = 0; i < count; ++i)
    devices.push_back({found[i], has_extension(query_string(found[i], EGL_EXTENSIONS), "EGL_MESA_device_software")});
  std::stable_partition(devices.begin(), devices.end(), [](const EglDevice& d) { return !d.software; });
  return devices;
}

class EglContext final : public GlContext {
 public:
  explicit EglContext(EglPlatform platform) {
    auto get_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (!get_display) throw std::runtime_error("EGL: eglGetPlatformDisplayEXT is missing");
    const std::vector<EglDevice> devices = platform == EglPlatform::surfaceless ? std::vector<EglDevice>{} : egl_devices();
    // automatic: a hardware device when there is one, else the surfaceless platform
    const bool use_device = platform == EglPlatform::device ? !devices.empty()
                            : platform == EglPlatform::automatic && !devices.empty() && !devices.front().software;
    if (platform == EglPlatform::device && devices.empty())
      throw std::runtime_error("EGL: no device platform (EGL_EXT_platform_device with EGL_EXT_device_enumeration)");
    if (use_device) {
      software_ = devices.front().software;
      name_ = software_ ? "EGL device (software)" : "EGL device";
      display_ = get_display(EGL_PLATFORM_DEVICE_EXT, devices.front().device, nullptr);
    } else {
      if (!has_extension(eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS), "EGL_MESA_platform_surfaceless"))
        throw std::runtime_error("EGL: the surfaceless platform (EGL_MESA_platform_surfaceless) is not available");
      name_ = "EGL surfaceless";
      display_ = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    }
    EGLint major = 0, minor = 0;
    if (display_ == EGL_NO_DISPLAY || !eglInitialize(display_, &major, &minor))
      throw std::runtime_error(std::string("EGL: cannot initialise the display (") + name_ + ")");
    if (!eglBindAPI(EGL_OPENGL_API)) throw std::runtime_error("EGL: desktop OpenGL is not supported");
    const EGLint attributes[] = {EGL_CONTEXT_MAJOR_VERSION, 4, EGL_CONTEXT_MINOR_VERSION, 5,
                                 EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    context_ = eglCreateContext(display_, EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, attributes);
    if (context_ == EGL_NO_CONTEXT) {
      throw std::runtime_error("EGL: cannot create an OpenGL 4.5 core context");
    }
    make_current();
  }

  // A platform display is one per process (per device) and shared by every context on it,
  // so it is never terminated here (eglTerminate would end the other contexts too).
  ~EglContext() override {
    if (eglGetCurrentContext() == context_) eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(display_, context_);
  }

  void make_current() override {
    if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_))
      throw std::runtime_error("EGL: cannot make the context current");
    load_gl_functions(reinterpret_cast<GlProcAddress>(&eglGetProcAddress), name_);
  }

  std::string description() const override { return gl_description(name_); }

 private:
  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext context_ = EGL_NO_CONTEXT;
  const char* name_ = "EGL surfaceless";  // also the glad loader's backend key (a literal: compared by address)
  bool software_ = false;
};

// OSMesa's entry points, loaded when an OSMesa context is first asked for rather than
// linked: linking it would make every program of the runtime need Mesa's CPU rasteriser and
// LLVM (about 120 MB) installed, a GPU machine's included, for a fallback it never uses.
struct OsMesaLibrary {
  decltype(&OSMesaCreateContextAttribs) create_context_attribs;
  decltype(&OSMesaDestroyContext) destroy_context;
  decltype(&OSMesaMakeCurrent) make_current;
  decltype(&OSMesaGetProcAddress) get_proc_address;

  static const OsMesaLibrary& get() {
    static const OsMesaLibrary library = load();
    return library;
  }

 private:
  static OsMesaLibrary load() {
    void* handle = nullptr;
    for (const char* name : {"libOSMesa.so.8", "libOSMesa.so"})
      if ((handle = dlopen(name, RTLD_NOW | RTLD_LOCAL))) break;
    if (!handle)
      throw std::runtime_error(std::string("OSMesa: libOSMesa.so.8 cannot be loaded (Debian: apt-get install "
                                           "libosmesa6): ") + dlerror());
    OsMesaLibrary library{};  // the handle stays open for the process's life, as a linked library would
    const auto find = [handle](auto& entry, const char* symbol) {
      entry = reinterpret_cast<std::remove_reference_t<decltype(entry)>>(dlsym(handle, symbol));
      if (!entry) throw std::runtime_error(std::string("OSMesa: libOSMesa has no ") + symbol);
    };
    find(library.create_context_attribs, "OSMesaCreateContextAttribs");
    find(library.destroy_context, "OSMesaDestroyContext");
    find(library.make_current, "OSMesaMakeCurrent");
    find(library.get_proc_address, "OSMesaGetProcAddress");
    return library;
  }
};

class OsMesaContext final : public GlContext {
 public:
  OsMesaContext() : library_(OsMesaLibrary::get()) {
    const int attributes[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 24, OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                              OSMESA_CONTEXT_MAJOR_VERSION, 4, OSMESA_CONTEXT_MINOR_VERSION, 5, 0};
    context_ = library_.create_context_attribs(attributes, nullptr);
    if (!context_) throw std::runtime_error("OSMesa: cannot create an OpenGL 4.5 core context");
    make_current();
  }

  ~OsMesaContext() override { library_.destroy_context(context_); }

  void make_current() override {
    // The renderer draws into its own framebuffer object; OSMesa still wants a buffer.
    if (!library_.make_current(context_, buffer_, GL_UNSIGNED_BYTE, 1, 1))
      throw std::runtime_error("OSMesa: cannot make the context current");
    load_gl_functions(reinterpret_cast<GlProcAddress>(library_.get_proc_address), kName);
  }

  std::string description() const override { return gl_description(kName); }

 private:
  static constexpr const char* kName = "OSMesa";
  const OsMesaLibrary& library_;
  OSMesaContext context_ = nullptr;
  unsigned char buffer_[4] = {0, 0, 0, 0};
};

}  // namespace

void load_gl_functions(GlProcAddress get_proc_address, const char* backend) {
  if (g_loaded_backend == backend) return;  // same backend: the same entry points
  const int version = gladLoadGL(reinterpret_cast<GLADloadfunc>(get_proc_address));
  if (version == 0) throw std::runtime_error(std::string(backend) + ": cannot load OpenGL functions");
  if (GLAD_VERSION_MAJOR(version) * 10 + GLAD_VERSION_MINOR(version) < 45)
    throw std::runtime_error(std::string(backend) + ": OpenGL 4.5 core is needed, the context has " +
                             std::to_string(GLAD_VERSION_MAJOR(version)) + "." + std::to_string(GLAD_VERSION_MINOR(version)));
  g_loaded_backend = backend;
}

std::unique_ptr<GlContext> create_egl_context(EglPlatform platform) { return std::make_unique<EglContext>(platform); }
std::unique_ptr<GlContext> create_osmesa_context() { return std::make_unique<OsMesaContext>(); }

}  // namespace prt
