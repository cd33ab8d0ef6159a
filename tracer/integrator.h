// The per-sample path tracer: unidirectional paths with next-event estimation to emissive
// triangles, BSDF sampling, both combined by the power heuristic (Veach 1997), and Russian
// roulette. No allocation, logging or virtual calls in here: this is the hot path.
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

// Per-object data the shading code reads after a hit.
struct ObjectGeometry {
  const vec3* positions = nullptr;  // world space (static) or object space (instanced)
  const vec3* normals = nullptr;    // shading normals, same space, or null
  const glm::uvec3* triangles = nullptr;
  const uint32_t* material = nullptr;
  bool instanced = false;
  mat4 to_world{1.f};
  mat3 normal_to_world{1.f};
  std::vector<vec3> world_positions;  // storage for static objects
  std::vector<vec3> world_normals;
  std::vector<vec3> face_normals;  // unit geometric normal per triangle (static objects)
  RTCScene child = nullptr;
  RTCGeometry instance = nullptr;
  uint32_t instance_id = RTC_INVALID_GEOMETRY_ID;
};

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
  float offset_abs = 1e-6f;             // absolute part of the ray offset, from the scene's extent
  bool coherent_camera_packets = true;  // false when the scene has instances (see trace_pixel)
  double build_s = 0;
};

struct PathCounters {
  uint64_t camera_rays = 0;
  uint64_t extension_rays = 0;
  uint64_t shadow_rays = 0;
  uint64_t nonfinite_samples = 0;
};

// Moves p off its surface along the geometric normal n (pointing to the side the new ray
// leaves on) by more than the error of the computed hit point: a relative part that scales with
// |p| (256 ulps, as in Waechter and Binder 2019, "A Fast and Robust Method for Avoiding
// Self-Intersection") and an absolute part scaled to the scene's extent, which replaces their
// fixed constants near the origin so the same rule holds for scenes of size 1e-3 and 1e4.
inline vec3 offset_ray_origin(const vec3& p, const vec3& n, float offset_abs) {
  constexpr float kRel = 256.f * 0x1p-23f;
  const vec3 mag = glm::abs(p) * kRel + vec3(offset_abs);
  return p + n * mag;
}

