#pragma once
// A headless OpenGL context for MuJoCo's offscreen renderer (docs/render.md): EGL on Mesa's
// surfaceless platform first, OSMesa as the fallback. Both libraries are loaded at run time
// (dlopen), so nothing links GL and a machine without them gets a psmc::Error naming what is
// missing. Internal to the render target.
#include <string>

namespace psmc::render::detail {

class GlContext {
 public:
  /// Makes a context current on this thread. PSMC_GL=egl|osmesa picks one backend (default:
  /// EGL, then OSMesa); PSMC_EGL_LIBRARY / PSMC_OSMESA_LIBRARY replace the library names
  /// (libEGL.so.1, libOSMesa.so.8). OSMesa draws into its own width × height buffer.
  GlContext(int width, int height);
  ~GlContext();
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;
  /// "EGL (surfaceless)" or "OSMesa".
  const std::string& backend() const { return backend_; }

 private:
  bool try_egl(std::string& why);
  bool try_osmesa(int width, int height, std::string& why);
  std::string backend_;
  void* lib_ = nullptr;      // dlopen handle
  void* display_ = nullptr;  // EGLDisplay
  void* context_ = nullptr;  // EGLContext or OSMesaContext
  unsigned char* buffer_ = nullptr;  // OSMesa's colour buffer
};

}  // namespace psmc::render::detail
