// Plain CPU image buffers, row-major, row 0 at the top of the picture.
// No I/O here (see image_io.h) so that modules and tests can use images without OpenImageIO.
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "core/math.h"

namespace sel {

template <class T>
struct Image2D {
  int width = 0;
  int height = 0;
  std::vector<T> pixels;

  Image2D() = default;
  Image2D(int w, int h, const T& fill = T{}) { resize(w, h, fill); }

  void resize(int w, int h, const T& fill = T{}) {
    if (w < 0 || h < 0) throw std::invalid_argument("image size must not be negative");
    width = w;
    height = h;
    pixels.assign(static_cast<size_t>(w) * static_cast<size_t>(h), fill);
  }
  size_t size() const { return pixels.size(); }
  bool empty() const { return pixels.empty(); }
  T& at(int x, int y) { return pixels[static_cast<size_t>(y) * width + x]; }
  const T& at(int x, int y) const { return pixels[static_cast<size_t>(y) * width + x]; }
};

using ImageRGB = Image2D<vec3>;     // linear radiance
using ImageF = Image2D<float>;      // one channel (maps, depth)
using ImageU8 = Image2D<uint8_t>;   // per-pixel sample counts

}  // namespace sel
