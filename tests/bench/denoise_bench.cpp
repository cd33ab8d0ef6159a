// The denoiser's cost against the trace it cleans: per bundled scene at 900x900, the uniform
// 4 spp trace of the middle frame (with its feature buffers) and the denoising of it, on all
// cores. The bar: denoising takes at most the 4 spp trace's time. The memory per pixel
// is reported as a counter (bytes_per_pixel, the denoiser's working set).
//
//   build/bench/denoise_bench --benchmark_filter=test_room
#include <benchmark/benchmark.h>

#include <map>
#include <memory>

#include "bundled_scenes.h"
#include "denoise/denoise.h"
#include "tracer/tracer.h"

namespace {

using namespace sel;

constexpr int kSide = 900;

struct Frame {
  Scene scene;
  std::unique_ptr<Tracer> tracer;
  ImageU8 counts;
  ImageRGB colour;
  PixelFeatures features;
};

Frame& frame(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Frame>> cache;
  auto& f = cache[name];
  if (!f) {
    f = std::make_unique<Frame>();
    f->scene = bench::load_bundled_scene(name);
    f->tracer = std::make_unique<Tracer>(f->scene);
    f->tracer->set_frame(f->scene.frame_view(f->scene.frame_count / 2));
    f->counts = ImageU8(kSide, kSide, 4);
    f->colour = f->tracer->render(f->counts, TraceOptions{}, nullptr, {}, &f->features);
  }
  return *f;
}

void BM_Trace4spp(benchmark::State& state, const std::string& name) {
  Frame& f = frame(name);
  for (auto _ : state) benchmark::DoNotOptimize(f.tracer->render(f.counts, TraceOptions{}));
}

void BM_Trace4sppWithFeatures(benchmark::State& state, const std::string& name) {
  Frame& f = frame(name);
  PixelFeatures features;
  for (auto _ : state)
    benchmark::DoNotOptimize(f.tracer->render(f.counts, TraceOptions{}, nullptr, {}, &features));
}

void BM_Denoise(benchmark::State& state, const std::string& name) {
  Frame& f = frame(name);
  const denoise::Input in{&f.colour,         &f.features.albedo,  &f.features.normal,
                          &f.features.depth, &f.features.emitted, &f.features.luma_m2,
                          &f.counts};
  denoise::Stats st;
  for (auto _ : state) benchmark::DoNotOptimize(denoise::denoise(in, {}, &st));
  state.counters["bytes_per_pixel"] = double(st.bytes) / double(kSide * kSide);
}

const bool registered = [] {
  for (const char* name : bench::kBundledScenes) {
    benchmark::RegisterBenchmark((std::string("BM_Trace4spp/") + name).c_str(), BM_Trace4spp,
                                 std::string(name))
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    benchmark::RegisterBenchmark((std::string("BM_Trace4sppWithFeatures/") + name).c_str(),
                                 BM_Trace4sppWithFeatures, std::string(name))
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    benchmark::RegisterBenchmark((std::string("BM_Denoise/") + name).c_str(), BM_Denoise,
                                 std::string(name))
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
  return true;
}();

}  // namespace

BENCHMARK_MAIN();
