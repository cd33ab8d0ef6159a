// Tracer throughput: the full path tracer on the Cornell box (900x900, 16 spp, max depth 8), and
// a bare Embree loop tracing random rays in the same scene, so that the integrator's overhead
// over ray casting is a ratio measured in one run.
//
//   ./build/bench/tracer_bench                      (all)
//   ./build/bench/tracer_bench --benchmark_filter=Cornell
#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <cstring>
#include <random>

#include "core/scene_load.h"
#include "tracer/sampler.h"
#include "tracer/tracer.h"

namespace sel {
namespace {

const Scene& cornell() {
  static const Scene scene = load_scene(SELECTIVE_SOURCE_DIR "/scenes/cornell.json");
  return scene;
}

void BM_CornellPathTrace(benchmark::State& state) {
  const Scene& scene = cornell();
  Tracer tracer(scene);
  const int size = int(state.range(0)), spp = int(state.range(1));
  TraceOptions opt;
  opt.max_depth = 8;
  TraceStats total;
  for (auto _ : state) {
    TraceStats stats;
    ImageRGB img = tracer.render_uniform(size, size, spp, opt, &stats);
    benchmark::DoNotOptimize(img.pixels.data());
    total.trace_s += stats.trace_s;
    total.camera_rays += stats.camera_rays;
    total.extension_rays += stats.extension_rays;
    total.shadow_rays += stats.shadow_rays;
  }
  state.counters["rays_per_s"] = total.rays_per_s();
  state.counters["rays_per_sample"] =
      double(total.rays()) / double(total.camera_rays ? total.camera_rays : 1);
  state.counters["shadow_frac"] = double(total.shadow_rays) / double(total.rays());
}
BENCHMARK(BM_CornellPathTrace)->Args({900, 16})->Unit(benchmark::kMillisecond)->UseRealTime()
    ->Iterations(3);

// The bare loop: Embree scene of the same triangles, rays with origins uniform in the box's
// bounds and uniform directions (incoherent, like bounce rays), closest hit, two threads.
void BM_CornellBareEmbreeRandomRays(benchmark::State& state) {
  const Scene& scene = cornell();
  RTCDevice device = rtcNewDevice(nullptr);
  RTCScene rs = rtcNewScene(device);
  for (const Object& o : scene.objects) {
    const mat4 m = o.track.at(0.f).matrix();
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 12, o.mesh.positions.size()));
    for (size_t i = 0; i < o.mesh.positions.size(); ++i) {
      const vec3 p = vec3(m * vec4(o.mesh.positions[i], 1.f));
      v[3 * i] = p.x;
      v[3 * i + 1] = p.y;
      v[3 * i + 2] = p.z;
    }
    auto* idx = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 12, o.mesh.triangles.size()));
    std::memcpy(idx, o.mesh.triangles.data(), o.mesh.triangles.size() * 12);
    rtcCommitGeometry(g);
    rtcAttachGeometry(rs, g);
    rtcReleaseGeometry(g);
  }
  rtcCommitScene(rs);
  const Bounds b = scene.bounds(0);
  constexpr int kRaysPerTask = 1 << 16, kTasks = 256;
  uint64_t rays = 0;
  std::atomic<uint64_t> hits{0};
  for (auto _ : state) {
    tbb::parallel_for(0, kTasks, [&](int task) {
      RTCIntersectContext ctx;
      rtcInitIntersectContext(&ctx);
      uint32_t h = 0;
      for (int i = 0; i < kRaysPerTask; ++i) {
        const uint32_t s = hash_combine(uint32_t(task), uint32_t(i));
        const vec2 a = sobol_2d(0, s), c = sobol_2d(0, s ^ 0x9e3779b9U);
        const float z = 1.f - 2.f * c.x, r = std::sqrt(std::max(0.f, 1.f - z * z));
        const float phi = 6.2831853f * c.y;
        const vec3 o = b.lo + b.extent() * vec3(a.x, a.y, u32_to_unit_float(hash_u32(s)));
        RTCRayHit rh;
        rh.ray.org_x = o.x;
        rh.ray.org_y = o.y;
        rh.ray.org_z = o.z;
        rh.ray.dir_x = r * std::cos(phi);
        rh.ray.dir_y = r * std::sin(phi);
        rh.ray.dir_z = z;
        rh.ray.tnear = 0.f;
        rh.ray.tfar = INFINITY;
        rh.ray.time = 0.f;
        rh.ray.mask = 0xffffffffU;
        rh.ray.flags = 0;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(rs, &ctx, &rh);
        h += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
      }
      hits += h;
    });
    rays += uint64_t(kRaysPerTask) * kTasks;
  }
  state.counters["rays_per_s"] = benchmark::Counter(double(rays), benchmark::Counter::kIsRate);
  state.counters["hit_frac"] = double(hits.load()) / double(rays);
  rtcReleaseScene(rs);
  rtcReleaseDevice(device);
}
BENCHMARK(BM_CornellBareEmbreeRandomRays)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace sel

BENCHMARK_MAIN();
