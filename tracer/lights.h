// Emissive triangles in world space and the distribution next-event estimation picks them from.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "core/scene.h"

namespace sel {

struct ObjectGeometry;

struct LightTriangle {
  vec3 p0, e1, e2;  // world space: p0 + u e1 + v e2
  vec3 normal;      // unit, front side
  float area = 0;
  vec3 emission{0.f};
  float two_sided_w = 0.f;  // 1 if it emits from both faces, else 0 (multiplies, not branches)
};

class LightTable {
 public:
  // Index of each emissive triangle per object (-1 for others); done once per scene.
  void build_object_maps(const Scene& scene);
  // World-space triangles and the selection distribution for the current frame.
  void update(const Scene& scene, const std::vector<ObjectGeometry>& objects);

  bool empty() const { return lights_.empty(); }
  size_t size() const { return lights_.size(); }
  const LightTriangle& light(uint32_t i) const { return lights_[i]; }
  float select_pdf(uint32_t i) const { return select_pdf_[i]; }
  // Light index of (object, primitive), or -1.
  int32_t light_of(uint32_t object, uint32_t prim) const {
    const std::vector<int32_t>& m = object_lights_[object];
    return m.empty() ? -1 : m[prim];
  }
  // Picks a light proportionally to emitted power and rescales u to [0, 1) within the chosen
  // light's interval, so one stratified number serves the choice and the point on the light.
  // The index is the number of CDF entries at or below u, which steps over zero-probability
  // lights (their entry equals the previous one); a few lights are counted without branches.
  uint32_t select(float* u) const {
    const uint32_t n = uint32_t(cdf_.size());
    const float* cdf = cdf_.data();
    uint32_t i = 0;
    if (n <= kLinearSelect) {
      for (uint32_t j = 0; j + 1 < n; ++j) i += cdf[j] <= *u;
    } else {
      i = uint32_t(std::upper_bound(cdf, cdf + n - 1, *u) - cdf);
    }
    const float lo = i > 0 ? cdf[i - 1] : 0.f;
    *u = std::min((*u - lo) * inv_width_[i], 0x1.fffffep-1f);
    return i;
  }
  // select() for n numbers at once, in loops the compiler vectorises when there are few lights.
  void select_lanes(float* u, uint32_t* index, int n) const {
    const uint32_t count = uint32_t(cdf_.size());
    if (count > kLinearSelect) {
      for (int k = 0; k < n; ++k) index[k] = select(&u[k]);
      return;
    }
    const float* cdf = cdf_.data();
    const float* inv_width = inv_width_.data();
    for (int k = 0; k < n; ++k) index[k] = 0;
    for (uint32_t j = 0; j + 1 < count; ++j)
      for (int k = 0; k < n; ++k) index[k] += cdf[j] <= u[k] ? 1U : 0U;
    const float* lo = cdf_lo_.data();
    for (int k = 0; k < n; ++k) {
      const float v = (u[k] - lo[index[k]]) * inv_width[index[k]];
      u[k] = v < 0x1.fffffep-1f ? v : 0x1.fffffep-1f;
    }
  }

 private:
  std::vector<LightTriangle> lights_;
  static constexpr uint32_t kLinearSelect = 8;
  std::vector<float> cdf_;        // inclusive; 1 from the last light with power on
  std::vector<float> inv_width_;  // 1 / (cdf_[i] - cdf_[i - 1]), 0 for empty intervals
  std::vector<float> cdf_lo_;     // start of light i's interval: 0, cdf_[0], cdf_[1], ...
  std::vector<float> select_pdf_;
  std::vector<std::vector<int32_t>> object_lights_;
  std::vector<std::pair<uint32_t, uint32_t>> sources_;  // (object, prim) per light
  bool built_ = false;
  bool animated_ = false;
};

}  // namespace sel
