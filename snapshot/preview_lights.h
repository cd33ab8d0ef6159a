// The preview's lighting model, on the CPU and free of GL so it can be tested on its own.
//
// Lights. Every object's emissive triangles of one material form one preview light, placed at
// their area-weighted centroid. A flat group (|sum of area * normal| >= 0.99 * area) radiates
// like a small Lambertian panel, I(w) = L A max(0, n.w) (|n.w| if two-sided); any other group
// radiates like a sphere, I = L A / 4 in every direction. Irradiance at distance d is taken as
// I cos / (d^2 + A / pi): exact on the axis of a disc-shaped emitter, and bounded next to the
// light where the point-light 1/d^2 is not.
//
// Ambient term (stands in for indirect light). In a closed room whose surfaces have mean
// reflectance rho, the lights' power P arrives once as direct light and then rho P + rho^2 P +
// ... = P rho / (1 - rho) arrives again as indirect light, spread over the room's area A_total.
// The mean indirect irradiance is therefore E = P rho / ((1 - rho) A_total), and a surface of
// albedo a reflects a E / pi. The preview adds (kd + ks) E / pi (per channel, rho capped at
// 0.95, times an option's scale). Open scenes lose light through their openings, so the term
// overestimates there (the README gives the measured luminance ratios).
//
// Punctual lights (Scene::lights) are preview lights of their own kinds: a point or spot light
// gives I spot_falloff(cos) cos / d^2 (no area term: it has none), a directional light E cos
// with no distance falloff. Their power feeds the ambient term like emitters' power: point
// 4 pi I, spot 2 pi (1 - cos_outer) I (the power of its cone without the falloff, an
// overestimate by at most the falloff's share), directional E times the scene's cross-section
// seen from the light (the shadow area of its bounding box at frame 0), the light the scene
// intercepts.
//
// Range. A light's direct irradiance below `cutoff` times the ambient irradiance E cannot be
// seen; the light is given the distance where that happens as its range, and its contribution
// fades to zero there ((1 - (d / range)^4)^2), so lights and shadow casters beyond it are culled.
// A directional light has no distance: its range is infinite and it reaches every box.
#pragma once

#include <cstdint>
#include <vector>

#include "core/scene.h"

namespace sel {

enum class PreviewLightKind : uint8_t {
  kEmitter,      // an emissive triangle group (panel or sphere)
  kPoint,        // a punctual point or spot light (a point is a spot without a cone)
  kDirectional,  // a punctual directional light
};

struct PreviewLight {
  static constexpr uint32_t kNoObject = 0xffffffffu;

  PreviewLightKind kind = PreviewLightKind::kEmitter;
  // Index in the LightModel, stable across frames: emissive groups first, then Scene::lights.
  uint32_t group = 0;
  uint32_t object = kNoObject;  // the emitter's object (its own shadow is left out)
  vec3 position{0.f};   // world space
  // Unit. Emitters: the panel's normal (meaningful when planar). Punctual: the direction the
  // light travels (spot axis, sun rays).
  vec3 normal{0.f, 0.f, 1.f};
  float area = 0.f;  // emitters only
  // Emitters: emitted radiance L. Point and spot: intensity I (W/sr). Directional: irradiance E.
  vec3 radiance{0.f};
  bool two_sided = false;
  bool planar = true;                        // emitters only
  float cos_inner = -1.f, cos_outer = -2.f;  // spot cone (spot_falloff); a point light's is open
  float range = 0.f;    // +inf when the scene has no ambient term to compare against

  bool punctual() const { return kind != PreviewLightKind::kEmitter; }
  bool spot() const { return kind == PreviewLightKind::kPoint && cos_outer > -1.f; }

  // Largest radiant intensity over directions, luminance (W/sr).
  float peak_intensity() const;
  // Whether some point of the box is lit: inside the range and (one-sided panels) in front, or
  // (spots) inside the outer cone.
  bool reaches(const Bounds& world_box) const;
  // Unoccluded irradiance (luminance) the light can give the nearest point of the box.
  float peak_irradiance(const Bounds& world_box) const;
};

class LightModel {
 public:
  // The light groups and the ambient term, once per scene (the ambient from frame 0's areas).
  LightModel(const Scene& scene, float ambient_scale, float cutoff);

  vec3 ambient() const { return ambient_; }  // radiance per unit albedo (E / pi)
  // Light groups and punctual lights (lights at most), the range of PreviewLight::group.
  size_t size() const { return groups_.size() + scene_->lights.size(); }
  // World-space lights of a frame.
  std::vector<PreviewLight> at(const FrameView& view) const;

 private:
  struct Group {
    uint32_t object;
    uint32_t material;
    std::vector<uint32_t> triangles;
    vec3 mean_emission;  // the material's emission times its emission texture's mean
  };
  const Scene* scene_;
  std::vector<Group> groups_;
  vec3 ambient_{0.f};
  float cutoff_irradiance_ = 0.f;  // luminance of E times the cutoff
};

// Indices of at most `k` lights that reach one of the boxes, the most significant first
// (significance: the largest peak_irradiance over the boxes). Lights reaching no box are left
// out whatever k is.
std::vector<uint32_t> select_lights(const std::vector<PreviewLight>& lights,
                                    const std::vector<Bounds>& visible_boxes, int k);

// Box helpers for culling.
float distance_squared(const Bounds& box, const vec3& p);
// False when the whole box is on the negative side of the plane dot(n, x) = d.
bool box_above_plane(const Bounds& box, const vec3& n, float d);
Bounds transform_bounds(const Bounds& object_box, const mat4& m);

}  // namespace sel
