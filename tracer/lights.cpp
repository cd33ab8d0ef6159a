#include "tracer/lights.h"

#include <algorithm>
#include <cmath>

#include "tracer/integrator.h"

namespace sel {

namespace {

bool same_views(const std::vector<PunctualLightView>& a, const std::vector<PunctualLightView>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    const PunctualLightView &x = a[i], &y = b[i];
    if (x.type != y.type || x.position != y.position || x.direction != y.direction ||
        x.intensity != y.intensity || x.cos_inner != y.cos_inner || x.cos_outer != y.cos_outer)
      return false;
  }
  return true;
}

}  // namespace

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
  // The sun's power is its irradiance on the disk the scene shows it (pi r^2, pbrt's
  // DistantLight::Phi); only the selection uses it, so frame 0's bounds are good enough.
  scene_radius_ = 1.f;
  const bool sun = std::any_of(scene.lights.begin(), scene.lights.end(),
                               [](const auto& l) { return l.type == PunctualType::kDirectional; });
  if (sun) {
    const Bounds b = scene.bounds(0);
    const float r = b.empty() ? 0.f : 0.5f * glm::length(b.extent());
    scene_radius_ = std::isfinite(r) && r > 0.f ? r : 1.f;
  }
  punctual_.clear();
  built_ = false;
}

void LightTable::update(const Scene& scene, const std::vector<ShadingMaterial>& materials,
                        const std::vector<ObjectGeometry>& objects,
                        const std::vector<PunctualLightView>& punctual) {
  if (built_ && !animated_ && same_views(punctual, punctual_)) return;
  punctual_ = punctual;
  const size_t triangles = sources_.size();
  lights_.assign(triangles + punctual.size(), TableLight{});
  std::vector<double> power(lights_.size());
  double total = 0;
  textured_ = false;
  for (size_t i = 0; i < triangles; ++i) {
    const auto [o, t] = sources_[i];
    const ObjectGeometry& og = objects[o];
    const glm::uvec3 tri = og.triangles[t];
    vec3 a = og.positions[tri.x], b = og.positions[tri.y], c = og.positions[tri.z];
    if (og.instanced) {
      a = vec3(og.to_world * vec4(a, 1.f));
      b = vec3(og.to_world * vec4(b, 1.f));
      c = vec3(og.to_world * vec4(c, 1.f));
    }
    const uint32_t mi = og.material[t];
    const Material& m = scene.materials[mi];
    TableLight& l = lights_[i];
    l.p0 = a;
    l.e1 = b - a;
    l.e2 = c - a;
    const vec3 cr = glm::cross(l.e1, l.e2);
    const float len = glm::length(cr);
    l.area = 0.5f * len;
    l.normal = len > 0.f ? cr / len : vec3(0.f, 0.f, 1.f);
    l.emission = m.emission;
    l.two_sided_w = m.two_sided ? 1.f : 0.f;
    vec3 mean_emission = m.emission;
    // The triangle's uvs, for a texture read at the sampled point.
    const auto take_uvs = [&] {
      l.uv0 = og.uvs[tri.x];
      l.duv1 = og.uvs[tri.y] - l.uv0;
      l.duv2 = og.uvs[tri.z] - l.uv0;
      textured_ = true;
    };
    if (const Texture* tex = materials[mi].emission_texture) {
      mean_emission *= materials[mi].emission_mean;
      if (og.uvs) {
        l.texture = tex;
        take_uvs();
      } else {
        l.emission = mean_emission;  // no uvs: the mean, as for a ray that hits it
      }
    }
    if (og.alpha) {
      // A mask: a hidden triangle never emits (no ray reaches it), a cut one not where it is cut.
      // Its power stays the uncut one: any positive power is unbiased, only less efficient.
      const AlphaMaterial& am = og.alpha[mi];
      if (am.coverage) {
        // BLEND: it emits as much as it covers (the expectation of the rays' coin).
        if (am.texture && og.uvs) {
          l.alpha_texture = am.texture;
          l.alpha = am.alpha;
          l.alpha_coverage = true;
          take_uvs();
        } else {
          l.emission *= am.alpha * am.mean_alpha;
          mean_emission *= am.alpha * am.mean_alpha;
        }
      } else if (am.kind == AlphaMaterial::kHidden ||
                 (am.kind == AlphaMaterial::kTextured && !og.uvs && !am.opaque_without_uvs)) {
        l.emission = mean_emission = vec3(0.f);
      } else if (am.kind == AlphaMaterial::kTextured && og.uvs) {
        l.alpha_texture = am.texture;
        l.alpha = am.alpha;
        l.alpha_cutoff = am.cutoff;
        take_uvs();
      }
    }
    // An instance left out of this frame (set_frame: no inverse) is not there to emit.
    if (og.instanced && !og.enabled) l.emission = mean_emission = vec3(0.f);
    // Any positive power is unbiased (selection and MIS use the same pdf); the texture's mean
    // is the triangle's power when its uvs cover the image evenly.
    power[i] = double(l.area) * luminance(mean_emission) * (m.two_sided ? 2.0 : 1.0);
    total += power[i];
  }
  for (size_t j = 0; j < punctual.size(); ++j) {
    const PunctualLightView& v = punctual[j];
    TableLight& l = lights_[triangles + j];
    l.p0 = v.position;
    l.normal = v.direction;
    l.emission = v.intensity;
    l.delta_w = 1.f;
    const double lum = std::max(0.0, double(luminance(v.intensity)));
    double p = 0;
    switch (v.type) {
      case PunctualType::kPoint:
        p = 4.0 * kPi * lum;
        break;
      case PunctualType::kSpot:
        l.cos_inner = v.cos_inner;
        l.cos_outer = v.cos_outer;
        // The solid angle of the outer cone: an upper bound of the falloff's integral.
        p = 2.0 * kPi * (1.0 - std::clamp(double(v.cos_outer), -1.0, 1.0)) * lum;
        break;
      case PunctualType::kDirectional:
        l.directional_w = 1.f;
        p = lum * kPi * double(scene_radius_) * double(scene_radius_);
        break;
    }
    power[triangles + j] = std::isfinite(p) ? p : 0.0;
    total += power[triangles + j];
  }
  cdf_.resize(lights_.size());
  select_pdf_.resize(lights_.size());
  double run = 0;
  for (size_t i = 0; i < lights_.size(); ++i) {
    // Uniform selection when no light has luminous power (zero areas, pure black intensities).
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
