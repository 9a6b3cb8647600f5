#include "prt/gl_context.h"

#include <glad/gl.h>
// After glad: EGL and OSMesa headers must not pull in another GL header first.
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/osmesa.h>

#include <cstring>
#include <stdexcept>
#include <vector>

namespace prt {
namespace {

const char* g_loaded_backend = nullptr;  // the backend whose entry points glad holds

std::string gl_description(const char* backend) {
  return std::string(backend) + ": " + reinterpret_cast<const char*>(glGetString(GL_RENDERER)) + " | " +
         reinterpret_cast<const char*>(glGetString(GL_VERSION));
}

class EglContext final : public GlContext {
 public:
  EglContext() {
    const char* extensions = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (!extensions || !std::strstr(extensions, "EGL_MESA_platform_surfaceless"))
      throw std::runtime_error("EGL: the surfaceless platform (EGL_MESA_platform_surfaceless) is not available");
    auto get_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (!get_display) throw std::runtime_error("EGL: eglGetPlatformDisplayEXT is missing");
    display_ = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    EGLint major = 0, minor = 0;
    if (display_ == EGL_NO_DISPLAY || !eglInitialize(display_, &major, &minor))
      throw std::runtime_error("EGL: cannot initialise the surfaceless display");
    if (!eglBindAPI(EGL_OPENGL_API)) throw std::runtime_error("EGL: desktop OpenGL is not supported");
    const EGLint attributes[] = {EGL_CONTEXT_MAJOR_VERSION, 4, EGL_CONTEXT_MINOR_VERSION, 5,
                                 EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    context_ = eglCreateContext(display_, EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, attributes);
    if (context_ == EGL_NO_CONTEXT) {
      throw std::runtime_error("EGL: cannot create an OpenGL 4.5 core context");
    }
    make_current();
  }

  // The surfaceless display is one per process and shared by every context on it, so it
  // is never terminated here (eglTerminate would end the other contexts too).
  ~EglContext() override {
    if (eglGetCurrentContext() == context_) eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(display_, context_);
  }

  void make_current() override {
    if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_))
      throw std::runtime_error("EGL: cannot make the context current");
    load_gl_functions(reinterpret_cast<GlProcAddress>(&eglGetProcAddress), "EGL surfaceless");
  }

  std::string description() const override { return gl_description("EGL surfaceless"); }

 private:
  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext context_ = EGL_NO_CONTEXT;
};

class OsMesaContext final : public GlContext {
 public:
  OsMesaContext() {
    const int attributes[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 24, OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                              OSMESA_CONTEXT_MAJOR_VERSION, 4, OSMESA_CONTEXT_MINOR_VERSION, 5, 0};
    context_ = OSMesaCreateContextAttribs(attributes, nullptr);
    if (!context_) throw std::runtime_error("OSMesa: cannot create an OpenGL 4.5 core context");
    make_current();
  }

  ~OsMesaContext() override { OSMesaDestroyContext(context_); }

  void make_current() override {
    // The renderer draws into its own framebuffer object; OSMesa still wants a buffer.
    if (!OSMesaMakeCurrent(context_, buffer_, GL_UNSIGNED_BYTE, 1, 1))
      throw std::runtime_error("OSMesa: cannot make the context current");
    load_gl_functions(reinterpret_cast<GlProcAddress>(&OSMesaGetProcAddress), kName);
  }

  std::string description() const override { return gl_description(kName); }

 private:
  static constexpr const char* kName = "OSMesa";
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

std::unique_ptr<GlContext> create_egl_context() { return std::make_unique<EglContext>(); }
std::unique_ptr<GlContext> create_osmesa_context() { return std::make_unique<OsMesaContext>(); }

}  // namespace prt
