#include "snapshot/preview_lights.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <map>

namespace sel {

namespace {

constexpr float kPlanarAlignment = 0.99f;
constexpr float kMaxReflectance = 0.95f;

vec3 triangle_cross(const Mesh& m, const mat4& to_world, uint32_t t) {
  const glm::uvec3 tri = m.triangles[t];
  const vec3 a = vec3(to_world * vec4(m.positions[tri.x], 1.f));
  const vec3 b = vec3(to_world * vec4(m.positions[tri.y], 1.f));
  const vec3 c = vec3(to_world * vec4(m.positions[tri.z], 1.f));
  return glm::cross(b - a, c - a);
}

// Albedo under uniform light (the ambient term's a): kd + ks, plus kt for glass, which passes
// light on and so counts like reflecting it in the flux balance.
vec3 material_albedo(const Material& m) {
  const Reflectances r = reflectances(m);
  return m.type == MaterialType::Glass ? r.kt : r.kd + r.ks;
}

// Whether the box's bounding sphere meets the cone of half-angle acos(cos_outer) around `axis`
// from `apex` (conservative: a box beside the cone's edge may pass).
bool sphere_of_box_in_cone(const Bounds& box, const vec3& apex, const vec3& axis, float cos_outer) {
  const vec3 v = box.centre() - apex;
  const float dist = glm::length(v), radius = 0.5f * glm::length(box.extent());
  if (!(dist > radius)) return true;  // the apex is inside (or the box is huge)
  const float off_axis = std::acos(std::clamp(glm::dot(v, axis) / dist, -1.f, 1.f));
  return off_axis - std::asin(radius / dist) < std::acos(std::clamp(cos_outer, -1.f, 1.f));
}

// The area a box shows to parallel light travelling along unit `d`: its shadow's area.
float cross_section(const Bounds& b, const vec3& d) {
  if (b.empty()) return 0.f;
  const vec3 e = b.extent();
  return e.y * e.z * std::abs(d.x) + e.x * e.z * std::abs(d.y) + e.x * e.y * std::abs(d.z);
}

}  // namespace

float PreviewLight::peak_intensity() const {
  if (punctual()) return luminance(radiance);
  return luminance(radiance) * (planar ? area : 0.25f * area);
}

bool PreviewLight::reaches(const Bounds& box) const {
  if (box.empty()) return false;
  if (kind == PreviewLightKind::kDirectional) return true;
  if (distance_squared(box, position) >= range * range) return false;
  if (kind == PreviewLightKind::kPoint) {
    if (!spot()) return true;
    // A cone of at most 90 degrees lies in front of the plane through its apex.
    if (cos_outer >= 0.f && !box_above_plane(box, normal, glm::dot(normal, position))) return false;
    return sphere_of_box_in_cone(box, position, normal, cos_outer);
  }
  if (planar && !two_sided && !box_above_plane(box, normal, glm::dot(normal, position)))
    return false;
  return true;
}

float PreviewLight::peak_irradiance(const Bounds& box) const {
  if (kind == PreviewLightKind::kDirectional) return luminance(radiance);
  // A point light inside the box is unbounded there: the largest float, not inf / NaN.
  const float d2 = distance_squared(box, position) + area * kInvPi;
  return d2 > 0.f ? peak_intensity() / d2 : FLT_MAX;
}

LightModel::LightModel(const Scene& scene, float ambient_scale, float cutoff) : scene_(&scene) {
  std::map<std::pair<uint32_t, uint32_t>, size_t> index;
  // Double: a 1e38 emitter over 1e12 of area is a power far beyond float.
  glm::dvec3 power(0.0), reflected(0.0);
  double total_area = 0;
  std::vector<Material> means;
  means.reserve(scene.materials.size());
  // Textures count by their mean colour (core's mean_material): glTF's textured materials
  // usually have a white factor, and without the mean a textured courtyard counted as
  // reflecting 96 %, its ambient term 20 times too bright (rho / (1 - rho) at the 0.95 cap).
  for (const Material& m : scene.materials) means.push_back(mean_material(scene.textures, m));
  for (uint32_t o = 0; o < scene.objects.size(); ++o) {
    const Mesh& mesh = scene.objects[o].mesh;
    const mat4 m0 = scene.objects[o].track.at(0.f).matrix();
    for (uint32_t t = 0; t < mesh.triangles.size(); ++t) {
      const Material& mat = means[mesh.material[t]];
      const float area = 0.5f * glm::length(triangle_cross(mesh, m0, t));
      if (!std::isfinite(area)) continue;
      total_area += area;
      reflected += double(area) * glm::dvec3(material_albedo(mat));
      if (!mat.emissive()) continue;
      power += double(area) * double(kPi) * glm::dvec3(mat.emission) * (mat.two_sided ? 2.0 : 1.0);
      auto [it, fresh] = index.try_emplace({o, mesh.material[t]}, groups_.size());
      if (fresh) groups_.push_back({o, mesh.material[t], {}, mat.emission});
      groups_[it->second].triangles.push_back(t);
    }
  }
  if (!scene.lights.empty()) {
    const FrameView v0 = scene.frame_view(0);
    const Bounds b0 = scene.bounds(0);
    for (const PunctualLightView& l : v0.lights) {
      const glm::dvec3 i(l.intensity);
      switch (l.type) {
        case PunctualType::kPoint:
          power += 4.0 * double(kPi) * i;
          break;
        case PunctualType::kSpot:
          power += 2.0 * double(kPi) * (1.0 - std::clamp(double(l.cos_outer), -1.0, 1.0)) * i;
          break;
        case PunctualType::kDirectional:
          power += double(cross_section(b0, l.direction)) * i;
          break;
      }
    }
  }
  if (total_area > 0) {
    const glm::dvec3 rho = glm::min(reflected / total_area, glm::dvec3(kMaxReflectance));
    const glm::dvec3 e = power * rho / ((glm::dvec3(1.0) - rho) * total_area);
    // Rounded to float within its range (the shaders cap radiance at 1e30 anyway).
    const auto to_float = [](const glm::dvec3& v) {
      return vec3(glm::min(v, glm::dvec3(double(FLT_MAX))));
    };
    ambient_ = ambient_scale * to_float(e * double(kInvPi));
    cutoff_irradiance_ = cutoff * luminance(to_float(e));
  }
}

std::vector<PreviewLight> LightModel::at(const FrameView& view) const {
  std::vector<PreviewLight> out;
  out.reserve(groups_.size());
  for (uint32_t gi = 0; gi < groups_.size(); ++gi) {
    const Group& g = groups_[gi];
    const Mesh& mesh = scene_->objects[g.object].mesh;
    const Material& mat = scene_->materials[g.material];
    const mat4& m = view.object_to_world[g.object];
    PreviewLight l;
    l.kind = PreviewLightKind::kEmitter;
    l.group = gi;
    l.object = g.object;
    // A textured emitter lights the scene with its mean radiance (the emitter itself is drawn
    // with its texture), found once in the constructor: a texture's mean scans every texel.
    l.radiance = g.mean_emission;
    l.two_sided = mat.two_sided;
    vec3 centroid(0.f), area_normal(0.f);
    for (uint32_t t : g.triangles) {
      const vec3 c = triangle_cross(mesh, m, t);
      const float a = 0.5f * glm::length(c);
      const glm::uvec3 tri = mesh.triangles[t];
      const vec3 centre = vec3(
          m *
          vec4((mesh.positions[tri.x] + mesh.positions[tri.y] + mesh.positions[tri.z]) / 3.f, 1.f));
      centroid += a * centre;
      area_normal += 0.5f * c;
      l.area += a;
    }
    if (!(l.area > 0.f) || !std::isfinite(l.area)) continue;
    l.position = centroid / l.area;
    const float aligned = glm::length(area_normal);
    l.planar = aligned >= kPlanarAlignment * l.area;
    l.normal = aligned > 0.f ? area_normal / aligned : vec3(0.f, 0.f, 1.f);
    l.range =
        cutoff_irradiance_ > 0.f ? std::sqrt(l.peak_intensity() / cutoff_irradiance_) : INFINITY;
    out.push_back(l);
  }
  // A view made by hand may carry no lights: then the punctual ones are left out.
  const size_t n = std::min(view.lights.size(), scene_->lights.size());
  for (size_t k = 0; k < n; ++k) {
    const PunctualLightView& v = view.lights[k];
    if (!is_finite(v.position) || !is_finite(v.intensity)) continue;
    PreviewLight l;
    l.kind = v.type == PunctualType::kDirectional ? PreviewLightKind::kDirectional
                                                  : PreviewLightKind::kPoint;
    l.group = uint32_t(groups_.size() + k);
    l.position = v.position;
    l.normal = v.direction;
    l.radiance = glm::max(v.intensity, vec3(0.f));
    l.planar = false;
    l.cos_inner = v.cos_inner;
    l.cos_outer = v.cos_outer;
    l.range = l.kind == PreviewLightKind::kDirectional || !(cutoff_irradiance_ > 0.f)
                  ? INFINITY
                  : std::sqrt(l.peak_intensity() / cutoff_irradiance_);
    out.push_back(l);
  }
  return out;
}

std::vector<uint32_t> select_lights(const std::vector<PreviewLight>& lights,
                                    const std::vector<Bounds>& boxes, int k) {
  std::vector<std::pair<float, uint32_t>> ranked;
  for (uint32_t i = 0; i < lights.size(); ++i) {
    float best = -1.f;
    for (const Bounds& b : boxes)
      if (lights[i].reaches(b)) best = std::max(best, lights[i].peak_irradiance(b));
    if (best >= 0.f) ranked.push_back({best, i});
  }
  // Ties keep the scene's order, so the choice does not depend on the sort.
  std::stable_sort(ranked.begin(), ranked.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<uint32_t> out;
  for (size_t i = 0; i < ranked.size() && int(i) < k; ++i) out.push_back(ranked[i].second);
  return out;
}

float distance_squared(const Bounds& box, const vec3& p) {
  const vec3 d = glm::max(glm::max(box.lo - p, p - box.hi), vec3(0.f));
  return glm::dot(d, d);
}

bool box_above_plane(const Bounds& box, const vec3& n, float d) {
  // The corner farthest along n.
  const vec3 c(n.x >= 0.f ? box.hi.x : box.lo.x, n.y >= 0.f ? box.hi.y : box.lo.y,
               n.z >= 0.f ? box.hi.z : box.lo.z);
  return glm::dot(n, c) > d;
}

Bounds transform_bounds(const Bounds& b, const mat4& m) {
  Bounds out;
  if (b.empty()) return out;
  for (int i = 0; i < 8; ++i) {
    const vec3 c((i & 1) ? b.hi.x : b.lo.x, (i & 2) ? b.hi.y : b.lo.y, (i & 4) ? b.hi.z : b.lo.z);
    out.extend(vec3(m * vec4(c, 1.f)));
  }
  return out;
}

}  // namespace sel
