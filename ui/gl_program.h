#pragma once
// Small RAII helpers for GL shader programs, textures and framebuffers. Need a current GL 3.3 context.
#include <string>

#include "ui/gl.h"

namespace twinlabel::ui {

// Compiles and links a vertex + fragment shader; throws with the GL info log on failure (shaders are ours).
GLuint CompileProgram(const char* vertex_source, const char* fragment_source);

// An RGBA8 colour texture (+ optional depth renderbuffer) framebuffer of a fixed size.
class Framebuffer {
 public:
  Framebuffer() = default;
  ~Framebuffer();
  Framebuffer(const Framebuffer&) = delete;
  Framebuffer& operator=(const Framebuffer&) = delete;
  // (Re)allocates when the size changes. Nearest filtering, so 100 % zoom is pixel-exact.
  void Resize(int width, int height, bool with_depth);
  void Bind() const;
  GLuint texture() const { return texture_; }
  int width() const { return width_; }
  int height() const { return height_; }

 private:
  void Release();
  GLuint fbo_ = 0, texture_ = 0, depth_ = 0;
  int width_ = 0, height_ = 0;
  bool with_depth_ = false;
};

// Uploads an 8-bit BGR or BGRA image (rows top to bottom) into a texture, (re)allocating it when needed.
void UploadBgrTexture(GLuint& texture, int& tex_width, int& tex_height, const unsigned char* data, int width,
                      int height, int channels, size_t row_stride_bytes);

}  // namespace twinlabel::ui
