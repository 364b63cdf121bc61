// The headless GL context (gl_context.hpp): EGL surfaceless, else OSMesa, both through dlopen.
#include "gl_context.hpp"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/osmesa.h>
#include <dlfcn.h>

#include <cstdlib>
#include <cstring>

#include "psmc/errors.hpp"

namespace psmc::render::detail {

namespace {

std::string env_or(const char* name, const char* fallback) {
  const char* v = std::getenv(name);
  return v && *v ? v : fallback;
}

template <class F>
F symbol(void* lib, const char* name) {
  return reinterpret_cast<F>(dlsym(lib, name));
}

std::string hex(unsigned v) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%x", v);
  return b;
}

}  // namespace

GlContext::GlContext(int width, int height) {
  const std::string pick = env_or("PSMC_GL", "");
  if (!pick.empty() && pick != "egl" && pick != "osmesa")
    throw InputError("", "PSMC_GL", "expected egl or osmesa (or unset: EGL, then OSMesa), got '" + pick + "'");
  std::string why_egl = "not tried (PSMC_GL=osmesa)", why_osmesa = "not tried (PSMC_GL=egl)";
  if (pick != "osmesa" && try_egl(why_egl)) return;
  if (pick != "egl" && try_osmesa(width, height, why_osmesa)) return;
  throw Error("no OpenGL for offscreen rendering (no display is needed, but one of these is): EGL: " + why_egl +
              "; OSMesa: " + why_osmesa +
              ". Debian: apt-get install libegl1 libgl1-mesa-dri (EGL, Mesa's llvmpipe) or libosmesa6");
}

bool GlContext::try_egl(std::string& why) {
  const std::string name = env_or("PSMC_EGL_LIBRARY", "libEGL.so.1");
  void* lib = dlopen(name.c_str(), RTLD_NOW | RTLD_GLOBAL);
  if (!lib) {
    why = "cannot load " + name + " (" + dlerror() + ")";
    return false;
  }
  auto get_proc = symbol<PFNEGLGETPROCADDRESSPROC>(lib, "eglGetProcAddress");
  auto initialize = symbol<PFNEGLINITIALIZEPROC>(lib, "eglInitialize");
  auto choose = symbol<PFNEGLCHOOSECONFIGPROC>(lib, "eglChooseConfig");
  auto bind = symbol<PFNEGLBINDAPIPROC>(lib, "eglBindAPI");
  auto create = symbol<PFNEGLCREATECONTEXTPROC>(lib, "eglCreateContext");
  auto make_current = symbol<PFNEGLMAKECURRENTPROC>(lib, "eglMakeCurrent");
  auto terminate = symbol<PFNEGLTERMINATEPROC>(lib, "eglTerminate");
  auto get_error = symbol<PFNEGLGETERRORPROC>(lib, "eglGetError");
  auto platform_display = get_proc ? reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(get_proc("eglGetPlatformDisplayEXT")) : nullptr;
  if (!initialize || !choose || !bind || !create || !make_current || !terminate || !get_error || !platform_display) {
    why = name + " lacks the EGL 1.4 functions or EGL_EXT_platform_base";
    dlclose(lib);
    return false;
  }
  EGLDisplay dpy = platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  EGLint major = 0, minor = 0;
  if (dpy == EGL_NO_DISPLAY || !initialize(dpy, &major, &minor)) {
    why = "no surfaceless display (EGL_PLATFORM_SURFACELESS_MESA; error " + hex(static_cast<unsigned>(get_error())) + ")";
    dlclose(lib);
    return false;
  }
  const EGLint attributes[] = {EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8, EGL_ALPHA_SIZE, 8, EGL_DEPTH_SIZE, 24,
                               EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_NONE};
  EGLConfig config = nullptr;
  EGLint n = 0;
  EGLContext ctx = EGL_NO_CONTEXT;
  if (choose(dpy, attributes, &config, 1, &n) && n > 0 && bind(EGL_OPENGL_API))
    ctx = create(dpy, config, EGL_NO_CONTEXT, nullptr);
  if (ctx == EGL_NO_CONTEXT || !make_current(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx)) {
    why = "no OpenGL context without a surface (error " + hex(static_cast<unsigned>(get_error())) + ")";
    terminate(dpy);
    dlclose(lib);
    return false;
  }
  lib_ = lib;
  display_ = dpy;
  context_ = ctx;
  backend_ = "EGL (surfaceless)";
  return true;
}

bool GlContext::try_osmesa(int width, int height, std::string& why) {
  const std::string name = env_or("PSMC_OSMESA_LIBRARY", "libOSMesa.so.8");
  void* lib = dlopen(name.c_str(), RTLD_NOW | RTLD_GLOBAL);
  if (!lib) {
    why = "cannot load " + name + " (" + dlerror() + ")";
    return false;
  }
  using Create = OSMesaContext (*)(GLenum, GLint, GLint, GLint, OSMesaContext);
  using MakeCurrent = GLboolean (*)(OSMesaContext, void*, GLenum, GLsizei, GLsizei);
  auto create = symbol<Create>(lib, "OSMesaCreateContextExt");
  auto make_current = symbol<MakeCurrent>(lib, "OSMesaMakeCurrent");
  auto destroy = symbol<void (*)(OSMesaContext)>(lib, "OSMesaDestroyContext");
  if (!create || !make_current || !destroy) {
    why = name + " lacks OSMesaCreateContextExt";
    dlclose(lib);
    return false;
  }
  OSMesaContext ctx = create(OSMESA_RGBA, 24, 8, 0, nullptr);
  buffer_ = static_cast<unsigned char*>(std::calloc(static_cast<std::size_t>(width) * height * 4, 1));
  if (!ctx || !buffer_ || !make_current(ctx, buffer_, GL_UNSIGNED_BYTE, width, height)) {
    why = "no OSMesa context";
    if (ctx) destroy(ctx);
    std::free(buffer_);
    buffer_ = nullptr;
    dlclose(lib);
    return false;
  }
  lib_ = lib;
  context_ = ctx;
  backend_ = "OSMesa";
  return true;
}

GlContext::~GlContext() {
  if (!lib_) return;
  if (display_) {
    auto make_current = symbol<PFNEGLMAKECURRENTPROC>(lib_, "eglMakeCurrent");
    auto destroy = symbol<PFNEGLDESTROYCONTEXTPROC>(lib_, "eglDestroyContext");
    auto terminate = symbol<PFNEGLTERMINATEPROC>(lib_, "eglTerminate");
    make_current(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    destroy(display_, context_);
    terminate(display_);
  } else {
    symbol<void (*)(OSMesaContext)>(lib_, "OSMesaDestroyContext")(static_cast<OSMesaContext>(context_));
    std::free(buffer_);
  }
  // the library stays loaded: Mesa's drivers do not support being unloaded and reloaded
}

}  // namespace psmc::render::detail
