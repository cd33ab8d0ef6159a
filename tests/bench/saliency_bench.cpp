// Saliency map cost at 900x900 on the snapshot buffers of a bundled scene's middle frame:
// all seven channels (issue #4's target: 10 ms on 2 cores), the image-space channels alone
// (target 6 ms), and each stage's share (counters, from the engine's own stage timers: the
// pyramid and the centre-surround kernels); then the sample allocation from that map (the
// paper's mapping, the budget mode's bisection, and with smoothing and the jump cap).
//
//   ./build/bench/saliency_bench
#include <benchmark/benchmark.h>

#include <time.h>

#include <map>
#include <memory>
#include <string>

#include "bundled_scenes.h"
#include "core/scene_load.h"
#include "saliency/saliency.h"
#include "selective/allocation.h"
#include "selective/frame_saliency.h"
#include "snapshot/snapshot.h"

namespace sel {

using namespace sel::selective;  // the method (src/selective)
namespace {

struct Frame {
  SnapshotBuffers buffers;
  std::vector<float> screen_time;
};

// The scene's middle frame, and screen times as if every object had been on screen for half
// the frames before it (the values do not change the cost).
const Frame& frame(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Frame>> cache;
  auto& f = cache[name];
  if (!f) {
    f = std::make_unique<Frame>();
    const Scene s = bench::load_bundled_scene(name);
    Snapshot snap(s);
    const int middle = s.frame_count / 2;
    f->buffers = snap.render(s.frame_view(middle), 900, 900);
    f->screen_time.assign(s.objects.size(), 0.5f * float(middle) / s.fps);
  }
  return *f;
}

// What the renderer computes: the attention model's composite without the full-resolution
// channel maps; `channel_maps` adds them (what `selective saliency` exports); `classic` is the
// paper's model (issue 4's targets were set on it).
void run(benchmark::State& state, const std::string& name, bool model_space,
         bool channel_maps = false, bool classic = false) {
  const Frame& f = frame(name);
  const saliency::Input in = selective::saliency_input(f.buffers, f.screen_time, false);
  saliency::Options o = classic ? saliency::Options::classic() : saliency::Options{};
  o.channel_maps = channel_maps;
  if (!model_space)
    for (saliency::Channel c : {saliency::Channel::kMotion, saliency::Channel::kDepth,
                                saliency::Channel::kHabituation})
      o.weights[size_t(c)] = 0.f;
  saliency::Engine engine;
  saliency::Maps maps;
  saliency::Stats st;
  engine.compute(in, o, &maps, &st);  // warm-up: buffers sized
  double pyramid = 0, cs = 0, model = 0, composite = 0;
  // CPU time of every thread: what the map costs in work, steadier than wall time when other
  // jobs share the two cores (wall = cpu / cores busy).
  auto process_cpu = [] {
    timespec t{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
  };
  const double cpu0 = process_cpu();
  for (auto _ : state) {
    engine.compute(in, o, &maps, &st);
    benchmark::DoNotOptimize(maps.composite.pixels.data());
    pyramid += st.tonemap_pyramid_s;
    cs += st.centre_surround_s;
    model += st.model_s;
    composite += st.composite_s;
  }
  const double n = double(state.iterations());
  state.counters["cpu_ms"] = 1e3 * (process_cpu() - cpu0) / n;
  state.counters["pyramid_ms"] = 1e3 * pyramid / n;
  state.counters["centre_surround_ms"] = 1e3 * cs / n;
  state.counters["model_ms"] = 1e3 * model / n;
  state.counters["composite_ms"] = 1e3 * composite / n;
  int computed = 0;
  for (auto s : st.state) computed += s == saliency::ChannelState::kComputed;
  state.counters["channels"] = computed;
}

void BM_SaliencyAll(benchmark::State& state, const char* name) { run(state, name, true); }
void BM_SaliencyImageSpace(benchmark::State& state, const char* name) { run(state, name, false); }
void BM_SaliencyAllWithChannelMaps(benchmark::State& state, const char* name) {
  run(state, name, true, true);
}
void BM_SaliencyClassicAll(benchmark::State& state, const char* name) {
  run(state, name, true, true, true);
}

BENCHMARK_CAPTURE(BM_SaliencyAll, corridor, "corridor")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_SaliencyAll, test_room, "test_room")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_SaliencyAll, courtyard, "courtyard")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_SaliencyImageSpace, corridor, "corridor")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_SaliencyImageSpace, cornell, "cornell")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_SaliencyAllWithChannelMaps, corridor, "corridor")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_SaliencyClassicAll, corridor, "corridor")->Unit(benchmark::kMillisecond)->UseRealTime();

// The corridor's composite map, once.
const ImageF& corridor_map() {
  static const ImageF map = [] {
    const Frame& f = frame("corridor");
    saliency::Engine engine;
    saliency::Maps maps;
    engine.compute(selective::saliency_input(f.buffers, f.screen_time, false), saliency::Options{}, &maps);
    return maps.composite;
  }();
  return map;
}

void BM_Allocate(benchmark::State& state, float mean, float smooth, int jump) {
  const ImageF& map = corridor_map();
  selective::AllocationOptions o;
  o.mean_spp = mean;
  o.smooth = smooth;
  o.max_jump = jump;
  selective::AllocationStats st;
  for (auto _ : state) {
    const ImageU8 counts = selective::allocate(map, o, {}, &st);
    benchmark::DoNotOptimize(counts.pixels.data());
  }
  state.counters["mean_spp"] = st.mean;
}
BENCHMARK_CAPTURE(BM_Allocate, paper, 0.f, 0.f, 0)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Allocate, budget4, 4.f, 0.f, 0)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Allocate, budget4_smooth_jump, 4.f, 1.5f, 4)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// render --adaptive's second stage at 900x900: the noise estimate from two half images (the
// corridor map and a shifted copy stand in for the halves' display luma) and the top-up of
// 30 % of a 4 spp budget over a first pass of the map's square root.
void BM_AdaptiveEstimate(benchmark::State& state, bool estimate, bool top_up) {
  const ImageF& map = corridor_map();
  ImageF b = map;
  for (size_t i = 1; i < b.size(); ++i) b.pixels[i] = map.pixels[i - 1];
  selective::AllocationOptions o;
  o.mean_spp = 2.8f;
  o.max_spp = 64;
  o.curve = selective::AllocationOptions::Curve::kSqrt;
  const ImageU8 pilot = selective::allocate(map, o);
  ImageU8 na(map.width, map.height), nb(map.width, map.height);
  for (size_t i = 0; i < pilot.size(); ++i) {
    na.pixels[i] = uint8_t((pilot.pixels[i] + 1) / 2);
    nb.pixels[i] = uint8_t(pilot.pixels[i] / 2);
  }
  const uint64_t left = uint64_t(1.2 * double(map.size()));
  selective::AllocationStats st;
  ImageF v = selective::pooled_sample_variance(map, b, na, nb, 1.f);
  for (auto _ : state) {
    if (estimate) v = selective::pooled_sample_variance(map, b, na, nb, 1.f);
    if (top_up) {
      const ImageU8 top = selective::allocate_top_up(map, v, pilot, {}, left, 64, &st);
      benchmark::DoNotOptimize(top.pixels.data());
    }
    benchmark::DoNotOptimize(v.pixels.data());
  }
  if (top_up) state.counters["top_up_spp"] = st.mean;
}
BENCHMARK_CAPTURE(BM_AdaptiveEstimate, both, true, true)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_AdaptiveEstimate, estimate, true, false)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_AdaptiveEstimate, top_up, false, true)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace sel

BENCHMARK_MAIN();
