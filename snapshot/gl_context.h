// An OSMesa (llvmpipe) OpenGL 4.5 core context, the only place snapshot/ touches OSMesa.
// One context per thread that renders; create it once and keep it (the first frame compiles
// llvmpipe's shaders, which costs far more than a frame).
#pragma once

#include <memory>
#include <stdexcept>
#include <string>

namespace sel {

class GlError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class GlContext {
 public:
  // Throws GlError naming what is missing when OSMesa cannot give a 4.5 core context.
  GlContext();
  ~GlContext();
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;

  void make_current();
  std::string renderer() const;  // GL_RENDERER, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Throws GlError with `what` and the GL error code if the GL error flag is set.
void check_gl(const char* what);

}  // namespace sel