struct SurfaceHit {
  vec3 p;   // world position (from barycentrics: more accurate than o + t d)
  vec3 ng;  // unit geometric normal, front side (counter-clockwise winding)
  vec3 ns;  // unit shading normal, same hemisphere as ng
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

inline float max_component(const vec3& v) { return std::max(v.x, std::max(v.y, v.z)); }

// Russian roulette starts after this many scattering events: the first bounces carry most of the
// image's light and are never cut short.
constexpr int kRouletteStartDepth = 2;

// One camera path in flight.
struct PathState {
  vec3 radiance{0.f};
  vec3 beta{1.f};
  vec3 origin;
  vec3 dir;
  float prev_pdf = 0.f;         // BSDF density of the last bounce (for MIS at emitters)
  bool specular_bounce = true;  // camera ray or delta bounce: emitters count fully
  bool active = true;
  PixelSampler sampler{0};
};

// A next-event-estimation shadow ray and what it adds if nothing blocks it.
struct ShadowQuery {
  vec3 origin;
  vec3 dir;
  float tfar;
  vec3 contribution;
};

// Shades the vertex a path's ray found (`hit` null: it left the scene): adds emission, makes the
// shadow ray of next-event estimation (returns true and fills `shadow`), and samples the next
// direction or ends the path.
// Inlined into its one caller, the lane loop: the call cost ~2 % of all instructions.
[[gnu::always_inline]] inline bool shade_vertex(const Tracer::Impl& im, const TraceOptions& options,
                                                bool nee, int depth, const VertexSeeds& seeds,
                                                PathState& st, const HitRecord* rh,
                                                ShadowQuery* shadow, PathCounters* counters) {
  if (!rh) {
    st.radiance += st.beta * im.background;
    st.active = false;
    return false;
  }
  const SurfaceHit hit = surface_hit(im, *rh);
  const ShadingMaterial& m = im.materials[hit.material];
  const vec3 wo = -st.dir;
  const float cos_front = glm::dot(hit.ng, wo);
  const bool front = cos_front > 0.f;

  if ((front || m.two_sided) && (m.emission.r > 0.f || m.emission.g > 0.f || m.emission.b > 0.f)) {
    float w = 1.f;
    if (nee && !st.specular_bounce) {
      const int32_t li = im.lights.light_of(hit.object, hit.prim);
      if (li >= 0) {
        const LightTriangle& l = im.lights.light(uint32_t(li));
        const float light_pdf =
            im.lights.select_pdf(uint32_t(li)) * rh->t * rh->t / (std::abs(cos_front) * l.area);
        w = power_heuristic(st.prev_pdf, light_pdf);
      }
    }
    st.radiance += st.beta * m.emission * w;
  }
  if (depth >= options.max_depth || !m.scatters) {
    st.active = false;
    return false;
  }

  // Shade on the side the ray arrived from; every surface reflects from both faces.
  const vec3 ng = front ? hit.ng : -hit.ng;
  const vec3 ns = front ? hit.ns : -hit.ns;
  LocalFrame frame(ns);
  vec3 wo_local = frame.to_local(wo);
  if (wo_local.z <= 1e-6f) {  // shading normal turned away from the viewer: use the geometry
    frame = LocalFrame(ng);
    wo_local = frame.to_local(wo);
  }
  const vec2 u_bsdf = st.sampler.get_2d(seeds.bsdf);
  const float u_lobe = m.lobe_choice ? st.sampler.get_1d_unstratified(seeds.lobe) : 0.5f;

  bool has_shadow = false;
  if (nee && m.has_smooth) {
    vec2 u_light = st.sampler.get_2d(seeds.light);  // x also picks the light
    const uint32_t li = im.lights.select(&u_light.x);
    const LightTriangle& l = im.lights.light(li);
    const float su = std::sqrt(u_light.x);
    // Uniform on the triangle: barycentrics (su (1 - u), su u), su = sqrt(u0).
    const vec3 q = l.p0 + (su * (1.f - u_light.y)) * l.e1 + (su * u_light.y) * l.e2;
    vec3 to_light = q - hit.p;
    const float dist2 = glm::dot(to_light, to_light);
    to_light *= 1.f / std::sqrt(dist2);  // one division, not three
    const float cos_signed = -glm::dot(l.normal, to_light);
    const float cos_l = l.two_sided ? std::abs(cos_signed) : cos_signed;
    if (cos_l > 0.f && glm::dot(to_light, ng) > 0.f) {
      const vec3 wi_local = frame.to_local(to_light);
      const vec3 f = bsdf_eval(m, wo_local, wi_local);
      if (f.r > 0.f || f.g > 0.f || f.b > 0.f) {
        const float light_pdf = im.lights.select_pdf(li) * dist2 / (cos_l * l.area);
        const float w = power_heuristic(light_pdf, bsdf_pdf(m, wo_local, wi_local));
        // Aim from the offset origin at the light point offset towards us: reusing to_light
        // from the unshifted points can end the ray just past the light and hit it.
        shadow->origin = offset_ray_origin(hit.p, ng, im.offset_abs);
        const vec3 lq =
            offset_ray_origin(q, cos_signed > 0.f ? l.normal : -l.normal, im.offset_abs);
        const vec3 d = lq - shadow->origin;
        shadow->tfar = glm::length(d);
        shadow->dir = d * (1.f / shadow->tfar);
        shadow->contribution = st.beta * f * l.emission * (w / light_pdf);
        has_shadow = true;
        ++counters->shadow_rays;
      }
    }
  }

  BsdfSample s;
  st.active = false;
  if (!bsdf_sample(m, wo_local, front, u_bsdf, u_lobe, &s)) return has_shadow;
  const vec3 wi = frame.to_world(s.wi);
  const float cos_g = glm::dot(wi, ng);
  // Reject directions the shading frame allows but the geometry does not (light leaks).
  if (s.wi.z > 0.f ? cos_g <= 0.f : cos_g >= 0.f) return has_shadow;
  st.beta *= s.weight;
  st.specular_bounce = s.delta;
  st.prev_pdf = s.pdf;
  if (options.russian_roulette && depth + 1 >= kRouletteStartDepth) {
    const float q = std::min(1.f, max_component(st.beta));
    if (st.sampler.get_1d_unstratified(seeds.roulette) >= q) return has_shadow;
    st.beta *= 1.f / q;
  }
  if (!(max_component(st.beta) > 0.f)) return has_shadow;
  st.origin = offset_ray_origin(hit.p, cos_g > 0.f ? ng : -ng, im.offset_abs);
  st.dir = wi;
  st.active = true;
  ++counters->extension_rays;
  return has_shadow;
}

// The paths of one pixel advance in lockstep, one vertex at a time, so that their rays go to
// Embree as 16-wide packets: a pixel's camera rays, and the shadow rays from its first hits, are
// coherent and trace faster that way (Cornell 900x900x16: 3.55 s with single rays, 3.06 s with
// packets). Below kMinPacket live rays single rays are used (4 and 8 measured the same).
constexpr int kLanes = 16;
constexpr int kMinPacket = 4;

inline void disable_lane(RTCRay16& r, int k) {
  r.org_x[k] = r.org_y[k] = r.org_z[k] = 0.f;
  r.dir_x[k] = r.dir_y[k] = 0.f;
  r.dir_z[k] = 1.f;
  r.tnear[k] = 0.f;
  r.tfar[k] = -INFINITY;
  r.time[k] = 0.f;
  r.mask[k] = 0;
  r.id[k] = 0;
  r.flags[k] = 0;
}

inline void trace_lanes(const Tracer::Impl& im, PathState* st, int lanes, HitRecord* hits,
                        bool* hit_any, RTCIntersectContext& ctx) {
  int live = 0;
  for (int k = 0; k < lanes; ++k) live += st[k].active;
  if (live >= kMinPacket) {
    alignas(64) int valid[kLanes];
    alignas(64) RTCRayHit16 rh;
    for (int k = 0; k < kLanes; ++k) {
      const bool on = k < lanes && st[k].active;
      valid[k] = on ? -1 : 0;
      if (!on) {
        disable_lane(rh.ray, k);
        continue;
      }
      rh.ray.org_x[k] = st[k].origin.x;
      rh.ray.org_y[k] = st[k].origin.y;
      rh.ray.org_z[k] = st[k].origin.z;
      rh.ray.dir_x[k] = st[k].dir.x;
      rh.ray.dir_y[k] = st[k].dir.y;
      rh.ray.dir_z[k] = st[k].dir.z;
      rh.ray.tnear[k] = 0.f;
      rh.ray.tfar[k] = INFINITY;
      rh.ray.time[k] = 0.f;
      rh.ray.mask[k] = 0xffffffffU;
      rh.ray.id[k] = uint32_t(k);
      rh.ray.flags[k] = 0;
      rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
      rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
    }
    rtcIntersect16(valid, im.top, &ctx, &rh);
    for (int k = 0; k < lanes; ++k) {
      if (!st[k].active) continue;
      hit_any[k] = rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
      hits[k] = {rh.hit.geomID[k], rh.hit.instID[0][k], rh.hit.primID[k],
                 rh.hit.u[k],      rh.hit.v[k],         rh.ray.tfar[k]};
    }
    return;
  }
  for (int k = 0; k < lanes; ++k) {
    if (!st[k].active) continue;
    RTCRayHit rh;
    init_ray(rh.ray, st[k].origin, st[k].dir, INFINITY);
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(im.top, &ctx, &rh);
    hit_any[k] = rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
    hits[k] = {rh.hit.geomID, rh.hit.instID[0], rh.hit.primID, rh.hit.u, rh.hit.v, rh.ray.tfar};
  }
}

// Adds each unblocked shadow query's contribution to its path.
inline void resolve_shadows(const Tracer::Impl& im, PathState* st, const ShadowQuery* q,
                            const bool* pending, int lanes, RTCIntersectContext& ctx) {
  int live = 0;
  for (int k = 0; k < lanes; ++k) live += pending[k];
  if (live >= kMinPacket) {
    alignas(64) int valid[kLanes];
    alignas(64) RTCRay16 r;
    for (int k = 0; k < kLanes; ++k) {
      const bool on = k < lanes && pending[k];
      valid[k] = on ? -1 : 0;
      if (!on) {
        // Embree's packet kernels read every lane; leave no garbage in the masked ones.
        disable_lane(r, k);
        continue;
      }
      r.org_x[k] = q[k].origin.x;
      r.org_y[k] = q[k].origin.y;
      r.org_z[k] = q[k].origin.z;
      r.dir_x[k] = q[k].dir.x;
      r.dir_y[k] = q[k].dir.y;
      r.dir_z[k] = q[k].dir.z;
      r.tnear[k] = 0.f;
      r.tfar[k] = q[k].tfar;
      r.time[k] = 0.f;
      r.mask[k] = 0xffffffffU;
      r.id[k] = uint32_t(k);
      r.flags[k] = 0;
    }
    rtcOccluded16(valid, im.top, &ctx, &r);
    for (int k = 0; k < lanes; ++k)
      if (pending[k] && r.tfar[k] >= 0.f) st[k].radiance += q[k].contribution;  // -inf if blocked
    return;
  }
  for (int k = 0; k < lanes; ++k) {
    if (!pending[k]) continue;
    RTCRay r;
    init_ray(r, q[k].origin, q[k].dir, q[k].tfar);
    rtcOccluded1(im.top, &ctx, &r);
    if (r.tfar >= 0.f) st[k].radiance += q[k].contribution;
  }
}

inline vec3 trace_pixel(const Tracer::Impl& im, const CameraBasis& camera,
                        const TraceOptions& options, int x, int y, int n, PathCounters* counters) {
  if (n <= 0) return vec3(0.f);
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  const bool nee = options.light_sampling == LightSampling::kNeeMis && !im.lights.empty();
  const PixelDims dims{pixel_seed(options.seed, im.frame, uint32_t(x), uint32_t(y))};
  const uint32_t jitter_seed = dims.seed(0);
  vec3 sum(0.f);
  for (int base = 0; base < n; base += kLanes) {
    const int lanes = std::min(kLanes, n - base);
    PathState st[kLanes];
    for (int k = 0; k < lanes; ++k) {
      st[k].sampler = PixelSampler(uint32_t(base + k));
      const vec2 jitter = st[k].sampler.get_2d(jitter_seed);
      st[k].origin = camera.eye;
      st[k].dir = glm::normalize(camera.direction(float(x) + jitter.x, float(y) + jitter.y));
    }
    counters->camera_rays += uint64_t(lanes);
    HitRecord hits[kLanes];
    bool hit_any[kLanes];
    ShadowQuery shadows[kLanes];
    bool pending[kLanes];
    for (int depth = 0;; ++depth) {
      // Embree's traversal hint: a pixel's camera rays are coherent. Embree 3.13.5's coherent
      // packet traversal never returns from rtcOccluded16 on scenes with instances (seen on the
      // test room), so such scenes trace every packet with the default hint.
      ctx.flags = depth == 0 && im.coherent_camera_packets ? RTC_INTERSECT_CONTEXT_FLAG_COHERENT
                                                           : RTC_INTERSECT_CONTEXT_FLAG_NONE;
      trace_lanes(im, st, lanes, hits, hit_any, ctx);
      const VertexSeeds seeds(dims, depth);
      bool any_active = false, any_shadow = false;
      for (int k = 0; k < lanes; ++k) {
        pending[k] = false;
        if (!st[k].active) continue;
        pending[k] = shade_vertex(im, options, nee, depth, seeds, st[k],
                                  hit_any[k] ? &hits[k] : nullptr, &shadows[k], counters);
        any_shadow = any_shadow || pending[k];
        any_active = any_active || st[k].active;
      }
      if (any_shadow) resolve_shadows(im, st, shadows, pending, lanes, ctx);
      if (!any_active) break;
    }
    for (int k = 0; k < lanes; ++k) {
      if (is_finite(st[k].radiance)) {
        sum += st[k].radiance;
      } else {
        ++counters->nonfinite_samples;
      }
    }
  }
  return sum * (1.f / float(n));
}

}  // namespace sel
