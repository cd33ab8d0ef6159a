// Scattering for the Radiance-style materials, in a local frame where z is the shading normal.
// Each routine reports the density it samples from, so the integrator can combine strategies
// (MIS) and the tests can check sampling against the density with a chi-square test.
//
//   plastic  f = kd/pi + ks * D G2 / (4 cos_o cos_i), kd = colour (1 - s), ks = s (white)
//   metal    as plastic with ks = s * colour
//   mirror   ideal reflection, weight colour
//   glass    dielectric: Fresnel reflection / refraction, transmission tinted by colour; smooth,
//            or rough (alpha = roughness) with GGX microfacets (Walter et al. 2007), sampled
//            through visible normals with weight G2 / G1 for either branch
//   blend    glTF's metallic-roughness mix (Material::blended), made one of the above at each
//            hit by blend_at: glass with the probability of its share, else the opaque rest
// D is GGX (Trowbridge-Reitz) with alpha = roughness; Radiance uses Ward's Gaussian lobe with the
// same alpha, we use GGX for its exact visible-normal sampling (Heitz 2018). G2 is the
// height-correlated Smith term, so the specular lobe loses, never gains, energy. Roughness below
// kDeltaAlpha is treated as an ideal specular lobe. Fresnel is left out of plastic and metal as in
// Radiance's own models: kd + ks <= 1 per channel is what conserves energy.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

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
  bool ggx = false;          // has a GGX lobe (alpha >= kDeltaAlpha and p_spec > 0)
  bool lambertian = false;   // plastic or metal without specular lobe: only the diffuse lobe
  vec3 emission{0.f};
  bool two_sided = false;
  // Image maps (null: none), which multiply kd, ks and kt (colour) or emission at the hit's uv,
  // and their mean colours, which stand in for them on meshes without uvs: a constant uv would
  // paint a whole object the colour of one texel, the mean keeps its overall albedo.
  const Texture* colour_texture = nullptr;
  const Texture* emission_texture = nullptr;
  vec3 colour_mean{1.f};
  vec3 emission_mean{1.f};
  // glTF's blend (Material::blended) when it varies over the surface or is part glass: the
  // lanes then take their material from blend_at at each hit. Its parameters before the maps:
  bool blend = false;
  vec3 base{1.f};          // Material::colour, clamped
  float spec = 0.04f;      // the dielectric's specularity
  float metallic = 0.f;    // Material::metallic
  float glass = 0.f;       // Material::transmission
  float perceptual = 0.f;  // sqrt(roughness): the metallic-roughness map's green multiplies it
  const Texture* metal_rough_texture = nullptr;
  const Texture* transmission_texture = nullptr;
  const Texture* normal_texture = nullptr;
  float normal_scale = 1.f;
  vec3 metal_rough_mean{1.f};  // stand-ins without uvs, as colour_mean
  vec3 transmission_mean{1.f};
};

// The flags of plastic's and metal's lobes from kd, ks and alpha.
inline void set_smooth_lobes(ShadingMaterial& s) {
  s.delta_spec = s.alpha < kDeltaAlpha;
  const float ld = luminance(s.kd), ls = luminance(s.ks);
  s.p_spec = ld + ls > 0.f ? ls / (ld + ls) : 0.f;
  s.has_smooth = ld > 0.f || (!s.delta_spec && ls > 0.f);
  s.scatters = ld + ls > 0.f;
  s.lobe_choice = s.p_spec > 0.f && s.p_spec < 1.f;
  s.ggx = !s.delta_spec && s.p_spec > 0.f;
  s.lambertian = s.p_spec == 0.f;
}

