#pragma once
// A window-less OpenGL 3.3 core context (EGL, Mesa surfaceless platform) for offscreen rendering in tests,
// benchmarks and batch jobs. Needs no display.
#include <memory>

#include "core/status.h"

namespace twinlabel::ui {

class OffscreenGlContext {
 public:
  // Creates the context and makes it current on the calling thread.
  static StatusOr<std::unique_ptr<OffscreenGlContext>> Create();
  ~OffscreenGlContext();
  OffscreenGlContext(const OffscreenGlContext&) = delete;
  OffscreenGlContext& operator=(const OffscreenGlContext&) = delete;
  void MakeCurrent();

 private:
  OffscreenGlContext() = default;
  void* display_ = nullptr;
  void* context_ = nullptr;
};

}  // namespace twinlabel::ui
