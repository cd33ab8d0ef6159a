// The lights next-event estimation picks from: emissive triangles in world space and the scene's
// punctual lights (point, spot, directional), in one distribution by power.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "core/scene.h"

namespace sel {

struct ObjectGeometry;
struct ShadingMaterial;

// One light of the table. Triangles and punctual lights share the record, and the integrator's
// lane loop tells them apart by the 0/1 weights (selects, not branches, so it vectorises).
struct TableLight {
  vec3 p0{0.f}, e1{0.f}, e2{0.f};  // triangle: p0 + u e1 + v e2; point, spot: p0 = position
  vec3 normal{0.f, 0.f, 1.f};      // triangle: unit front normal; punctual: the unit direction
                                   // its light travels (spot axis, sun rays)
  float area = 1.f;                // triangles only (1 for punctual lights: no division by 0)
  // Triangle: radiance; point and spot: intensity (W/sr); directional: irradiance (W/m^2).
  vec3 emission{0.f};
  float two_sided_w = 0.f;    // 1 if a triangle emits from both faces, else 0
  float delta_w = 0.f;        // 1 for punctual lights: a point or direction, no area
  float directional_w = 0.f;  // 1 for a directional light: at infinity, towards -normal
  // The spot cone (spot_falloff); -1 and -2 give falloff 1, as for every other light.
  float cos_inner = -1.f, cos_outer = -2.f;
  // Triangles with an emission texture: the uvs at p0 and their steps along e1, e2, and the
  // texture that multiplies `emission` at the sampled point (null: constant emission).
  vec2 uv0{0.f}, duv1{0.f}, duv2{0.f};
  const Texture* texture = nullptr;
  // Masked emitters (Material::alpha_cutoff) with uvs: the sampled point emits nothing where
  // the mask cuts it, as a ray would pass there (uv0, duv1, duv2 are then set too).
  const Texture* alpha_texture = nullptr;
  float alpha = 1.f, alpha_cutoff = -1.f;
  bool alpha_coverage = false;  // BLEND: emission x alpha x the texture's alpha, no cut
};

class LightTable {
 public:
  // Index of each emissive triangle per object (-1 for others); done once per scene.
  void build_object_maps(const Scene& scene);
  // World-space triangles, the frame's punctual lights (FrameView::lights) and the selection
  // distribution; redone only when an emitter moves or a punctual light changes.
  // `materials` are the tracer's (their emission textures and means, computed once per scene).
  void update(const Scene& scene, const std::vector<ShadingMaterial>& materials,
              const std::vector<ObjectGeometry>& objects,
              const std::vector<PunctualLightView>& punctual = {});

  bool empty() const { return lights_.empty(); }
  size_t size() const { return lights_.size(); }
  // Triangles come first (light_of's indices), the punctual lights after them.
  size_t triangle_count() const { return sources_.size(); }
  bool has_punctual() const { return lights_.size() > sources_.size(); }
  bool has_textured() const { return textured_; }  // some triangle's emission is textured
  const TableLight& light(uint32_t i) const { return lights_[i]; }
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
  std::vector<TableLight> lights_;
  static constexpr uint32_t kLinearSelect = 8;
  std::vector<float> cdf_;        // inclusive; 1 from the last light with power on
  std::vector<float> inv_width_;  // 1 / (cdf_[i] - cdf_[i - 1]), 0 for empty intervals
  std::vector<float> cdf_lo_;     // start of light i's interval: 0, cdf_[0], cdf_[1], ...
  std::vector<float> select_pdf_;
  std::vector<std::vector<int32_t>> object_lights_;
  std::vector<std::pair<uint32_t, uint32_t>> sources_;  // (object, prim) per triangle
  std::vector<PunctualLightView> punctual_;  // the views the table was built with
  float scene_radius_ = 1.f;                 // frame 0's bounding sphere, for the sun's power
  bool built_ = false;
  bool animated_ = false;
  bool textured_ = false;
};

}  // namespace sel
