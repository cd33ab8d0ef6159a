#include "core/image_filter.h"

#include <algorithm>
#include <cmath>

namespace sel {

ImageRGB area_resample(const ImageRGB& in, int w, int h) {
  ImageRGB out(w, h);
  const double sx = double(in.width) / w, sy = double(in.height) / h;
  for (int y = 0; y < h; ++y) {
    const double y0 = y * sy, y1 = (y + 1) * sy;
    for (int x = 0; x < w; ++x) {
      const double x0 = x * sx, x1 = (x + 1) * sx;
      glm::dvec3 sum(0.0);
      double area = 0;
      for (int v = int(y0); v < std::min(in.height, int(std::ceil(y1))); ++v) {
        const double wy = std::min(y1, v + 1.0) - std::max(y0, double(v));
        if (wy <= 0) continue;
        for (int u = int(x0); u < std::min(in.width, int(std::ceil(x1))); ++u) {
          const double wx = std::min(x1, u + 1.0) - std::max(x0, double(u));
          if (wx <= 0) continue;
          sum += wx * wy * glm::dvec3(in.at(u, v));
          area += wx * wy;
        }
      }
      out.at(x, y) = vec3(area > 0 ? sum / area : glm::dvec3(0.0));
    }
  }
  return out;
}

}  // namespace sel