// The flags of glass from its alpha. Smooth glass has only delta lobes. Rough glass's
// reflection is a GGX lobe that light sampling evaluates (with the Fresnel term, smooth_lobes'
// kFresnel): ks white, sampled with probability F inside bsdf_sample, so p_spec 1. Its
// refraction is sampled only.
inline void set_glass_lobes(ShadingMaterial& s) {
  s.delta_spec = s.alpha < kDeltaAlpha;
  s.kd = vec3(0.f);
  s.ks = s.delta_spec ? vec3(0.f) : vec3(1.f);
  s.p_spec = s.delta_spec ? 0.f : 1.f;
  s.ggx = !s.delta_spec;
  s.has_smooth = !s.delta_spec;
  s.scatters = true;
  s.lobe_choice = true;
  s.lambertian = false;
}

// What a blended material's maps read at a hit (1 where it has none).
struct BlendMaps {
  vec3 colour{1.f};
  float metal = 1.f;         // the metallic-roughness map's blue
  float rough = 1.f;         // its green
  float transmission = 1.f;  // the transmission map's red
};

// A blended material at one hit: glass with probability (1 - metallic) transmission (u_glass
// decides), else the opaque rest, metal and dielectric renormalised to share 1:
//   f = metal f_metal + (1 - metal) (t f_glass + (1 - t) f_dielectric)
// so picking a part with the probability of its weight and shading it alone is an unbiased
// estimate of the whole (each part's estimate, light sampling included, is unbiased on its own).
inline ShadingMaterial blend_at(const ShadingMaterial& m, const BlendMaps& maps, float u_glass) {
  ShadingMaterial t = m;
  t.blend = false;
  const vec3 c = glm::clamp(m.base * maps.colour, vec3(0.f), vec3(1.f));
  const float metal = std::clamp(m.metallic * maps.metal, 0.f, 1.f);
  const float r = std::clamp(m.perceptual * maps.rough, 0.f, 1.f);
  const float glass = (1.f - metal) * std::clamp(m.glass * maps.transmission, 0.f, 1.f);
  t.alpha = r * r;
  if (u_glass < glass) {
    t.type = MaterialType::Glass;
    t.kt = c;
    set_glass_lobes(t);
    return t;
  }
  const float opaque = 1.f - glass;
  const float share = opaque > 0.f ? std::min(metal / opaque, 1.f) : 1.f;
  t.type = MaterialType::Plastic;
  t.kd = c * (1.f - m.spec) * (1.f - share);
  t.ks = vec3(m.spec * (1.f - share)) + c * share;
  t.kt = vec3(1.f);
  set_smooth_lobes(t);
  return t;
}

inline ShadingMaterial make_shading_material(const Material& m,
                                             const std::vector<Texture>& textures = {}) {
  ShadingMaterial s;
  s.type = m.type;
  s.colour_texture = material_texture(textures, m.colour_texture);
  s.emission_texture = material_texture(textures, m.emission_texture);
  if (s.colour_texture) s.colour_mean = s.colour_texture->mean();
  if (s.emission_texture) s.emission_mean = s.emission_texture->mean();
  s.emission = m.emission;
  s.two_sided = m.two_sided;
  const Reflectances r = reflectances(m);
  s.kd = r.kd;
  s.ks = r.ks;
  s.kt = r.kt;
  switch (m.type) {
    case MaterialType::Plastic:
    case MaterialType::Metal: {
      s.alpha = std::clamp(m.roughness, 0.f, 1.f);
      set_smooth_lobes(s);
      if (m.type == MaterialType::Plastic && m.blended()) {
        s.base = glm::clamp(m.colour, vec3(0.f), vec3(1.f));
        s.spec = std::clamp(m.specularity, 0.f, 1.f);
        s.metallic = std::clamp(m.metallic, 0.f, 1.f);
        s.glass = std::clamp(m.transmission, 0.f, 1.f);
        s.perceptual = std::sqrt(s.alpha);
        s.ior = m.ior;
        s.metal_rough_texture = material_texture(textures, m.metal_rough_texture);
        s.transmission_texture = material_texture(textures, m.transmission_texture);
        s.normal_texture = material_texture(textures, m.normal_texture);
        s.normal_scale = m.normal_scale;
        if (s.metal_rough_texture) s.metal_rough_mean = s.metal_rough_texture->mean();
        if (s.transmission_texture) s.transmission_mean = s.transmission_texture->mean();
        const float w_glass = (1.f - s.metallic) * s.glass;
        // Per hit when something varies (a map) or the glass share is neither none nor all;
        // otherwise the one material it always is.
        s.blend = s.colour_texture || s.metal_rough_texture || s.transmission_texture ||
                  s.normal_texture || (w_glass > 0.f && w_glass < 1.f);
        if (!s.blend && w_glass >= 1.f) s = blend_at(s, BlendMaps{}, 0.f);
      }
      break;
    }
    case MaterialType::Mirror:
      s.delta_spec = true;
      s.p_spec = 1.f;
      s.has_smooth = false;
      s.scatters = luminance(s.ks) > 0.f;
      break;
    case MaterialType::Glass:
      s.ior = m.ior;
      s.alpha = std::clamp(m.roughness, 0.f, 1.f);
      set_glass_lobes(s);
      break;
    case MaterialType::Light:
      s.scatters = false;
      s.has_smooth = false;
      break;
  }
  return s;
}

