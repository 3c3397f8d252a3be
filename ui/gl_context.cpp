#include "ui/gl_context.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <string>

namespace twinlabel::ui {

StatusOr<std::unique_ptr<OffscreenGlContext>> OffscreenGlContext::Create() {
  auto get_platform_display =
      reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
  EGLDisplay display = EGL_NO_DISPLAY;
  if (get_platform_display)
    display = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  if (display == EGL_NO_DISPLAY) display = eglGetDisplay(EGL_DEFAULT_DISPLAY);
  EGLint major = 0, minor = 0;
  if (display == EGL_NO_DISPLAY || !eglInitialize(display, &major, &minor))
    return Status::Error("no EGL display for offscreen OpenGL (install Mesa's EGL)");
  if (!eglBindAPI(EGL_OPENGL_API)) return Status::Error("EGL cannot bind the desktop OpenGL API");
  const EGLint config_attribs[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
  EGLConfig config = nullptr;
  EGLint num_configs = 0;
  eglChooseConfig(display, config_attribs, &config, 1, &num_configs);
  const EGLint context_attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 3,
                                    EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
  EGLContext context = eglCreateContext(display, num_configs > 0 ? config : nullptr, EGL_NO_CONTEXT, context_attribs);
  if (context == EGL_NO_CONTEXT)
    return Status::Error("cannot create an OpenGL 3.3 core context (EGL error " + std::to_string(eglGetError()) + ")");
  std::unique_ptr<OffscreenGlContext> out(new OffscreenGlContext());
  out->display_ = display;
  out->context_ = context;
  out->MakeCurrent();
  return out;
}

OffscreenGlContext::~OffscreenGlContext() {
  if (!context_) return;
  eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  eglDestroyContext(display_, context_);
}

void OffscreenGlContext::MakeCurrent() {
  if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_))
    throw std::runtime_error("eglMakeCurrent failed");
}

}  // namespace twinlabel::ui
