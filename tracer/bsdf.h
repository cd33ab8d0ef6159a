// Scattering for the Radiance-style materials, in a local frame where z is the shading normal.
// Each routine reports the density it samples from, so the integrator can combine strategies
// (MIS) and the tests can check sampling against the density with a chi-square test.
//
//   plastic  f = kd/pi + ks * D G2 / (4 cos_o cos_i), kd = colour (1 - s), ks = s (white)
//   metal    as plastic with ks = s * colour
//   mirror   ideal reflection, weight colour
//   glass    smooth dielectric: Fresnel reflection / refraction, transmission tinted by colour
// D is GGX (Trowbridge-Reitz) with alpha = roughness; Radiance uses Ward's Gaussian lobe with the
// same alpha, we use GGX for its exact visible-normal sampling (Heitz 2018). G2 is the
// height-correlated Smith term, so the specular lobe loses, never gains, energy. Roughness below
// kDeltaAlpha is treated as an ideal specular lobe. Fresnel is left out of plastic and metal as in
// Radiance's own models: kd + ks <= 1 per channel is what conserves energy.
#pragma once

#include <algorithm>
#include <cmath>

#include "core/math.h"
#include "core/scene.h"

namespace sel {

constexpr float kDeltaAlpha = 1e-3f;

// Orthonormal basis around a unit normal (Duff et al. 2017, branchless).
struct LocalFrame {
  vec3 t, b, n;
  explicit LocalFrame(const vec3& nn) : n(nn) {
    const float sign = std::copysign(1.f, n.z);
    const float a = -1.f / (sign + n.z);
    const float bb = n.x * n.y * a;
    t = vec3(1.f + sign * n.x * n.x * a, sign * bb, -sign * n.x);
    b = vec3(bb, sign + n.y * n.y * a, -n.y);
  }
  vec3 to_local(const vec3& v) const { return {glm::dot(v, t), glm::dot(v, b), glm::dot(v, n)}; }
  vec3 to_world(const vec3& v) const { return v.x * t + v.y * b + v.z * n; }
};

// Material parameters prepared once per scene for the per-sample code.
struct ShadingMaterial {
  MaterialType type = MaterialType::Plastic;
  vec3 kd{0.f};  // diffuse reflectance
  vec3 ks{0.f};  // specular reflectance (plastic, metal, mirror)
  vec3 kt{1.f};  // glass transmission tint
  float alpha = 0.f;
  float ior = 1.5f;
  float p_spec = 0.f;        // probability of sampling the specular lobe
  bool delta_spec = false;   // specular lobe is ideal (alpha < kDeltaAlpha)
  bool scatters = true;      // false for `light`: paths end there
  bool has_smooth = true;    // has a non-delta lobe: next-event estimation is useful
  bool lobe_choice = false;  // sampling picks between lobes with a random number
  vec3 emission{0.f};
  bool two_sided = false;
};

inline ShadingMaterial make_shading_material(const Material& m) {
  ShadingMaterial s;
  s.type = m.type;
  s.emission = m.emission;
  s.two_sided = m.two_sided;
  const vec3 c = glm::clamp(m.colour, vec3(0.f), vec3(1.f));
  const float spec = std::clamp(m.specularity, 0.f, 1.f);
  switch (m.type) {
    case MaterialType::Plastic:
    case MaterialType::Metal: {
      s.kd = c * (1.f - spec);
      s.ks = m.type == MaterialType::Plastic ? vec3(spec) : c * spec;
      s.alpha = std::clamp(m.roughness, 0.f, 1.f);
      s.delta_spec = s.alpha < kDeltaAlpha;
      const float ld = luminance(s.kd), ls = luminance(s.ks);
      s.p_spec = ld + ls > 0.f ? ls / (ld + ls) : 0.f;
      s.has_smooth = ld > 0.f || (!s.delta_spec && ls > 0.f);
      s.scatters = ld + ls > 0.f;
      s.lobe_choice = s.p_spec > 0.f && s.p_spec < 1.f;
      break;
    }
    case MaterialType::Mirror:
      s.ks = c;
      s.delta_spec = true;
      s.p_spec = 1.f;
      s.has_smooth = false;
      s.scatters = luminance(c) > 0.f;
      break;
    case MaterialType::Glass:
      s.kt = c;
      s.ior = m.ior;
      s.has_smooth = false;
      s.lobe_choice = true;
      break;
    case MaterialType::Light:
      s.scatters = false;
      s.has_smooth = false;
      break;
  }
  return s;
}

// --- GGX helpers (alpha > 0, local frame) ------------------------------------------------------

inline float ggx_d(const vec3& h, float alpha) {
  const float a2 = alpha * alpha;
  const float c2 = h.z * h.z;
  const float d = c2 * (a2 - 1.f) + 1.f;
  return a2 / (kPi * d * d);
}

inline float ggx_lambda(const vec3& w, float alpha) {
  const float c2 = w.z * w.z;
  const float s2 = std::max(0.f, 1.f - c2);
  if (s2 <= 0.f) return 0.f;
  const float t2 = s2 / c2;
  return 0.5f * (-1.f + std::sqrt(1.f + alpha * alpha * t2));
}

inline float ggx_g1(const vec3& w, float alpha) { return 1.f / (1.f + ggx_lambda(w, alpha)); }

inline float ggx_g2(const vec3& wo, const vec3& wi, float alpha) {
  return 1.f / (1.f + ggx_lambda(wo, alpha) + ggx_lambda(wi, alpha));
}

// Visible-normal sampling (Heitz 2018, "Sampling the GGX Distribution of Visible Normals").
inline vec3 ggx_sample_vndf(const vec3& wo, float alpha, const vec2& u) {
  const vec3 vh = glm::normalize(vec3(alpha * wo.x, alpha * wo.y, wo.z));
  const float lensq = vh.x * vh.x + vh.y * vh.y;
  const vec3 t1 = lensq > 0.f ? vec3(-vh.y, vh.x, 0.f) / std::sqrt(lensq) : vec3(1.f, 0.f, 0.f);
  const vec3 t2 = glm::cross(vh, t1);
  const float r = std::sqrt(u.x);
  const float phi = 2.f * kPi * u.y;
  const float p1 = r * std::cos(phi);
  float p2 = r * std::sin(phi);
  const float s = 0.5f * (1.f + vh.z);
  p2 = (1.f - s) * std::sqrt(std::max(0.f, 1.f - p1 * p1)) + s * p2;
  const vec3 nh = p1 * t1 + p2 * t2 + std::sqrt(std::max(0.f, 1.f - p1 * p1 - p2 * p2)) * vh;
  return glm::normalize(vec3(alpha * nh.x, alpha * nh.y, std::max(1e-6f, nh.z)));
}

// Density of wi = reflect(wo, h) under VNDF sampling, per solid angle of wi.
inline float ggx_reflect_pdf(const vec3& wo, const vec3& h, float alpha) {
  return ggx_g1(wo, alpha) * ggx_d(h, alpha) / (4.f * wo.z);
}

// sin and cos of t in [-pi/4, pi/4]: Taylor polynomials to t^9 and t^10, whose truncation
// errors (below 2e-9) are far under float rounding; no call, no range reduction.
inline vec2 sincos_quarter(float t) {
  const float t2 = t * t;
  const float s =
      t * (1.f + t2 * (-1.f / 6 + t2 * (1.f / 120 + t2 * (-1.f / 5040 + t2 * (1.f / 362880)))));
  const float c =
      1.f + t2 * (-0.5f +
                  t2 * (1.f / 24 + t2 * (-1.f / 720 + t2 * (1.f / 40320 + t2 * (-1.f / 3628800)))));
  return {s, c};
}

// Concentric mapping (Shirley and Chiu 1997): keeps the sampler's strata compact on the disk.
inline vec2 square_to_disk(const vec2& u) {
  const float a = 2.f * u.x - 1.f, b = 2.f * u.y - 1.f;
  if (a == 0.f && b == 0.f) return {0.f, 0.f};
  if (std::abs(a) > std::abs(b)) {
    const vec2 sc = sincos_quarter((kPi / 4.f) * (b / a));  // phi = pi/4 (b/a)
    return {a * sc.y, a * sc.x};
  }
  // phi = pi/2 - pi/4 (a/b): cos phi = sin(pi/4 (a/b)), sin phi = cos(pi/4 (a/b))
  const vec2 sc = sincos_quarter((kPi / 4.f) * (a / b));
  return {b * sc.x, b * sc.y};
}

inline vec3 square_to_cosine_hemisphere(const vec2& u) {
  const vec2 d = square_to_disk(u);
  return {d.x, d.y, std::sqrt(std::max(0.f, 1.f - d.x * d.x - d.y * d.y))};
}

// Unpolarised Fresnel reflectance of a dielectric; cos_i > 0 on the incident side,
// eta = eta_transmitted / eta_incident.
inline float fresnel_dielectric(float cos_i, float eta) {
  const float sin2_t = (1.f - cos_i * cos_i) / (eta * eta);
  if (sin2_t >= 1.f) return 1.f;
  const float cos_t = std::sqrt(1.f - sin2_t);
  const float r_par = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
  const float r_perp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
  return 0.5f * (r_par * r_par + r_perp * r_perp);
}

// --- The BSDF interface used by the integrator ---------------------------------------------------
// wo points away from the surface with wo.z > 0 (the caller flips the frame to wo's side);
// `front` says whether wo is on the geometric front side (glass: entering the medium).

struct BsdfSample {
  vec3 wi{0.f};
  vec3 weight{0.f};  // f * |cos_i| / pdf
  float pdf = 0.f;   // solid-angle density of the non-delta part; 0 for delta samples
  bool delta = false;
};

// f * cos_i for the non-delta lobes.
inline vec3 bsdf_eval(const ShadingMaterial& m, const vec3& wo, const vec3& wi) {
  if (m.type != MaterialType::Plastic && m.type != MaterialType::Metal) return vec3(0.f);
  if (wi.z <= 0.f || wo.z <= 0.f) return vec3(0.f);
  vec3 f = m.kd * (wi.z * kInvPi);
  if (!m.delta_spec && m.p_spec > 0.f) {
    const vec3 h = glm::normalize(wo + wi);
    f += m.ks * (ggx_d(h, m.alpha) * ggx_g2(wo, wi, m.alpha) / (4.f * wo.z));
  }
  return f;
}

inline float bsdf_pdf(const ShadingMaterial& m, const vec3& wo, const vec3& wi) {
  if (m.type != MaterialType::Plastic && m.type != MaterialType::Metal) return 0.f;
  if (wi.z <= 0.f || wo.z <= 0.f) return 0.f;
  float pdf = (1.f - m.p_spec) * wi.z * kInvPi;
  if (!m.delta_spec && m.p_spec > 0.f) {
    const vec3 h = glm::normalize(wo + wi);
    pdf += m.p_spec * ggx_reflect_pdf(wo, h, m.alpha);
  }
  return pdf;
}

// u: direction sample; u_lobe: lobe choice. Returns false when no direction could be made.
[[gnu::always_inline]] inline bool bsdf_sample(const ShadingMaterial& m, const vec3& wo, bool front,
                                               const vec2& u, float u_lobe, BsdfSample* s) {
  switch (m.type) {
    case MaterialType::Plastic:
    case MaterialType::Metal: {
      if (wo.z <= 0.f) return false;
      if (u_lobe < m.p_spec) {
        if (m.delta_spec) {
          s->wi = vec3(-wo.x, -wo.y, wo.z);
          s->weight = m.ks * (1.f / m.p_spec);
          s->pdf = 0.f;
          s->delta = true;
          return true;
        }
        const vec3 h = ggx_sample_vndf(wo, m.alpha, u);
        s->wi = glm::reflect(-wo, h);
        if (s->wi.z <= 0.f) return false;
      } else {
        s->wi = square_to_cosine_hemisphere(u);
        if (s->wi.z <= 0.f) return false;
        if (m.p_spec == 0.f) {  // Lambertian alone: f cos / pdf is the albedo
          s->delta = false;
          s->pdf = s->wi.z * kInvPi;
          s->weight = m.kd;
          return true;
        }
      }
      s->delta = false;
      s->pdf = bsdf_pdf(m, wo, s->wi);
      if (!(s->pdf > 0.f)) return false;
      s->weight = bsdf_eval(m, wo, s->wi) * (1.f / s->pdf);
      return true;
    }
    case MaterialType::Mirror:
      s->wi = vec3(-wo.x, -wo.y, wo.z);
      s->weight = m.ks;
      s->pdf = 0.f;
      s->delta = true;
      return true;
    case MaterialType::Glass: {
      const float eta = front ? m.ior : 1.f / m.ior;  // transmitted over incident
      const float f = fresnel_dielectric(wo.z, eta);
      s->pdf = 0.f;
      s->delta = true;
      if (u_lobe < f) {
        s->wi = vec3(-wo.x, -wo.y, wo.z);
        s->weight = vec3(1.f);
        return true;
      }
      const float sin2_t = (1.f - wo.z * wo.z) / (eta * eta);
      const float cos_t = std::sqrt(std::max(0.f, 1.f - sin2_t));
      s->wi = vec3(-wo.x / eta, -wo.y / eta, -cos_t);
      // Radiance is compressed by (eta_i / eta_t)^2 across the boundary (pbrt-v4, 9.5.2).
      s->weight = m.kt * (1.f / (eta * eta));
      return true;
    }
    case MaterialType::Light:
      return false;
  }
  return false;
}

}  // namespace sel