// `m` with its reflectances multiplied by a colour texture's value `tex` (linear RGB, in
// [0, 1]). The lobe probability follows the textured reflectances, so a dark texel of a plastic
// spends its samples on the specular lobe that still reflects; kd and ks keep the material's
// zero pattern (the texture multiplies colour), so the structural flags (lambertian, ggx,
// lobe_choice, has_smooth) stay valid. A black texel keeps the material's p_spec: nothing
// reflects there, and 0/0 would be NaN.
inline ShadingMaterial textured_material(const ShadingMaterial& m, const vec3& tex) {
  ShadingMaterial t = m;
  switch (m.type) {
    case MaterialType::Plastic:
    case MaterialType::Metal: {
      t.kd = m.kd * tex;
      if (m.type == MaterialType::Metal) t.ks = m.ks * tex;  // plastic's ks is white
      const float ld = luminance(t.kd), ls = luminance(t.ks);
      if (m.lobe_choice && ld + ls > 0.f) t.p_spec = ls / (ld + ls);
      break;
    }
    case MaterialType::Mirror:
      t.ks = m.ks * tex;
      break;
    case MaterialType::Glass:
      t.kt = m.kt * tex;
      break;
    case MaterialType::Light:
      break;
  }
  return t;
}

// --- GGX helpers (alpha > 0, local frame) ------------------------------------------------------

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
// Written with selects rather than branches, so the integrator's lane loops vectorise it.
inline vec2 square_to_disk(const vec2& u) {
  const float a = 2.f * u.x - 1.f, b = 2.f * u.y - 1.f;
  const bool wide = std::abs(a) > std::abs(b);
  // wide: phi = pi/4 (b/a). Otherwise phi = pi/2 - pi/4 (a/b), so cos phi = sin(pi/4 (a/b))
  // and sin phi = cos(pi/4 (a/b)). The signed radius r covers the other half of the disk.
  const float r = wide ? a : b;
  const float ratio = (wide ? b : a) / (r != 0.f ? r : 1.f);
  const vec2 sc = sincos_quarter((kPi / 4.f) * ratio);
  const float x = r * (wide ? sc.y : sc.x), y = r * (wide ? sc.x : sc.y);
  return {x, y};  // a = b = 0 gives r = 0: the centre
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

// Smith's Lambda for GGX at a direction with cosine cos_t to the normal.
inline float ggx_lambda(float cos_t, float alpha) {
  const float c2 = cos_t * cos_t;
  const float t2 = std::max(0.f, 1.f - c2) / std::max(c2, 1e-12f);
  return 0.5f * (-1.f + std::sqrt(1.f + alpha * alpha * t2));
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

// f * cos_i and the sampling density of plastic's and metal's non-delta lobes, without branches,
// in plain floats: the integrator evaluates it for 16 paths at once in vectorised loops, and
// bsdf_eval and bsdf_pdf below are this same code for one path (so the chi-square tests cover
// both). `spec`: the GGX lobe is present (alpha >= kDeltaAlpha and p_spec > 0).
struct SmoothLobesResult {
  float f[3];
  float pdf;
};

// kFresnel: the GGX lobe is rough glass's reflection, weighted (in f and in the density) by the
// dielectric Fresnel term F(wo . h) at eta, the lane's transmitted over incident index; lanes
// with eta 0 are not glass and keep F = 1.
template <bool kFresnel = false>
[[gnu::always_inline]] inline SmoothLobesResult smooth_lobes(const float kd[3], const float ks[3],
                                                             float alpha, float p_spec, bool spec,
                                                             float wox, float woy, float woz,
                                                             float wix, float wiy, float wiz,
                                                             float eta = 0.f) {
  const bool ok = (wiz > 0.f) & (woz > 0.f);  // & and ?: on values keep the code branch-free
  const float cd = wiz * kInvPi;
  // GGX terms; on lanes without the lobe (or with ok false) they may be NaN and are dropped.
  const float hx = wox + wix, hy = woy + wiy, hz = woz + wiz;
  const float h_len = std::sqrt(hx * hx + hy * hy + hz * hz);
  const float hz_unit = hz / h_len;
  const float a2 = alpha * alpha;
  const float dd = hz_unit * hz_unit * (a2 - 1.f) + 1.f;
  const float d = a2 / (kPi * dd * dd);
  // Smith Lambda(w) = (-1 + sqrt(1 + alpha^2 tan^2)) / 2, tan^2 = (1 - cos^2) / cos^2.
  const float co2 = woz * woz, ci2 = wiz * wiz;
  const float so2 = 1.f - co2 > 0.f ? 1.f - co2 : 0.f, si2 = 1.f - ci2 > 0.f ? 1.f - ci2 : 0.f;
  const float lo = 0.5f * (-1.f + std::sqrt(1.f + a2 * (so2 / co2)));
  const float li = 0.5f * (-1.f + std::sqrt(1.f + a2 * (si2 / ci2)));
  const float inv_4cos_o = 0.25f / woz;
  // Computed on every lane, then selected: a conditional division would be a branch.
  const float ggx_f = d / (1.f + lo + li) * inv_4cos_o;
  const float ggx_pdf = d / (1.f + lo) * inv_4cos_o;
  float fresnel = 1.f;
  if constexpr (kFresnel) {
    // fresnel_dielectric without branches; total internal reflection gives 1.
    const bool glass = eta > 0.f;
    const float e = glass ? eta : 1.5f;
    const float c = (wox * hx + woy * hy + woz * hz) / h_len;
    const float sin2_t = (1.f - c * c) / (e * e);
    const float cos_t = std::sqrt(sin2_t < 1.f ? 1.f - sin2_t : 0.f);
    const float r_par = (e * c - cos_t) / (e * c + cos_t);
    const float r_perp = (c - e * cos_t) / (c + e * cos_t);
    const float f = sin2_t >= 1.f ? 1.f : 0.5f * (r_par * r_par + r_perp * r_perp);
    fresnel = glass ? f : 1.f;
  }
  const float spec_f = spec ? fresnel * ggx_f : 0.f;
  const float spec_pdf = spec ? fresnel * ggx_pdf : 0.f;
  SmoothLobesResult r;
  for (int c = 0; c < 3; ++c) r.f[c] = ok ? kd[c] * cd + ks[c] * spec_f : 0.f;
  r.pdf = ok ? (1.f - p_spec) * cd + p_spec * spec_pdf : 0.f;
  return r;
}

// `front`: wo is on the geometric front (glass: outside), which sets rough glass's eta.
inline SmoothLobesResult smooth_lobes(const ShadingMaterial& m, const vec3& wo, const vec3& wi,
                                      bool front = true) {
  const float kd[3] = {m.kd.r, m.kd.g, m.kd.b}, ks[3] = {m.ks.r, m.ks.g, m.ks.b};
  if (m.type == MaterialType::Glass)
    return smooth_lobes<true>(kd, ks, m.alpha, m.p_spec, m.ggx, wo.x, wo.y, wo.z, wi.x, wi.y,
                              wi.z, front ? m.ior : 1.f / m.ior);
  return smooth_lobes(kd, ks, m.alpha, m.p_spec, m.ggx, wo.x, wo.y, wo.z, wi.x, wi.y, wi.z);
}

// Whether light sampling evaluates the material: plastic, metal, and rough glass's reflection.
inline bool has_smooth_eval(const ShadingMaterial& m) {
  return m.type == MaterialType::Plastic || m.type == MaterialType::Metal ||
         (m.type == MaterialType::Glass && m.ggx);
}

// f * cos_i for the non-delta lobes (rough glass: its reflection; its refraction is sampled
// only, and reported as delta).
inline vec3 bsdf_eval(const ShadingMaterial& m, const vec3& wo, const vec3& wi, bool front = true) {
  if (!has_smooth_eval(m)) return vec3(0.f);
  const SmoothLobesResult r = smooth_lobes(m, wo, wi, front);
  return {r.f[0], r.f[1], r.f[2]};
}

inline float bsdf_pdf(const ShadingMaterial& m, const vec3& wo, const vec3& wi, bool front = true) {
  if (!has_smooth_eval(m)) return 0.f;
  return smooth_lobes(m, wo, wi, front).pdf;
}

// A rough dielectric (Walter et al. 2007): a microfacet normal h from the visible normals of wo,
// then reflection with probability F(wo . h), else refraction through h. With h drawn from
// D_wo(h) = G1(wo) D(h) (wo . h) / cos_o, f cos_i / pdf is G2(wo, wi) / G1(wo) for both
// branches (Heitz 2018, section 2), times the tint and the (1 / eta)^2 radiance compression
// for refraction. A reflection has the density F D G1(wo) / (4 cos_o), which smooth_lobes'
// kFresnel also gives, so it is weighed against light sampling; a refraction is reported as
// delta: light sampling reaches only the side wo is on, so the emitters a refracted ray finds
// count fully, as after smooth glass.
inline bool rough_dielectric_sample(const ShadingMaterial& m, const vec3& wo, bool front,
                                    const vec2& u, float u_lobe, BsdfSample* s) {
  const float eta = front ? m.ior : 1.f / m.ior;  // transmitted over incident
  const vec3 h = ggx_sample_vndf(wo, m.alpha, u);
  const float cos_oh = glm::dot(wo, h);
  if (!(cos_oh > 0.f)) return false;
  const float f = fresnel_dielectric(cos_oh, eta);
  s->pdf = 0.f;
  s->delta = true;
  const float lo = ggx_lambda(wo.z, m.alpha);
  if (u_lobe < f) {
    s->wi = glm::reflect(-wo, h);
    if (!(s->wi.z > 0.f)) return false;
    s->weight = vec3((1.f + lo) / (1.f + lo + ggx_lambda(s->wi.z, m.alpha)));
    s->delta = false;
    s->pdf = smooth_lobes(m, wo, s->wi, front).pdf;
    if (!(s->pdf > 0.f)) return false;
    return true;
  }
  const float sin2_t = (1.f - cos_oh * cos_oh) / (eta * eta);
  if (sin2_t >= 1.f) return false;  // F is 1 there: not reached
  const float cos_t = std::sqrt(1.f - sin2_t);
  s->wi = glm::normalize(-wo / eta + (cos_oh / eta - cos_t) * h);
  if (!(s->wi.z < 0.f)) return false;
  const float g = (1.f + lo) / (1.f + lo + ggx_lambda(-s->wi.z, m.alpha));
  s->weight = m.kt * (g / (eta * eta));
  return true;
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
      if (!m.delta_spec) return rough_dielectric_sample(m, wo, front, u, u_lobe, s);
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
