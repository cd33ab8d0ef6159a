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
  float offset_abs = 1e-6f;  // absolute part of the ray offset, from the scene's extent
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

inline SurfaceHit surface_hit(const Tracer::Impl& im, const RTCRayHit& rh) {
  SurfaceHit h;
  const uint32_t top_id =
      rh.hit.instID[0] != RTC_INVALID_GEOMETRY_ID ? rh.hit.instID[0] : rh.hit.geomID;
  h.object = uint32_t(im.geom_object[top_id]);
  h.prim = rh.hit.primID;
  const ObjectGeometry& og = im.objects[h.object];
  const glm::uvec3 t = og.triangles[h.prim];
  const vec3 a = og.positions[t.x], b = og.positions[t.y], c = og.positions[t.z];
  const float u = rh.hit.u, v = rh.hit.v, w = 1.f - u - v;
  vec3 p = w * a + u * b + v * c;
  vec3 ng = glm::cross(b - a, c - a);
  vec3 ns = og.normals ? w * og.normals[t.x] + u * og.normals[t.y] + v * og.normals[t.z] : ng;
  if (og.instanced) {
    p = vec3(og.to_world * vec4(p, 1.f));
    ng = og.normal_to_world * ng;
    ns = og.normal_to_world * ns;
  }
  h.p = p;
  h.ng = glm::normalize(ng);
  ns = glm::normalize(ns);
  h.ns = glm::dot(ns, h.ng) < 0.f ? -ns : ns;  // mesh normals opposing the winding: trust winding
  if (!is_finite(h.ns)) h.ns = h.ng;
  h.material = og.material[h.prim];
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

inline bool intersect(const Tracer::Impl& im, RTCRayHit& rh, RTCIntersectContext& ctx) {
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(im.top, &ctx, &rh);
  return rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
}

inline bool occluded(const Tracer::Impl& im, const vec3& o, const vec3& d, float tfar,
                     RTCIntersectContext& ctx) {
  RTCRay r;
  init_ray(r, o, d, tfar);
  rtcOccluded1(im.top, &ctx, &r);
  return r.tfar < 0.f;  // Embree sets tfar to -inf on a hit
}

inline float power_heuristic(float pa, float pb) {
  const float a = pa * pa, b = pb * pb;
  return a / (a + b);
}

inline float max_component(const vec3& v) { return std::max(v.x, std::max(v.y, v.z)); }

// Russian roulette starts after this many scattering events: the first bounces carry most of the
// image's light and are never cut short.
constexpr int kRouletteStartDepth = 2;

// One camera path through raster position (px, py).
inline vec3 trace_path(const Tracer::Impl& im, const CameraBasis& camera,
                       const TraceOptions& options, PixelSampler& sampler, float px, float py,
                       PathCounters* counters, RTCIntersectContext& ctx) {
  const bool nee = options.light_sampling == LightSampling::kNeeMis && !im.lights.empty();
  vec3 radiance(0.f), beta(1.f);
  vec3 origin = camera.eye;
  vec3 dir = glm::normalize(camera.direction(px, py));
  bool specular_bounce = true;  // camera rays and delta bounces: emitters count fully
  float prev_pdf = 0.f;
  ++counters->camera_rays;

  for (int depth = 0;; ++depth) {
    RTCRayHit rh;
    init_ray(rh.ray, origin, dir, INFINITY);
    if (!intersect(im, rh, ctx)) {
      radiance += beta * im.background;
      break;
    }
    const SurfaceHit hit = surface_hit(im, rh);
    const ShadingMaterial& m = im.materials[hit.material];
    const vec3 wo = -dir;
    const float cos_front = glm::dot(hit.ng, wo);
    const bool front = cos_front > 0.f;

    if ((front || m.two_sided) && (m.emission.r > 0.f || m.emission.g > 0.f || m.emission.b > 0.f)) {
      float w = 1.f;
      if (nee && !specular_bounce) {
        const int32_t li = im.lights.light_of(hit.object, hit.prim);
        if (li >= 0) {
          const LightTriangle& l = im.lights.light(uint32_t(li));
          const float t = rh.ray.tfar;
          const float light_pdf =
              im.lights.select_pdf(uint32_t(li)) * t * t / (std::abs(cos_front) * l.area);
          w = power_heuristic(prev_pdf, light_pdf);
        }
      }
      radiance += beta * m.emission * w;
    }
    if (depth >= options.max_depth || !m.scatters) break;

    // Shade on the side the ray arrived from; every surface reflects from both faces.
    const vec3 ng = front ? hit.ng : -hit.ng;
    const vec3 ns = front ? hit.ns : -hit.ns;
    LocalFrame frame(ns);
    vec3 wo_local = frame.to_local(wo);
    if (wo_local.z <= 1e-6f) {  // shading normal turned away from the viewer: use the geometry
      frame = LocalFrame(ng);
      wo_local = frame.to_local(wo);
    }
    const vec2 u_light = sampler.next_2d();
    const vec2 u_choice = sampler.next_2d();  // x: light selection, y: lobe selection
    const vec2 u_bsdf = sampler.next_2d();

    if (nee && m.has_smooth) {
      const uint32_t li = im.lights.select(u_choice.x);
      const LightTriangle& l = im.lights.light(li);
      const float su = std::sqrt(u_light.x);
      // Uniform on the triangle: barycentrics (su (1 - u), su u), su = sqrt(u0).
      const vec3 q = l.p0 + (su * (1.f - u_light.y)) * l.e1 + (su * u_light.y) * l.e2;
      vec3 to_light = q - hit.p;
      const float dist2 = glm::dot(to_light, to_light);
      const float dist = std::sqrt(dist2);
      to_light /= dist;
      float cos_l = -glm::dot(l.normal, to_light);
      if (l.two_sided) cos_l = std::abs(cos_l);
      if (cos_l > 0.f && glm::dot(to_light, ng) > 0.f) {
        const vec3 wi_local = frame.to_local(to_light);
        const vec3 f = bsdf_eval(m, wo_local, wi_local);
        if (f.r > 0.f || f.g > 0.f || f.b > 0.f) {
          const float light_pdf = im.lights.select_pdf(li) * dist2 / (cos_l * l.area);
          const float w = power_heuristic(light_pdf, bsdf_pdf(m, wo_local, wi_local));
          const vec3 o = offset_ray_origin(hit.p, ng, im.offset_abs);
          const vec3 l_side = glm::dot(l.normal, to_light) < 0.f ? l.normal : -l.normal;
          const vec3 lq = offset_ray_origin(q, l_side, im.offset_abs);
          ++counters->shadow_rays;
          // Aim from the offset origin at the offset light point: reusing to_light from the
          // unshifted points can end the ray just past the light and hit the light itself.
          const vec3 shadow = lq - o;
          const float shadow_len = glm::length(shadow);
          if (!occluded(im, o, shadow / shadow_len, shadow_len, ctx))
            radiance += beta * f * l.emission * (w / light_pdf);
        }
      }
    }

    BsdfSample s;
    if (!bsdf_sample(m, wo_local, front, u_bsdf, u_choice.y, &s)) break;
    const vec3 wi = frame.to_world(s.wi);
    const float cos_g = glm::dot(wi, ng);
    // Reject directions the shading frame allows but the geometry does not (light leaks).
    if (s.wi.z > 0.f ? cos_g <= 0.f : cos_g >= 0.f) break;
    beta *= s.weight;
    specular_bounce = s.delta;
    prev_pdf = s.pdf;
    if (options.russian_roulette && depth + 1 >= kRouletteStartDepth) {
      const float q = std::min(1.f, max_component(beta));
      if (sampler.next_1d_unstratified() >= q) break;
      beta /= q;
    }
    if (!(max_component(beta) > 0.f)) break;
    origin = offset_ray_origin(hit.p, cos_g > 0.f ? ng : -ng, im.offset_abs);
    dir = wi;
    ++counters->extension_rays;
  }
  return radiance;
}

inline vec3 trace_pixel(const Tracer::Impl& im, const CameraBasis& camera,
                        const TraceOptions& options, int x, int y, int n,
                        PathCounters* counters) {
  if (n <= 0) return vec3(0.f);
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  const uint32_t seed = pixel_seed(options.seed, im.frame, uint32_t(x), uint32_t(y));
  vec3 sum(0.f);
  for (int i = 0; i < n; ++i) {
    PixelSampler sampler(seed, uint32_t(i));
    const vec2 jitter = sampler.next_2d();
    const vec3 l = trace_path(im, camera, options, sampler, float(x) + jitter.x,
                              float(y) + jitter.y, counters, ctx);
    if (is_finite(l)) {
      sum += l;
    } else {
      ++counters->nonfinite_samples;
    }
  }
  return sum / float(n);
}

}  // namespace sel
