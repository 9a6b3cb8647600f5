// OpenGL contexts, kept apart from rendering: the renderer only needs one to be current.
//
// Backends: EGL on a device (EGL_EXT_platform_device, chosen by default when a hardware
// device is enumerated) or surfaceless (Mesa's EGL_MESA_platform_surfaceless, the default
// otherwise), OSMesa (the fallback where EGL is missing), and the GLFW window (demo). GL entry
// points come from a glad loader (runtime/CMakeLists.txt) filled with the current
// backend's GetProcAddress; making a context of another backend current reloads it.
// Use one headless backend per process: with Mesa, destroying an EGL context while an
// OSMesa one lives leaves the OSMesa context unusable (measured; both share Mesa's
// dispatch on the thread).
#pragma once

#include <memory>
#include <string>

namespace prt {

class GlContext {
 public:
  virtual ~GlContext() = default;
  virtual void make_current() = 0;
  virtual std::string description() const = 0;  // "EGL surfaceless: llvmpipe ... | 4.5 (Core Profile) Mesa ..."
};

// EGL's platforms: the device platform (EGL_EXT_platform_device: a GPU, or Mesa's software
// device), Mesa's surfaceless platform, or automatic: a hardware device when one is
// enumerated (an NVIDIA driver offers no surfaceless platform), else surfaceless.
enum class EglPlatform { automatic, device, surfaceless };

// OpenGL 4.5 core without a window. Throws std::runtime_error with the reason.
std::unique_ptr<GlContext> create_egl_context(EglPlatform platform = EglPlatform::automatic);
std::unique_ptr<GlContext> create_osmesa_context();

// For contexts made elsewhere (the demo's GLFW window): load the GL entry points with
// `get_proc_address` for the context now current. Throws unless it is 4.5 core or newer.
using GlProcAddress = void (*(*)(const char*))();
void load_gl_functions(GlProcAddress get_proc_address, const char* backend);

}  // namespace prt
