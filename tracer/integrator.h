// The per-sample path tracer: unidirectional paths with next-event estimation to emissive
// triangles and punctual lights, BSDF sampling, both combined by the power heuristic (Veach
// 1997), and Russian roulette. No allocation, logging or virtual calls in here: this is the hot
// path.
//
// Punctual lights are delta lights: only next-event estimation reaches them (MIS weight 1), so
// with LightSampling::kBsdfOnly they are invisible, and a path whose vertices are all ideally
// specular (mirror, glass, smooth metal) cannot carry their light: no caustics from a point
// light in a unidirectional tracer.
//
// Depth counts scattering events: with max_depth D a path carries light that scattered at most D
// times, so a white furnace of albedo a gives Le (1 - a^(D+1)) / (1 - a).
#pragma once

#include <embree3/rtcore.h>

#include <cstring>
#include <vector>

#include "core/scene.h"
#include "tracer/bsdf.h"
#include "tracer/lights.h"
#include "tracer/sampler.h"
#include "tracer/tracer.h"

namespace sel {

// What a material's alpha mask does to a ray, decided once per material (tracer.cpp).
struct AlphaMaterial {
  enum Kind : uint8_t { kOpaque, kHidden, kTextured } kind = kOpaque;
  // kTextured: the colour texture, its factor and cutoff; on a mesh without uvs the texture's
  // mean alpha decides for the whole material (as its mean colour stands in for the colour).
  const Texture* texture = nullptr;
  float alpha = 1.f;
  float cutoff = -1.f;
  bool opaque_without_uvs = true;
  // BLEND (Material::alpha_blend): the surface is there with probability alpha (x the texture's
  // alpha, or its mean without uvs), decided by a hash of the ray and the triangle.
  bool coverage = false;
  float mean_alpha = 1.f;  // the texture's mean alpha (1 without a texture)
};

// Per-object data the shading code reads after a hit.
struct ObjectGeometry {
  const vec3* positions = nullptr;  // world space (static) or object space (instanced)
  const vec3* normals = nullptr;    // shading normals, same space, or null
  const glm::uvec3* triangles = nullptr;
  const uint32_t* material = nullptr;
  const vec2* uvs = nullptr;  // one per position, or null (textures then use their mean)
  // One per position, or null: Mesh::tangents, in world space for static objects (handedness
  // flipped where the transform mirrors), object space for instanced ones.
  const glm::vec4* tangents = nullptr;
  std::vector<glm::vec4> world_tangents;
  bool instanced = false;
  mat4 to_world{1.f};
  mat3 normal_to_world{1.f};
  mat3 abs_linear{1.f};               // |to_world|'s 3x3 part, for error bounds (set_frame)
  vec3 abs_translate{0.f};            // |to_world|'s translation
  std::vector<vec3> world_positions;  // storage for static objects
  std::vector<vec3> world_normals;
  std::vector<vec3> face_normals;  // unit geometric normal per triangle (static objects)
  RTCScene child = nullptr;
  RTCGeometry instance = nullptr;
  uint32_t instance_id = RTC_INVALID_GEOMETRY_ID;
  bool enabled = true;  // the instance is in the scene this frame (set_frame)
  // Instanced: to_world mirrors this frame (set_frame), which flips a tangent frame's
  // handedness; static objects have it folded into world_tangents.
  bool mirrored = false;
  // Per scene material, when some triangle of this object is masked (its Embree geometry then
  // has the alpha filters, with this object as user data); null for the others.
  const AlphaMaterial* alpha = nullptr;
};

// The uv at Embree's barycentrics (u, v) of triangle `prim` (the object must have uvs).
inline vec2 uv_at(const ObjectGeometry& og, uint32_t prim, float u, float v) {
  const glm::uvec3 t = og.triangles[prim];
  return (1.f - u - v) * og.uvs[t.x] + u * og.uvs[t.y] + v * og.uvs[t.z];
}

// Whether the surface is there at barycentrics (u, v) of triangle `prim`: the one test of
// Material::alpha_cutoff, called from the intersection filters. `chance` (uniform in [0, 1),
// fixed by the ray and the triangle) decides a BLEND surface's coverage.
inline bool alpha_passes(const ObjectGeometry& og, uint32_t prim, float u, float v, float chance) {
  const AlphaMaterial& a = og.alpha[og.material[prim]];
  if (a.coverage) {
    const float alpha = a.alpha * (!a.texture ? 1.f
                                   : og.uvs   ? a.texture->sample_alpha(uv_at(og, prim, u, v))
                                              : a.mean_alpha);
    return chance < alpha;
  }
  if (a.kind != AlphaMaterial::kTextured) return a.kind == AlphaMaterial::kOpaque;
  if (!og.uvs) return a.opaque_without_uvs;
  return a.alpha * a.texture->sample_alpha(uv_at(og, prim, u, v)) >= a.cutoff;
}

struct Tracer::Impl {
  const Scene* scene = nullptr;
  RTCScene top = nullptr;
  std::vector<ObjectGeometry> objects;
  std::vector<int32_t> geom_object;  // top-level geometry id -> object
  std::vector<ShadingMaterial> materials;
  LightTable lights;
  vec3 background{0.f};
  Camera camera;
  uint32_t frame = 0;
  float offset_abs = 1e-12f;            // smallest ray offset, from the scene's extent (tiny)
  bool coherent_camera_packets = true;  // false when the scene has instances (see trace_pixel)
  bool colour_textures = false;         // some material has a colour texture or is a blend
  bool rough_glass = false;             // some material may be rough glass at a hit
  std::vector<AlphaMaterial> alpha;     // per scene material (ObjectGeometry::alpha)
  double build_s = 0;
};

struct PathCounters {
  uint64_t camera_rays = 0;
  uint64_t extension_rays = 0;
  uint64_t shadow_rays = 0;
  uint64_t nonfinite_samples = 0;
  uint64_t nonfinite_pixels = 0;          // pixels that lost at least one sample
  uint64_t first_nonfinite = UINT64_MAX;  // lowest y * width + x among them
};

struct SurfaceHit {
  vec3 p;    // world position (from barycentrics: more accurate than o + t d)
  vec3 err;  // per-component bound on p's rounding error (see point_error)
  vec3 ng;   // unit geometric normal, front side (counter-clockwise winding)
  vec3 ns;   // unit shading normal, same hemisphere as ng
  uint32_t object;
  uint32_t prim;
  uint32_t material;
};

// What a ray hit, whether it came from a single ray or a packet lane.
struct HitRecord {
  uint32_t geom_id;
  uint32_t inst_id;
  uint32_t prim_id;
  float u, v;
  float t;
};

// Per component, a bound on the rounding error of the point w a + u b + v c on a triangle:
// pbrt's gamma(7) (|w a| + |u b| + |v c|) <= gamma(7) max(|a|, |b|, |c|), doubled for Embree's
// own intersection arithmetic on the same coordinates. Per component, so a plane whose vertices
// share an exact coordinate (a floor at y = 0) is offset by almost nothing along it, however
// large it is.
constexpr float kPointError = 16.f * 0x1p-24f;
inline vec3 point_error(const vec3& a, const vec3& b, const vec3& c) {
  // std::abs and std::max per component: glm::abs compiles to compares and branches here.
  vec3 e;
  for (int i = 0; i < 3; ++i)
    e[i] = kPointError * std::max(std::max(std::abs(a[i]), std::abs(b[i])), std::abs(c[i]));
  return e;
}

[[gnu::always_inline]] inline SurfaceHit surface_hit(const Tracer::Impl& im, const HitRecord& rh) {
  SurfaceHit h;
  const uint32_t top_id = rh.inst_id != RTC_INVALID_GEOMETRY_ID ? rh.inst_id : rh.geom_id;
  h.object = uint32_t(im.geom_object[top_id]);
  h.prim = rh.prim_id;
  const ObjectGeometry& og = im.objects[h.object];
  const glm::uvec3 t = og.triangles[h.prim];
  const vec3 a = og.positions[t.x], b = og.positions[t.y], c = og.positions[t.z];
  const float u = rh.u, v = rh.v, w = 1.f - u - v;
  h.p = w * a + u * b + v * c;
  h.err = point_error(a, b, c);
  h.material = og.material[h.prim];
  if (!og.instanced) {
    // Static geometry: the unit face normal was computed once, at build.
    h.ng = og.face_normals[h.prim];
    if (!og.normals) {
      h.ns = h.ng;
      return h;
    }
  } else {
    h.p = vec3(og.to_world * vec4(h.p, 1.f));
    // The object-space bound carried through |M| (doubled), plus the transform's own rounding.
    const vec3 abs_p(std::abs(h.p.x), std::abs(h.p.y), std::abs(h.p.z));
    h.err = 2.f * (og.abs_linear * h.err) + kPointError * (og.abs_translate + abs_p);
    h.ng = glm::normalize(og.normal_to_world * glm::cross(b - a, c - a));
    if (!og.normals) {
      h.ns = h.ng;
      return h;
    }
  }
  vec3 ns = w * og.normals[t.x] + u * og.normals[t.y] + v * og.normals[t.z];
  if (og.instanced) ns = og.normal_to_world * ns;
  ns = glm::normalize(ns);
  h.ns = glm::dot(ns, h.ng) < 0.f ? -ns : ns;  // mesh normals opposing the winding: trust winding
  if (!is_finite(h.ns)) h.ns = h.ng;
  return h;
}

// A texture at a hit's barycentrics (Embree's u, v), or `mean` where the mesh has no uvs.
inline vec3 texture_at(const Texture& tex, const vec3& mean, const ObjectGeometry& og,
                       uint32_t prim, float u, float v) {
  if (!og.uvs) return mean;
  return tex.sample(uv_at(og, prim, u, v));
}

inline void init_ray(RTCRay& r, const vec3& o, const vec3& d, float tfar) {
  r.org_x = o.x;
  r.org_y = o.y;
  r.org_z = o.z;
  r.tnear = 0.f;
  r.dir_x = d.x;
  r.dir_y = d.y;
  r.dir_z = d.z;
  r.time = 0.f;
  r.tfar = tfar;
  r.mask = 0xffffffffU;
  r.id = 0;
  r.flags = 0;
}

inline float power_heuristic(float pa, float pb) {
  const float a = pa * pa, b = pb * pb;
  return a / (a + b);
}

// A lane's rough-glass index for smooth_lobes' Fresnel term: transmitted over incident, as seen
// from the side the ray arrived on (`front`); 0 for every other material.
inline float rough_glass_eta(const ShadingMaterial& m, bool front) {
  return m.type == MaterialType::Glass && m.ggx ? (front ? m.ior : 1.f / m.ior) : 0.f;
}

// The reflectance a feature buffer records for a material: what it reflects in all, diffuse
// and specular (or transmitted, for glass), clamped to 1 per channel.
inline vec3 material_albedo(const ShadingMaterial& m) {
  switch (m.type) {
    case MaterialType::Glass:
      return glm::min(m.kt, vec3(1.f));
    case MaterialType::Light:
      return vec3(0.f);
    default:
      return glm::min(m.kd + m.ks, vec3(1.f));
  }
}

// Russian roulette starts after this many scattering events: the first bounces carry most of the
// image's light and are never cut short.
constexpr int kRouletteStartDepth = 2;

// The paths of one pixel advance in lockstep, one vertex at a time, as 16 lanes of
// structure-of-arrays state. Their rays go to Embree as 16-wide packets: a pixel's camera rays
// and the shadow rays from its first hits are coherent and trace faster that way (Cornell
// 900x900x16: 3.55 s with single rays, 3.06 s with packets). The shading is split into stages:
// what depends on the material's type (hit lookup, emission, BSDF sampling) runs lane by lane;
// the rest (frames, sampler, light sampling, BSDF evaluation, ray set-up) is plain arithmetic in
// loops over all 16 lanes, which the compiler vectorises. Lanes that are not in use compute
// harmless values that are never read. Below kMinPacket live rays single rays are used.
constexpr int kLanes = 16;
constexpr int kMinPacket = 4;

struct alignas(64) Lanes {
  // Path state.
  float rad[3][kLanes];
  float beta[3][kLanes];
  float prev_pdf[kLanes];
  int specular[kLanes];  // camera ray or delta bounce: emitters count fully
  int active[kLanes];
  uint32_t index[kLanes];       // sample index within the pixel
  uint32_t index_rev[kLanes];   // reverse_bits(index & 255), for the sampler
  uint32_t pixel_seed[kLanes];  // the lane's pixel's PixelDims seed
  uint32_t pixel[kLanes];       // the lane's pixel, as trace_tile numbers them
  // The next ray of each path, and what it hit.
  RTCRayHit16 ray;
  // The current vertex, on the side the ray arrived from.
  float p[3][kLanes];
  float err[3][kLanes];  // per-component rounding bound of p
  float ng[3][kLanes];
  float ns[3][kLanes];
  int front[kLanes];
  int scatter[kLanes];  // the path goes on from this vertex
  uint32_t material[kLanes];
  // Material parameters of the smooth lobes, gathered per lane.
  float kd[3][kLanes];
  float ks[3][kLanes];
  float alpha[kLanes];
  float p_spec[kLanes];
  int ggx[kLanes];
  int nee[kLanes];      // next-event estimation at this vertex
  int lobe[kLanes];     // the material picks a lobe with a random number
  int lambert[kLanes];  // plastic or metal without specular lobe: sampled in the vector loop
  float eta[kLanes];    // rough glass: transmitted over incident index (its Fresnel); else 0
  // Lanes on a colour-textured or blended surface (own set) sample their BSDF from their own
  // copy of the material, worked out at the hit (the others read im.materials).
  ShadingMaterial lane_material[kLanes];
  int own[kLanes];
  // Shading frame (t, b, n) and wo in it.
  float ft[3][kLanes], fb[3][kLanes], fn[3][kLanes];
  float wo[3][kLanes];
  // Random numbers of this vertex.
  float u_light[2][kLanes];
  float u_bsdf[2][kLanes];
  float u_lobe[kLanes];
  float u_rr[kLanes];
  // Next-event estimation.
  RTCRay16 shadow;
  float contribution[3][kLanes];
  int pending[kLanes];
  // Feature buffers (Tracer::PixelFeatures), when asked for: open until the path's first
  // non-delta vertex; f_now marks the lanes that took theirs at this vertex (their albedo is
  // textured in apply_hit_materials).
  int f_open[kLanes];
  int f_now[kLanes];
  float f_albedo[3][kLanes];
  float f_normal[3][kLanes];
  float f_depth[kLanes];
  float f_path[kLanes];  // the path's length so far
  float f_emit[3][kLanes];
};

// Lane k of a packet: a ray from (ox, oy, oz) along the unit direction, up to tfar.
inline void set_lane_ray(RTCRay16& r, int k, float ox, float oy, float oz, float dx, float dy,
                         float dz, float tfar) {
  r.org_x[k] = ox, r.org_y[k] = oy, r.org_z[k] = oz;
  r.dir_x[k] = dx, r.dir_y[k] = dy, r.dir_z[k] = dz;
  r.tnear[k] = 0.f;
  r.tfar[k] = tfar;
  r.time[k] = 0.f;
  r.mask[k] = 0xffffffffU;
  r.id[k] = uint32_t(k);
  r.flags[k] = 0;
}

// Embree's packet kernels read every lane; masked ones get a harmless empty ray.
inline void disable_lane(RTCRay16& r, int k) {
  r.org_x[k] = r.org_y[k] = r.org_z[k] = 0.f;
  r.dir_x[k] = r.dir_y[k] = 0.f;
  r.dir_z[k] = 1.f;
  r.tnear[k] = 0.f;
  r.tfar[k] = -INFINITY;
}

inline void trace_lanes(const Tracer::Impl& im, Lanes& L, int lanes, RTCIntersectContext& ctx) {
  RTCRay16& r = L.ray.ray;
  RTCHit16& h = L.ray.hit;
  int live = 0;
  for (int k = 0; k < kLanes; ++k) {
    L.active[k] = L.active[k] && k < lanes;
    live += L.active[k];
    h.geomID[k] = RTC_INVALID_GEOMETRY_ID;
    h.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
  }
  if (live >= kMinPacket) {
    alignas(64) int valid[kLanes];
    for (int k = 0; k < kLanes; ++k) {
      valid[k] = L.active[k] ? -1 : 0;
      if (!L.active[k]) disable_lane(r, k);
    }
    rtcIntersect16(valid, im.top, &ctx, &L.ray);
    return;
  }
  for (int k = 0; k < lanes; ++k) {
    if (!L.active[k]) continue;
    RTCRayHit rh;
    init_ray(rh.ray, {r.org_x[k], r.org_y[k], r.org_z[k]}, {r.dir_x[k], r.dir_y[k], r.dir_z[k]},
             INFINITY);
    rh.ray.tnear = r.tnear[k];  // a camera ray's near plane
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(im.top, &ctx, &rh);
    h.geomID[k] = rh.hit.geomID;
    h.instID[0][k] = rh.hit.instID[0];
    h.primID[k] = rh.hit.primID;
    h.u[k] = rh.hit.u;
    h.v[k] = rh.hit.v;
    r.tfar[k] = rh.ray.tfar;
  }
}

// Adds each unblocked shadow ray's contribution to its path.
inline void resolve_shadows(const Tracer::Impl& im, Lanes& L, RTCIntersectContext& ctx) {
  RTCRay16& r = L.shadow;
  int live = 0;
  for (int k = 0; k < kLanes; ++k) live += L.pending[k];
  if (live == 0) return;
  if (live >= kMinPacket) {
    alignas(64) int valid[kLanes];
    for (int k = 0; k < kLanes; ++k) {
      valid[k] = L.pending[k] ? -1 : 0;
      if (!L.pending[k]) disable_lane(r, k);
    }
    rtcOccluded16(valid, im.top, &ctx, &r);
  } else {
    for (int k = 0; k < kLanes; ++k) {
      if (!L.pending[k]) continue;
      RTCRay one;
      init_ray(one, {r.org_x[k], r.org_y[k], r.org_z[k]}, {r.dir_x[k], r.dir_y[k], r.dir_z[k]},
               r.tfar[k]);
      rtcOccluded1(im.top, &ctx, &one);
      r.tfar[k] = one.tfar;
    }
  }
  for (int k = 0; k < kLanes; ++k) {
    const int lit = L.pending[k] & int(r.tfar[k] >= 0.f);  // Embree sets -inf when blocked
    L.rad[0][k] += lit ? L.contribution[0][k] : 0.f;
    L.rad[1][k] += lit ? L.contribution[1][k] : 0.f;
    L.rad[2][k] += lit ? L.contribution[2][k] : 0.f;
  }
}

// The shading normal at a hit of a normal-mapped material: the map's tangent-space normal
// (2 texel - 1, x and y times the scale) in the frame (T, w N x T, N) of the interpolated
// tangent and normal, on the side of `ns` (the interpolated normal, flipped to the side the ray
// arrived from, `side`). Unchanged where the mesh has no tangents or the result is degenerate.
inline vec3 mapped_normal(const ShadingMaterial& m, const ObjectGeometry& og, uint32_t prim,
                          float u, float v, const vec3& ns, float side) {
  if (!og.tangents || !og.uvs) return ns;
  const glm::uvec3 tri = og.triangles[prim];
  const float w = 1.f - u - v;
  const glm::vec4 t4 = w * og.tangents[tri.x] + u * og.tangents[tri.y] + v * og.tangents[tri.z];
  vec3 t(t4);
  float hand = og.tangents[tri.x].w < 0.f ? -1.f : 1.f;
  if (og.instanced) {
    t = mat3(og.to_world) * t;
    if (og.mirrored) hand = -hand;
  }
  const vec3 n = side * ns;  // the interpolated normal's own orientation
  t -= n * glm::dot(n, t);
  const float tl = glm::length(t);
  if (!(tl > 1e-12f)) return ns;
  t /= tl;
  const vec3 b = hand * glm::cross(n, t);
  vec3 c = m.normal_texture->sample(uv_at(og, prim, u, v)) * 2.f - 1.f;
  c.x *= m.normal_scale;
  c.y *= m.normal_scale;
  const vec3 mapped = c.x * t + c.y * b + c.z * n;
  const float ml = glm::length(mapped);
  if (!(ml > 1e-12f) || !std::isfinite(ml)) return ns;
  return side * (mapped / ml);
}

// The lanes that scatter on colour-textured or blended materials: their own copy of the
// material at the hit (for bsdf_sample in stage_bounce), its reflectances and lobe flags, and a
// normal map's shading normal.
[[gnu::noinline]] inline void apply_hit_materials(const Tracer::Impl& im, Lanes& L, int depth) {
  const RTCHit16& h = L.ray.hit;
  for (int k = 0; k < kLanes; ++k) {
    if (!L.scatter[k]) continue;
    const ShadingMaterial& m = im.materials[L.material[k]];
    if (!m.colour_texture && !m.blend) continue;
    const uint32_t top_id =
        h.instID[0][k] != RTC_INVALID_GEOMETRY_ID ? h.instID[0][k] : h.geomID[k];
    const ObjectGeometry& og = im.objects[size_t(im.geom_object[top_id])];
    const uint32_t prim = h.primID[k];
    const float u = h.u[k], v = h.v[k];
    L.own[k] = true;
    if (!m.blend) {
      const vec3 tex = texture_at(*m.colour_texture, m.colour_mean, og, prim, u, v);
      L.lane_material[k] = textured_material(m, tex);
    } else {
      BlendMaps maps;
      if (m.colour_texture) maps.colour = texture_at(*m.colour_texture, m.colour_mean, og, prim, u, v);
      if (m.metal_rough_texture) {
        const vec3 mr = texture_at(*m.metal_rough_texture, m.metal_rough_mean, og, prim, u, v);
        maps.rough = mr.g;
        maps.metal = mr.b;
      }
      if (m.transmission_texture)
        maps.transmission =
            texture_at(*m.transmission_texture, m.transmission_mean, og, prim, u, v).r;
      // The part of the blend this path takes here: a number of its own for each vertex, from
      // the pixel's seed and the sample's index (apart from the sampler's dimensions).
      const uint32_t seed = hash_combine(L.pixel_seed[k], 0x80000000u + uint32_t(depth));
      const float u_glass = u32_to_unit_float(hash_u32(seed ^ (L.index[k] * 0x9e3779b9U)));
      L.lane_material[k] = blend_at(m, maps, u_glass);
      if (m.normal_texture) {
        const float side = L.front[k] ? 1.f : -1.f;
        const vec3 ns(L.ns[0][k], L.ns[1][k], L.ns[2][k]);
        const vec3 n = mapped_normal(m, og, prim, u, v, ns, side);
        for (int c = 0; c < 3; ++c) L.ns[c][k] = n[c];
        if (L.f_now[k])
          for (int c = 0; c < 3; ++c) L.f_normal[c][k] = n[c];
      }
    }
    const ShadingMaterial& t = L.lane_material[k];
    for (int c = 0; c < 3; ++c) {
      L.kd[c][k] = t.kd[c];
      L.ks[c][k] = t.ks[c];
    }
    L.p_spec[k] = t.p_spec;
    L.alpha[k] = t.alpha;
    L.ggx[k] = t.ggx;
    L.nee[k] = L.nee[k] && t.has_smooth;  // stage_hits set it from nee && the base's has_smooth
    L.lobe[k] = t.lobe_choice;
    L.lambert[k] = t.lambertian;
    L.eta[k] = rough_glass_eta(t, L.front[k]);
    if (L.f_now[k]) {
      const vec3 a = material_albedo(t);
      for (int c = 0; c < 3; ++c) L.f_albedo[c][k] = L.beta[c][k] * a[c];
      L.f_open[k] = t.scatters && !t.has_smooth;
    }
  }
}

// A lane's features at this vertex (the hit, or the background when hit is null): final unless
// the surface is ideally specular, in which case they stand until a later vertex replaces them
// (or the path ends there).
inline void take_features(Lanes& L, int k, const SurfaceHit* hit, const ShadingMaterial* m,
                          float side, float t) {
  L.f_path[k] += t;
  // The background and surfaces that only emit scatter nothing: albedo 0, so that a pixel
  // half on a floor and half on the sky has half the floor's albedo, as it has half its
  // scattered light (their emitted light is recorded apart, in f_emit).
  if (!hit) {
    for (int c = 0; c < 3; ++c) L.f_albedo[c][k] = 0.f;
    L.f_open[k] = false;
    return;
  }
  const vec3 a = m->scatters ? material_albedo(*m) : vec3(0.f);
  for (int c = 0; c < 3; ++c) {
    L.f_albedo[c][k] = L.beta[c][k] * a[c];
    L.f_normal[c][k] = side * hit->ns[c];
  }
  L.f_depth[k] = L.f_path[k];
  L.f_now[k] = true;
  L.f_open[k] = m->scatters && !m->has_smooth;  // a delta surface: look through it
}

// Lane by lane: the hit point, emission (with its MIS weight) and the material's parameters.
inline void stage_hits(const Tracer::Impl& im, const TraceOptions& options, bool nee, int depth,
                       Lanes& L, int lanes, bool features) {
  const RTCRay16& r = L.ray.ray;
  const RTCHit16& h = L.ray.hit;
  for (int k = 0; k < kLanes; ++k) {
    L.scatter[k] = false;
    L.nee[k] = false;
    L.lobe[k] = false;
    L.lambert[k] = false;
    L.material[k] = 0;
    L.own[k] = false;
    L.f_now[k] = false;
    if (k >= lanes || !L.active[k]) continue;
    if (h.geomID[k] == RTC_INVALID_GEOMETRY_ID) {
      for (int c = 0; c < 3; ++c) L.rad[c][k] += L.beta[c][k] * im.background[c];
      L.active[k] = false;
      if (features && L.f_open[k]) {
        take_features(L, k, nullptr, nullptr, 1.f, 0.f);
        for (int c = 0; c < 3; ++c) L.f_emit[c][k] = L.rad[c][k];
      }
      continue;
    }
    const SurfaceHit hit =
        surface_hit(im, {h.geomID[k], h.instID[0][k], h.primID[k], h.u[k], h.v[k], r.tfar[k]});
    const ShadingMaterial& m = im.materials[hit.material];
    const vec3 wo(-r.dir_x[k], -r.dir_y[k], -r.dir_z[k]);
    const float cos_front = glm::dot(hit.ng, wo);
    const bool front = cos_front > 0.f;
    if (features && L.f_open[k]) take_features(L, k, &hit, &m, front ? 1.f : -1.f, r.tfar[k]);
    if ((front || m.two_sided) &&
        (m.emission.r > 0.f || m.emission.g > 0.f || m.emission.b > 0.f)) {
      vec3 le = m.emission;
      if (m.emission_texture)
        le *= texture_at(*m.emission_texture, m.emission_mean, im.objects[hit.object], hit.prim,
                         h.u[k], h.v[k]);
      float w = 1.f;
      if (nee && !L.specular[k]) {
        const int32_t li = im.lights.light_of(hit.object, hit.prim);
        if (li >= 0) {
          const TableLight& l = im.lights.light(uint32_t(li));
          const float t = r.tfar[k];
          const float light_pdf =
              im.lights.select_pdf(uint32_t(li)) * t * t / (std::abs(cos_front) * l.area);
          w = power_heuristic(L.prev_pdf[k], light_pdf);
        }
      }
      for (int c = 0; c < 3; ++c) L.rad[c][k] += L.beta[c][k] * le[c] * w;
    }
    if (L.f_now[k])
      for (int c = 0; c < 3; ++c) L.f_emit[c][k] = L.rad[c][k];
    if (depth >= options.max_depth || !m.scatters) {
      L.active[k] = false;
      continue;
    }
    // Shade on the side the ray arrived from; every surface reflects from both faces.
    const float side = front ? 1.f : -1.f;
    for (int c = 0; c < 3; ++c) {
      L.p[c][k] = hit.p[c];
      L.err[c][k] = hit.err[c];
      L.ng[c][k] = side * hit.ng[c];
      L.ns[c][k] = side * hit.ns[c];
      L.kd[c][k] = m.kd[c];
      L.ks[c][k] = m.ks[c];
    }
    L.front[k] = front;
    L.material[k] = hit.material;
    L.alpha[k] = m.alpha;
    L.p_spec[k] = m.p_spec;
    L.ggx[k] = m.ggx;
    // A blend's part is picked per hit (apply_hit_materials), which clears this where it is
    // glass.
    L.nee[k] = nee && (m.has_smooth || m.blend);
    L.lobe[k] = m.lobe_choice;
    L.lambert[k] = m.lambertian;
    L.eta[k] = rough_glass_eta(m, front);
    L.scatter[k] = true;
  }
  // Colour textures and blends in a pass of their own, so that scenes without them run the
  // loop above unchanged.
  if (im.colour_textures) apply_hit_materials(im, L, depth);
  // Lanes that do not scatter get a well-formed vertex, so the vector stages compute on numbers.
  for (int k = 0; k < kLanes; ++k) {
    if (L.scatter[k]) continue;
    for (int c = 0; c < 3; ++c) {
      L.p[c][k] = L.ng[c][k] = L.ns[c][k] = c == 2 ? 1.f : 0.f;
      L.err[c][k] = 0.f;
      L.kd[c][k] = L.ks[c][k] = 0.f;
    }
    L.alpha[k] = 1.f;
    L.p_spec[k] = 0.f;
    L.ggx[k] = false;
    L.eta[k] = 0.f;
  }
}

// Branchless orthonormal basis around n (Duff et al. 2017), as LocalFrame.
inline void frame_lane(float nx, float ny, float nz, float* t, float* b) {
  const float sign = std::copysign(1.f, nz);
  const float a = -1.f / (sign + nz);
  const float bb = nx * ny * a;
  t[0] = 1.f + sign * nx * nx * a;
  t[1] = sign * bb;
  t[2] = -sign * nx;
  b[0] = bb;
  b[1] = sign + ny * ny * a;
  b[2] = -ny;
}

// All lanes: the shading frame (the geometric one where the shading normal turns away from the
// viewer) and wo in it.
inline void stage_frames(Lanes& L) {
  const RTCRay16& r = L.ray.ray;
  for (int k = 0; k < kLanes; ++k) {
    const float wx = -r.dir_x[k], wy = -r.dir_y[k], wz = -r.dir_z[k];
    float t[3], b[3];
    frame_lane(L.ns[0][k], L.ns[1][k], L.ns[2][k], t, b);
    const float woz = wx * L.ns[0][k] + wy * L.ns[1][k] + wz * L.ns[2][k];
    const bool geo = woz <= 1e-6f;
    const float nx = geo ? L.ng[0][k] : L.ns[0][k];
    const float ny = geo ? L.ng[1][k] : L.ns[1][k];
    const float nz = geo ? L.ng[2][k] : L.ns[2][k];
    frame_lane(nx, ny, nz, t, b);
    L.ft[0][k] = t[0], L.ft[1][k] = t[1], L.ft[2][k] = t[2];
    L.fb[0][k] = b[0], L.fb[1][k] = b[1], L.fb[2][k] = b[2];
    L.fn[0][k] = nx, L.fn[1][k] = ny, L.fn[2][k] = nz;
    L.wo[0][k] = wx * t[0] + wy * t[1] + wz * t[2];
    L.wo[1][k] = wx * b[0] + wy * b[1] + wz * b[2];
    L.wo[2][k] = wx * nx + wy * ny + wz * nz;
  }
}

// The vertex's random numbers, each stream only when some lane uses it.
// The vertex's pattern seeds (slots 0-3: light, BSDF, lobe, roulette), each lane's from its own
// pixel's dimensions: lanes may belong to different pixels.
inline void stage_samples(Lanes& L, int depth, bool light, bool lobe, bool rr) {
  alignas(64) uint32_t seeds[kLanes];
  const auto fill = [&](uint32_t slot) {
    const uint32_t dim = PixelDims::vertex_dim(depth, slot);
    for (int k = 0; k < kLanes; ++k) seeds[k] = hash_combine(L.pixel_seed[k], dim);
  };
  if (light) {
    fill(0);
    sobol_2d_lanes_seeded(L.index_rev, seeds, kLanes, L.u_light[0], L.u_light[1]);
  }
  fill(1);
  sobol_2d_lanes_seeded(L.index_rev, seeds, kLanes, L.u_bsdf[0], L.u_bsdf[1]);
  if (lobe) {
    fill(2);
    unstratified_lanes_seeded(L.index, seeds, kLanes, L.u_lobe);
  }
  if (rr) {
    fill(3);
    unstratified_lanes_seeded(L.index, seeds, kLanes, L.u_rr);
  }
}

// Moves p off its surface along the geometric normal n (pointing to the side the new ray
// leaves on) by more than the error of the computed point: d = dot(|n|, err) + offset_abs, with
// err the per-component bound of point_error (as pbrt-v4's OffsetRayOrigin). Before, the offset
// was 256 ulps of |p| (Waechter and Binder 2019) plus 2^-18 of the scene's extent: 2 units at
// 1e5 from the origin, which lit a 4-unit room through its walls, and 0.1 above a floor 2e4
// wide, which put shadow rays above a lamp 0.1 over it (the stress tests
// ScaleInvariance.FarFromTheOrigin and GrazingLight.LargePlaneMatchesTheClosedForm).
// On plain floats, so the lane loops that call it vectorise.
inline void offset_lane(float px, float py, float pz, float nx, float ny, float nz, float ex,
                        float ey, float ez, float offset_abs, float* o) {
  const float d = std::abs(nx) * ex + std::abs(ny) * ey + std::abs(nz) * ez + offset_abs;
  o[0] = px + nx * d;
  o[1] = py + ny * d;
  o[2] = pz + nz * d;
}

// All lanes: a light picked by power and a point on it, the BSDF there (smooth lobes), the
// MIS-weighted contribution and the shadow ray to the point.
//
// Triangles: uniform on the triangle, weighted by the power heuristic against BSDF sampling.
// Punctual lights (delta_w = 1): the point itself (or, for the sun, the direction -normal), so
// the contribution is beta f I falloff / (select_pdf d^2), or beta f E / select_pdf for the sun,
// with f = BSDF * cos at the receiver as for triangles; weight 1, as no BSDF-sampled ray can hit
// them. Both kinds run through the same loop with selects; kPunctual (the table has punctual
// lights) compiles their arithmetic in, so scenes of emissive triangles only pay nothing for it.
// kFresnel: some lane may be rough glass (Tracer::Impl::rough_glass), whose reflection carries
// the Fresnel term.
template <bool kPunctual, bool kFresnel>
inline void stage_lights(const Tracer::Impl& im, Lanes& L) {
  // Gather what each lane needs of its light into local arrays first: the compiler cannot tell
  // the light table from the lane state, and would not vectorise a loop that reads one and
  // writes the other.
  alignas(64) uint32_t li[kLanes];
  alignas(64) float u0[kLanes];
  for (int k = 0; k < kLanes; ++k) u0[k] = L.u_light[0][k];
  im.lights.select_lanes(u0, li, kLanes);
  alignas(64) float lp[3][kLanes], le1[3][kLanes], le2[3][kLanes], ln[3][kLanes], lem[3][kLanes];
  alignas(64) float larea[kLanes], lts[kLanes], lpdf[kLanes];
  alignas(64) float ldelta[kLanes], lsun[kLanes], lcos_in[kLanes], lcos_out[kLanes];
  for (int k = 0; k < kLanes; ++k) {
    const TableLight& l = im.lights.light(li[k]);
    lp[0][k] = l.p0.x, lp[1][k] = l.p0.y, lp[2][k] = l.p0.z;
    le1[0][k] = l.e1.x, le1[1][k] = l.e1.y, le1[2][k] = l.e1.z;
    le2[0][k] = l.e2.x, le2[1][k] = l.e2.y, le2[2][k] = l.e2.z;
    ln[0][k] = l.normal.x, ln[1][k] = l.normal.y, ln[2][k] = l.normal.z;
    lem[0][k] = l.emission.x, lem[1][k] = l.emission.y, lem[2][k] = l.emission.z;
    larea[k] = l.area;
    lts[k] = l.two_sided_w;
    lpdf[k] = im.lights.select_pdf(li[k]);
    if constexpr (kPunctual) {
      ldelta[k] = l.delta_w;
      lsun[k] = l.directional_w;
      lcos_in[k] = l.cos_inner;
      lcos_out[k] = l.cos_outer;
    }
  }
  if (im.lights.has_textured()) {
    // The emission texture and the alpha mask at the point the main loop picks (the same
    // barycentrics).
    for (int k = 0; k < kLanes; ++k) {
      const TableLight& l = im.lights.light(li[k]);
      if (!l.texture && !l.alpha_texture) continue;
      const float su = std::sqrt(u0[k]);
      const float bu = su * (1.f - L.u_light[1][k]), bv = su * L.u_light[1][k];
      const vec2 uv = l.uv0 + bu * l.duv1 + bv * l.duv2;
      if (l.texture) {
        const vec3 t = l.texture->sample(uv);
        for (int c = 0; c < 3; ++c) lem[c][k] *= t[c];
      }
      if (l.alpha_texture && l.alpha_coverage) {
        // A BLEND emitter emits as much as it covers: the expectation of the rays' coin.
        const float cover = l.alpha * l.alpha_texture->sample_alpha(uv);
        for (int c = 0; c < 3; ++c) lem[c][k] *= cover;
      } else if (l.alpha_texture && l.alpha * l.alpha_texture->sample_alpha(uv) < l.alpha_cutoff) {
        for (int c = 0; c < 3; ++c) lem[c][k] = 0.f;
      }
    }
  }
  RTCRay16& sr = L.shadow;
  const float offset_abs = im.offset_abs;
  for (int k = 0; k < kLanes; ++k) {
    const float su = std::sqrt(u0[k]);
    // Uniform on the triangle: barycentrics (su (1 - u), su u), su = sqrt(u0).
    const float bu = su * (1.f - L.u_light[1][k]), bv = su * L.u_light[1][k];
    const float qx = lp[0][k] + bu * le1[0][k] + bv * le2[0][k];
    const float qy = lp[1][k] + bu * le1[1][k] + bv * le2[1][k];
    const float qz = lp[2][k] + bu * le1[2][k] + bv * le2[2][k];
    float dx = qx - L.p[0][k], dy = qy - L.p[1][k], dz = qz - L.p[2][k];
    int sun = 0, delta = 0;
    if constexpr (kPunctual) {
      sun = int(lsun[k] > 0.f);
      delta = int(ldelta[k] > 0.f);
      dx = sun ? -ln[0][k] : dx, dy = sun ? -ln[1][k] : dy, dz = sun ? -ln[2][k] : dz;
    }
    const float dist2 = dx * dx + dy * dy + dz * dz;
    const float inv_dist = 1.f / std::sqrt(dist2);
    dx *= inv_dist, dy *= inv_dist, dz *= inv_dist;
    // Triangle: the cosine at the light. Punctual: the cosine between the light's axis and the
    // way to the receiver, which the spot's falloff is a function of.
    const float cos_signed = -(ln[0][k] * dx + ln[1][k] * dy + ln[2][k] * dz);
    const float cos_l = cos_signed + lts[k] * (std::abs(cos_signed) - cos_signed);
    const float cos_g = dx * L.ng[0][k] + dy * L.ng[1][k] + dz * L.ng[2][k];
    const float wix = dx * L.ft[0][k] + dy * L.ft[1][k] + dz * L.ft[2][k];
    const float wiy = dx * L.fb[0][k] + dy * L.fb[1][k] + dz * L.fb[2][k];
    const float wiz = dx * L.fn[0][k] + dy * L.fn[1][k] + dz * L.fn[2][k];
    const float kd[3] = {L.kd[0][k], L.kd[1][k], L.kd[2][k]};
    const float ks[3] = {L.ks[0][k], L.ks[1][k], L.ks[2][k]};
    const SmoothLobesResult f =
        smooth_lobes<kFresnel>(kd, ks, L.alpha[k], L.p_spec[k], L.ggx[k] != 0, L.wo[0][k],
                               L.wo[1][k], L.wo[2][k], wix, wiy, wiz, L.eta[k]);
    const int any_f = int(f.f[0] > 0.f) | int(f.f[1] > 0.f) | int(f.f[2] > 0.f);
    const float light_pdf = lpdf[k] * dist2 / (cos_l * larea[k]);
    float scale = power_heuristic(light_pdf, f.pdf) / light_pdf;
    int lit = int(cos_l > 0.f);
    if constexpr (kPunctual) {
      const float falloff = spot_falloff(cos_signed, lcos_in[k], lcos_out[k]);
      const float d2 = sun ? 1.f : dist2;  // the sun's irradiance does not fall off
      scale = delta ? falloff / (lpdf[k] * d2) : scale;
      lit = delta ? int(falloff > 0.f) : lit;  // outside a spot's cone: no shadow ray
    }
    L.pending[k] = L.nee[k] & lit & int(cos_g > 0.f) & any_f;
    L.contribution[0][k] = L.beta[0][k] * f.f[0] * lem[0][k] * scale;
    L.contribution[1][k] = L.beta[1][k] * f.f[1] * lem[1][k] * scale;
    L.contribution[2][k] = L.beta[2][k] * f.f[2] * lem[2][k] * scale;
    // Aim from the offset origin at the light point offset towards us: reusing the direction
    // from the unshifted points can end the ray just past the light and hit it.
    float o[3], lq[3];
    offset_lane(L.p[0][k], L.p[1][k], L.p[2][k], L.ng[0][k], L.ng[1][k], L.ng[2][k], L.err[0][k],
                L.err[1][k], L.err[2][k], offset_abs, o);
    const float ls = cos_signed > 0.f ? 1.f : -1.f;
    // The light point's own bound, p0 + bu e1 + bv e2 (e1, e2 rounded once more); a point
    // light has no surface to leave, and its ray ends at the point itself.
    float lx = kPointError * (std::abs(lp[0][k]) + std::abs(le1[0][k]) + std::abs(le2[0][k]));
    float ly = kPointError * (std::abs(lp[1][k]) + std::abs(le1[1][k]) + std::abs(le2[1][k]));
    float lz = kPointError * (std::abs(lp[2][k]) + std::abs(le1[2][k]) + std::abs(le2[2][k]));
    float light_offset_abs = offset_abs;
    if constexpr (kPunctual) {
      lx = delta ? 0.f : lx, ly = delta ? 0.f : ly, lz = delta ? 0.f : lz;
      light_offset_abs = delta ? 0.f : offset_abs;
    }
    offset_lane(qx, qy, qz, ls * ln[0][k], ls * ln[1][k], ls * ln[2][k], lx, ly, lz,
                light_offset_abs, lq);
    float sx = lq[0] - o[0], sy = lq[1] - o[1], sz = lq[2] - o[2];
    float len = std::sqrt(sx * sx + sy * sy + sz * sz);
    const float inv_len = 1.f / len;
    sx *= inv_len, sy *= inv_len, sz *= inv_len;
    if constexpr (kPunctual) {
      // The sun: towards it from the offset origin, without end.
      sx = sun ? dx : sx, sy = sun ? dy : sy, sz = sun ? dz : sz;
      len = sun ? INFINITY : len;
    }
    set_lane_ray(sr, k, o[0], o[1], o[2], sx, sy, sz, len);
  }
}

// Lane by lane, BSDF sampling; then all lanes: the new direction, throughput, Russian roulette
// and the next ray.
// rr: Russian roulette at this vertex.
inline void stage_bounce(const Tracer::Impl& im, bool rr, Lanes& L, PathCounters* counters) {
  alignas(64) float wl[3][kLanes], weight[3][kLanes], pdf[kLanes];
  alignas(64) int ok[kLanes], delta[kLanes];
  // Lambertian lanes, all at once: bsdf_sample's diffuse case (cosine-weighted, weight = albedo).
  for (int k = 0; k < kLanes; ++k) {
    const vec3 w = square_to_cosine_hemisphere({L.u_bsdf[0][k], L.u_bsdf[1][k]});
    ok[k] = L.lambert[k] & int(L.wo[2][k] > 0.f) & int(w.z > 0.f);
    delta[k] = 0;
    pdf[k] = w.z * kInvPi;
    wl[0][k] = w.x, wl[1][k] = w.y, wl[2][k] = w.z;
    weight[0][k] = L.kd[0][k], weight[1][k] = L.kd[1][k], weight[2][k] = L.kd[2][k];
  }
  for (int k = 0; k < kLanes; ++k) {
    if (!L.scatter[k] || L.lambert[k]) continue;
    const ShadingMaterial& m = L.own[k] ? L.lane_material[k] : im.materials[L.material[k]];
    const float u_lobe = L.lobe[k] ? L.u_lobe[k] : 0.5f;
    BsdfSample s;
    if (!bsdf_sample(m, {L.wo[0][k], L.wo[1][k], L.wo[2][k]}, L.front[k],
                     {L.u_bsdf[0][k], L.u_bsdf[1][k]}, u_lobe, &s))
      continue;
    ok[k] = 1;
    wl[0][k] = s.wi.x, wl[1][k] = s.wi.y, wl[2][k] = s.wi.z;
    weight[0][k] = s.weight.x, weight[1][k] = s.weight.y, weight[2][k] = s.weight.z;
    pdf[k] = s.pdf;
    delta[k] = s.delta;
  }
  RTCRay16& r = L.ray.ray;
  alignas(64) int alive_lane[kLanes];
  for (int k = 0; k < kLanes; ++k) {
    const float wx = wl[0][k] * L.ft[0][k] + wl[1][k] * L.fb[0][k] + wl[2][k] * L.fn[0][k];
    const float wy = wl[0][k] * L.ft[1][k] + wl[1][k] * L.fb[1][k] + wl[2][k] * L.fn[1][k];
    const float wz = wl[0][k] * L.ft[2][k] + wl[1][k] * L.fb[2][k] + wl[2][k] * L.fn[2][k];
    const float cos_g = wx * L.ng[0][k] + wy * L.ng[1][k] + wz * L.ng[2][k];
    // Reject directions the shading frame allows but the geometry does not (light leaks).
    const int leak = wl[2][k] > 0.f ? int(cos_g <= 0.f) : int(cos_g >= 0.f);
    float b0 = L.beta[0][k] * weight[0][k], b1 = L.beta[1][k] * weight[1][k],
          b2 = L.beta[2][k] * weight[2][k];
    const float bmax = b0 > b1 ? (b0 > b2 ? b0 : b2) : (b1 > b2 ? b1 : b2);
    const float q = bmax < 1.f ? bmax : 1.f;
    const int survive = rr ? int(L.u_rr[k] < q) : 1;
    const float inv_q = rr ? 1.f / q : 1.f;
    b0 *= inv_q, b1 *= inv_q, b2 *= inv_q;
    const int alive = L.scatter[k] & ok[k] & (1 - leak) & survive & int(bmax * inv_q > 0.f);
    const float side = cos_g > 0.f ? 1.f : -1.f;
    float o[3];
    offset_lane(L.p[0][k], L.p[1][k], L.p[2][k], side * L.ng[0][k], side * L.ng[1][k],
                side * L.ng[2][k], L.err[0][k], L.err[1][k], L.err[2][k], im.offset_abs, o);
    // Dead lanes keep their values (selects, not branches, so the loop vectorises).
    L.beta[0][k] = alive ? b0 : L.beta[0][k];
    L.beta[1][k] = alive ? b1 : L.beta[1][k];
    L.beta[2][k] = alive ? b2 : L.beta[2][k];
    L.specular[k] = alive ? delta[k] : L.specular[k];
    L.prev_pdf[k] = alive ? pdf[k] : L.prev_pdf[k];
    r.org_x[k] = alive ? o[0] : r.org_x[k];
    r.org_y[k] = alive ? o[1] : r.org_y[k];
    r.org_z[k] = alive ? o[2] : r.org_z[k];
    r.dir_x[k] = alive ? wx : r.dir_x[k];
    r.dir_y[k] = alive ? wy : r.dir_y[k];
    r.dir_z[k] = alive ? wz : r.dir_z[k];
    r.tnear[k] = 0.f;
    r.tfar[k] = INFINITY;
    alive_lane[k] = alive;
  }
  uint32_t extended = 0;
  for (int k = 0; k < kLanes; ++k) {
    L.active[k] = alive_lane[k];
    extended += uint32_t(alive_lane[k]);
  }
  counters->extension_rays += extended;
}

// A tile's per-pixel sums (trace_tile's arrays, kTileArea each; the feature sums only when
// features are asked for).
struct TileSums {
  const glm::dvec3* sum;
  const uint8_t* dropped;  // non-finite samples per pixel, left out of its mean
  const vec3 *albedo, *normal, *emit;
  const float* depth;
  const double* m2;
};

// The tile's pixels from its sums: each the mean of its finite samples (a dropped one is not
// counted as black), its features the means over all its samples, and the pixels that lost a
// sample counted.
inline void write_tile(const ImageU8& spp, int x0, int y0, int x1, int y1, const TileSums& t,
                       ImageRGB* image, PathCounters* counters, PixelFeatures* features) {
  const int tw = x1 - x0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      const int slot = (y - y0) * tw + (x - x0);
      const int n = spp.at(x, y) - t.dropped[slot];
      image->at(x, y) = n > 0 ? vec3(t.sum[slot] / double(n)) : vec3(0.f);
      if (features) {
        const int all = spp.at(x, y);
        const float inv = all > 0 ? 1.f / float(all) : 0.f;
        features->albedo.at(x, y) = t.albedo[slot] * inv;
        features->normal.at(x, y) = t.normal[slot] * inv;
        features->depth.at(x, y) = t.depth[slot] * inv;
        features->emitted.at(x, y) = t.emit[slot] * inv;
        features->luma_m2.at(x, y) = n > 0 ? float(t.m2[slot] / double(n)) : 0.f;
      }
      if (t.dropped[slot]) {
        ++counters->nonfinite_pixels;
        counters->first_nonfinite =
            std::min(counters->first_nonfinite, uint64_t(y) * uint64_t(image->width) + uint64_t(x));
      }
    }
}

