#include "tracer/lights.h"

#include <algorithm>

#include "tracer/integrator.h"

namespace sel {

void LightTable::build_object_maps(const Scene& scene) {
  object_lights_.assign(scene.objects.size(), {});
  sources_.clear();
  animated_ = false;
  for (uint32_t o = 0; o < scene.objects.size(); ++o) {
    const Mesh& mesh = scene.objects[o].mesh;
    for (uint32_t t = 0; t < mesh.triangles.size(); ++t) {
      if (!scene.materials[mesh.material[t]].emissive()) continue;
      if (object_lights_[o].empty()) object_lights_[o].assign(mesh.triangles.size(), -1);
      object_lights_[o][t] = int32_t(sources_.size());
      sources_.push_back({o, t});
      animated_ = animated_ || scene.objects[o].animated();
    }
  }
  built_ = false;
}

void LightTable::update(const Scene& scene, const std::vector<ObjectGeometry>& objects) {
  if (built_ && !animated_) return;
  lights_.resize(sources_.size());
  std::vector<double> power(sources_.size());
  double total = 0;
  for (size_t i = 0; i < sources_.size(); ++i) {
    const auto [o, t] = sources_[i];
    const ObjectGeometry& og = objects[o];
    const glm::uvec3 tri = og.triangles[t];
    vec3 a = og.positions[tri.x], b = og.positions[tri.y], c = og.positions[tri.z];
    if (og.instanced) {
      a = vec3(og.to_world * vec4(a, 1.f));
      b = vec3(og.to_world * vec4(b, 1.f));
      c = vec3(og.to_world * vec4(c, 1.f));
    }
    const Material& m = scene.materials[og.material[t]];
    LightTriangle& l = lights_[i];
    l.p0 = a;
    l.e1 = b - a;
    l.e2 = c - a;
    const vec3 cr = glm::cross(l.e1, l.e2);
    const float len = glm::length(cr);
    l.area = 0.5f * len;
    l.normal = len > 0.f ? cr / len : vec3(0.f, 0.f, 1.f);
    l.emission = m.emission;
    l.two_sided_w = m.two_sided ? 1.f : 0.f;
    power[i] = double(l.area) * luminance(m.emission) * (m.two_sided ? 2.0 : 1.0);
    total += power[i];
  }
  cdf_.resize(lights_.size());
  select_pdf_.resize(lights_.size());
  double run = 0;
  for (size_t i = 0; i < lights_.size(); ++i) {
    // Fall back to uniform selection when all emission is non-luminous (e.g. pure blue lights
    // would still have luminance > 0, but guard against zero areas).
    const double p = total > 0 ? power[i] / total : 1.0 / double(lights_.size());
    select_pdf_[i] = float(p);
    run += p;
    cdf_[i] = float(run);
  }
  // Rounding must not leave a sliver of [0, 1) past the last light that has power.
  for (size_t i = lights_.size(); i-- > 0;) {
    cdf_[i] = 1.f;
    if (select_pdf_[i] > 0.f) break;
  }
  // The probability a light is picked with is its interval of the float CDF; MIS and the
  // estimator use the same number, so rounding of the CDF biases nothing.
  inv_width_.resize(lights_.size());
  for (size_t i = 0; i < lights_.size(); ++i) {
    const float width = cdf_[i] - (i > 0 ? cdf_[i - 1] : 0.f);
    select_pdf_[i] = width;
    inv_width_[i] = width > 0.f ? 1.f / width : 0.f;
  }
  cdf_lo_.assign(lights_.size(), 0.f);
  for (size_t i = 1; i < lights_.size(); ++i) cdf_lo_[i] = cdf_[i - 1];
  built_ = true;
}

}  // namespace sel
