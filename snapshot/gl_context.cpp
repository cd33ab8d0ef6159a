#include "snapshot/gl_context.h"

#define GL_GLEXT_PROTOTYPES
#include <GL/gl.h>
#include <GL/glext.h>
#include <GL/osmesa.h>

#include <malloc.h>

#include <mutex>
#include <vector>

namespace sel {

struct GlContext::Impl {
  OSMesaContext ctx = nullptr;
  // OSMesa needs a colour buffer to make a context current; rendering goes to FBOs, so 1x1.
  std::vector<unsigned char> buffer = std::vector<unsigned char>(4);
};

namespace {

// llvmpipe allocates and frees its binned scenes and vertex buffers (tens of MB) on every
// frame. glibc's default returns the heap's free top to the system above 128 KiB, so each
// frame faulted those pages in again: a 750k-triangle G-buffer pass took 170 ms instead of 60,
// and varied 2x from frame to frame. Keeping up to 1 GiB free in the heap, and serving blocks
// up to 32 MiB from it instead of mmap, keeps the pages (the price: peak memory stays
// resident, which an offline renderer keeps anyway). Process-wide, set once.
void keep_freed_memory() {
  static std::once_flag once;
  std::call_once(once, [] {
    mallopt(M_TRIM_THRESHOLD, 1 << 30);
    mallopt(M_MMAP_THRESHOLD, 32 << 20);
  });
}

}  // namespace

GlContext::GlContext() : impl_(std::make_unique<Impl>()) {
  keep_freed_memory();
  const int attribs[] = {OSMESA_FORMAT,
                         OSMESA_RGBA,
                         OSMESA_DEPTH_BITS,
                         24,
                         OSMESA_STENCIL_BITS,
                         8,
                         OSMESA_PROFILE,
                         OSMESA_CORE_PROFILE,
                         OSMESA_CONTEXT_MAJOR_VERSION,
                         4,
                         OSMESA_CONTEXT_MINOR_VERSION,
                         5,
                         0};
  impl_->ctx = OSMesaCreateContextAttribs(attribs, nullptr);
  if (!impl_->ctx)
    throw GlError(
        "OSMesa could not create an OpenGL 4.5 core context (the snapshot needs Mesa's llvmpipe "
        "with GL 4.5: check that libosmesa6 is installed and LIBGL_ALWAYS_SOFTWARE is not "
        "forcing another driver)");
  make_current();
}

GlContext::~GlContext() {
  if (impl_ && impl_->ctx) OSMesaDestroyContext(impl_->ctx);
}

void GlContext::make_current() {
  if (!OSMesaMakeCurrent(impl_->ctx, impl_->buffer.data(), GL_UNSIGNED_BYTE, 1, 1))
    throw GlError("OSMesaMakeCurrent failed");
}

std::string GlContext::renderer() const {
  const auto* s = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  return s ? s : "(unknown)";
}

void check_gl(const char* what) {
  const GLenum e = glGetError();
  if (e != GL_NO_ERROR) {
    char code[16];
    std::snprintf(code, sizeof code, "0x%04x", e);
    throw GlError(std::string("OpenGL error ") + code + " while " + what);
  }
}

}  // namespace sel