// Every sample of the pixels [x0, x1) x [y0, y1) (at most kTileArea of them), `spp` samples
// each, into `image`. Samples are packed into lanes across pixels, in pixel order and by sample
// index within a pixel: a pixel of one sample fills one lane of sixteen, not a whole packet of
// its own (one lane in sixteen busy made 1 spp cost a third of 16 spp). Each lane draws its
// numbers from its own pixel's dimensions, so a sample is the same whichever lanes it shares,
// and a pixel's samples are summed in index order.
constexpr int kTileArea = 256;
inline void trace_tile(const Tracer::Impl& im, const CameraBasis& camera,
                       const TraceOptions& options, const ImageU8& spp, int x0, int y0, int x1,
                       int y1, ImageRGB* image, PathCounters* counters, PixelFeatures* features) {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  const bool nee = options.light_sampling == LightSampling::kNeeMis && !im.lights.empty();
  const int tw = x1 - x0;
  // Double: 255 finite samples near FLT_MAX (emission may be that bright) must not add up to
  // infinity.
  glm::dvec3 sum[kTileArea];
  uint8_t dropped[kTileArea];  // non-finite samples per pixel, left out of its mean
  // Feature sums (when asked for): albedo, normal, depth, emitted light, squared luminance.
  const bool want_features = features != nullptr;
  vec3 f_albedo[kTileArea], f_normal[kTileArea], f_emit[kTileArea];
  float f_depth[kTileArea];
  double f_m2[kTileArea];
  for (int i = 0; i < (y1 - y0) * tw; ++i) {
    sum[i] = glm::dvec3(0.0);
    dropped[i] = 0;
    if (want_features) {
      f_albedo[i] = f_normal[i] = f_emit[i] = vec3(0.f);
      f_depth[i] = 0.f;
      f_m2[i] = 0.0;
    }
  }
  Lanes L;
  RTCRay16& r = L.ray.ray;
  float lane_x[kLanes], lane_y[kLanes];

  const auto run = [&](int lanes) {
    alignas(64) uint32_t jitter_seed[kLanes];
    for (int k = 0; k < kLanes; ++k) {
      if (k >= lanes) {  // harmless values for lanes not in use
        L.index[k] = 0;
        L.pixel_seed[k] = 0;
        L.pixel[k] = 0;
        lane_x[k] = lane_y[k] = 0.f;
      }
      L.index_rev[k] = reverse_bits_portable(L.index[k] & 255);
      jitter_seed[k] = hash_combine(L.pixel_seed[k], 0u);  // PixelDims::seed(0)
    }
    float jx[kLanes], jy[kLanes];
    sobol_2d_lanes_seeded(L.index_rev, jitter_seed, kLanes, jx, jy);
    for (int k = 0; k < kLanes; ++k) {
      for (int c = 0; c < 3; ++c) {
        L.rad[c][k] = 0.f;
        L.beta[c][k] = 1.f;
      }
      L.prev_pdf[k] = 0.f;
      L.specular[k] = true;
      L.active[k] = k < lanes;
      L.f_open[k] = want_features;
      if (want_features) {
        for (int c = 0; c < 3; ++c) L.f_albedo[c][k] = L.f_normal[c][k] = L.f_emit[c][k] = 0.f;
        L.f_depth[k] = L.f_path[k] = 0.f;
      }
      const vec3 d = glm::normalize(camera.direction(lane_x[k] + jx[k], lane_y[k] + jy[k]));
      set_lane_ray(r, k, camera.eye.x, camera.eye.y, camera.eye.z, d.x, d.y, d.z, INFINITY);
      // The near plane is at view depth znear: along this ray, znear / cos(angle to the axis).
      r.tnear[k] = camera.znear / glm::dot(d, camera.forward);
    }
    counters->camera_rays += uint64_t(lanes);
    for (int depth = 0;; ++depth) {
      // Embree's traversal hint: camera rays of neighbouring pixels are coherent. Embree
      // 3.13.5's coherent packet traversal never returns from rtcOccluded16 on scenes with
      // instances (seen on the test room), so such scenes trace every packet with the default
      // hint.
      ctx.flags = depth == 0 && im.coherent_camera_packets ? RTC_INTERSECT_CONTEXT_FLAG_COHERENT
                                                           : RTC_INTERSECT_CONTEXT_FLAG_NONE;
      trace_lanes(im, L, lanes, ctx);
      stage_hits(im, options, nee, depth, L, lanes, want_features);
      bool any_scatter = false;
      for (int k = 0; k < kLanes; ++k) any_scatter = any_scatter || L.scatter[k];
      if (!any_scatter) break;
      stage_frames(L);
      int any_nee = 0, any_lobe = 0;
      for (int k = 0; k < kLanes; ++k) {
        any_nee |= L.nee[k];
        any_lobe |= L.lobe[k];
      }
      const bool rr = options.russian_roulette && depth + 1 >= kRouletteStartDepth;
      stage_samples(L, depth, any_nee, any_lobe, rr);
      if (any_nee) {
        const bool punctual = im.lights.has_punctual();
        if (im.rough_glass)
          punctual ? stage_lights<true, true>(im, L) : stage_lights<false, true>(im, L);
        else
          punctual ? stage_lights<true, false>(im, L) : stage_lights<false, false>(im, L);
        uint32_t shadows = 0;
        for (int k = 0; k < kLanes; ++k) shadows += L.pending[k];
        counters->shadow_rays += shadows;
      } else {
        for (int k = 0; k < kLanes; ++k) L.pending[k] = false;
      }
      stage_bounce(im, rr, L, counters);
      resolve_shadows(im, L, ctx);
    }
    for (int k = 0; k < lanes; ++k) {
      const vec3 rad(L.rad[0][k], L.rad[1][k], L.rad[2][k]);
      // The guard of every sample (as pbrt-v4's): a NaN or infinite contribution is never
      // written; it is counted, and its pixel reported.
      if (want_features) {
        const uint32_t i = L.pixel[k];
        f_albedo[i] += vec3(L.f_albedo[0][k], L.f_albedo[1][k], L.f_albedo[2][k]);
        f_normal[i] += vec3(L.f_normal[0][k], L.f_normal[1][k], L.f_normal[2][k]);
        f_depth[i] += L.f_depth[k];
        const vec3 e(L.f_emit[0][k], L.f_emit[1][k], L.f_emit[2][k]);
        f_emit[i] += e;
        if (is_finite(rad)) {
          const double l = double(luminance(rad - e));
          f_m2[i] += l * l;
        }
      }
      if (is_finite(rad)) {
        sum[L.pixel[k]] += glm::dvec3(rad);
      } else {
        ++counters->nonfinite_samples;
        ++dropped[L.pixel[k]];
      }
    }
  };

  int filled = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      const int n = spp.at(x, y);
      if (n <= 0) continue;
      uint32_t seed = pixel_seed(options.seed, im.frame, uint32_t(x), uint32_t(y));
      if (options.pass > 0) seed = hash_combine(seed, options.pass);  // its own stream
      const uint32_t slot = uint32_t((y - y0) * tw + (x - x0));
      const uint32_t first = options.first_sample ? options.first_sample->at(x, y) : 0u;
      for (int s = 0; s < n; ++s) {
        L.index[filled] = first + uint32_t(s);
        L.pixel_seed[filled] = seed;
        L.pixel[filled] = slot;
        lane_x[filled] = float(x);
        lane_y[filled] = float(y);
        if (++filled == kLanes) {
          run(kLanes);
          filled = 0;
        }
      }
    }
  if (filled > 0) run(filled);
  TileSums sums{sum, dropped, f_albedo, f_normal, f_emit, f_depth, f_m2};
  write_tile(spp, x0, y0, x1, y1, sums, image, counters, features);
}

}  // namespace sel
