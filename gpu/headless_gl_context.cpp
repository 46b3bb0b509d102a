// epoxy must come before any other GL header.
#include <epoxy/egl.h>
#include <epoxy/gl.h>

#include <cstdio>

#include "gpu/headless_gl_context.hpp"

namespace terrascope::gpu {
namespace {

std::string egl_error_string(EGLint e) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "0x%04x", static_cast<unsigned>(e));
  return buf;
}

}  // namespace

struct HeadlessGlContext::Impl {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;

  ~Impl() {
    if (display == EGL_NO_DISPLAY) return;
    if (context != EGL_NO_CONTEXT) {
      if (eglGetCurrentContext() == context) eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      eglDestroyContext(display, context);
    }
    eglTerminate(display);
  }
};

HeadlessGlContext::HeadlessGlContext(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
HeadlessGlContext::~HeadlessGlContext() = default;

std::unique_ptr<HeadlessGlContext> HeadlessGlContext::create(int major, int minor) {
  auto impl = std::make_unique<Impl>();
  const char* client_exts = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (client_exts == nullptr || !epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_MESA_platform_surfaceless")) {
    throw GpuError("EGL: the surfaceless platform (EGL_MESA_platform_surfaceless) is not available");
  }
  impl->display = eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  if (impl->display == EGL_NO_DISPLAY) throw GpuError("EGL: no surfaceless display");
  EGLint egl_major = 0;
  EGLint egl_minor = 0;
  if (!eglInitialize(impl->display, &egl_major, &egl_minor)) {
    const EGLint err = eglGetError();
    impl->display = EGL_NO_DISPLAY;
    throw GpuError("EGL: eglInitialize failed (" + egl_error_string(err) + ")");
  }
  if (!eglBindAPI(EGL_OPENGL_API)) throw GpuError("EGL: desktop OpenGL API not available");

  const EGLint config_attribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_NONE};
  EGLConfig config = nullptr;
  EGLint num_configs = 0;
  // Surfaceless contexts do not need a config; fall back to EGL_NO_CONFIG_KHR if none matches.
  if (!eglChooseConfig(impl->display, config_attribs, &config, 1, &num_configs) || num_configs == 0) {
    config = EGL_NO_CONFIG_KHR;
  }
  const EGLint context_attribs[] = {EGL_CONTEXT_MAJOR_VERSION, major, EGL_CONTEXT_MINOR_VERSION, minor,
                                    EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
  impl->context = eglCreateContext(impl->display, config, EGL_NO_CONTEXT, context_attribs);
  if (impl->context == EGL_NO_CONTEXT) {
    throw GpuError("EGL: cannot create an OpenGL " + std::to_string(major) + "." + std::to_string(minor) +
                   " core context (" + egl_error_string(eglGetError()) + ")");
  }
  return std::unique_ptr<HeadlessGlContext>(new HeadlessGlContext(std::move(impl)));
}

void HeadlessGlContext::make_current() {
  if (!eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, impl_->context)) {
    throw GpuError("EGL: eglMakeCurrent failed (" + egl_error_string(eglGetError()) + ")");
  }
}

void HeadlessGlContext::release_current() {
  eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
}

bool HeadlessGlContext::is_current() const { return eglGetCurrentContext() == impl_->context; }

GlInfo HeadlessGlContext::info() {
  make_current();
  GlInfo info;
  auto str = [](GLenum name) {
    const auto* s = glGetString(name);
    return s ? std::string(reinterpret_cast<const char*>(s)) : std::string();
  };
  info.vendor = str(GL_VENDOR);
  info.renderer = str(GL_RENDERER);
  info.version = str(GL_VERSION);
  glGetIntegerv(GL_MAJOR_VERSION, &info.major);
  glGetIntegerv(GL_MINOR_VERSION, &info.minor);
  if (info.major > 4 || (info.major == 4 && info.minor >= 3)) {
    glGetIntegerv(GL_MAX_COMPUTE_WORK_GROUP_INVOCATIONS, &info.max_compute_work_group_invocations);
  }
  return info;
}

}  // namespace terrascope::gpu
