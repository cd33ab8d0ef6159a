// Snapshot cost per bundled scene at 900x900, readbacks included, after a warm-up frame
// (llvmpipe compiles its shaders on the first draw): the whole shaded preview of a still
// (BM_Preview, the targets: Cornell 15 ms, tables 150 ms, corridor 300 ms, kitchen
// 500 ms) and of an animation's frames (BM_PreviewAnimation, shadow faces kept across frames),
// the model-space buffers alone (BM_SnapshotBuffers), and visible pixels per object alone
// (BM_CountVisible).
//
//   ./build/bench/snapshot_bench
#include <benchmark/benchmark.h>

#include <map>
#include <memory>
#include <string>

#include "core/scene_load.h"
#include "bundled_scenes.h"
#include "snapshot/snapshot.h"

namespace sel {
namespace {

const Scene& scene(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Scene>> cache;
  auto& s = cache[name];
  if (!s) s = std::make_unique<Scene>(bench::load_bundled_scene(name));
  return *s;
}

// animation: consecutive frames from the middle one, shadow faces kept across frames (what an
// animation render does); otherwise the middle frame again and again with nothing kept (what
// a still costs).
void run(benchmark::State& state, const std::string& name, VisibilityMethod visibility,
         bool shade, bool animation = false) {
  const Scene& s = scene(name);
  SnapshotOptions options;
  options.shade = shade;
  options.reuse_shadow_maps = animation;
  Snapshot snap(s, options);
  const int first = s.frame_count / 2;
  SnapshotBuffers b;
  // Warm-up: shader compiles, buffer allocation (and, animating, the first frame's faces).
  snap.render(s.frame_view(first), 900, 900, &b, visibility);
  SnapshotStats stats;
  double draw = 0, readback = 0, shadow = 0, reflections = 0, shading = 0, fill = 0;
  int frame = first;
  for (auto _ : state) {
    if (animation) frame = frame + 1 < s.frame_count ? frame + 1 : first;
    snap.render(s.frame_view(frame), 900, 900, &b, visibility, &stats);
    benchmark::DoNotOptimize(b.object_id.data());
    draw += stats.draw_s;
    readback += stats.readback_s;
    shadow += stats.shadow_s;
    reflections += stats.environment_s;
    shading += stats.shade_s;
    fill += stats.fill_s;
  }
  const double n = double(state.iterations());
  state.counters["gbuffer_ms"] = 1e3 * (draw + readback) / n;
  state.counters["readback_ms"] = 1e3 * readback / n;
  state.counters["triangles"] = double(s.triangle_count());
  if (!shade) return;
  state.counters["shadow_ms"] = 1e3 * shadow / n;
  state.counters["reflect_ms"] = 1e3 * reflections / n;
  state.counters["shade_ms"] = 1e3 * shading / n;
  state.counters["fill_ms"] = 1e3 * fill / n;
  state.counters["lights"] = stats.lights_used;
  state.counters["shadow_faces"] = stats.shadow_faces;
  state.counters["faces_kept"] = stats.shadow_faces_reused;
  state.counters["shadow_tris"] = double(stats.shadow_triangles);
}

void BM_Preview(benchmark::State& state, const char* name) {
  run(state, name, VisibilityMethod::kHistogram, true);
}
void BM_PreviewAnimation(benchmark::State& state, const char* name) {
  run(state, name, VisibilityMethod::kHistogram, true, true);
}
void BM_SnapshotBuffers(benchmark::State& state, const char* name) {
  run(state, name, VisibilityMethod::kHistogram, false);
}
void BM_SnapshotBuffersQueries(benchmark::State& state, const char* name) {
  run(state, name, VisibilityMethod::kQueries, false);
}

// The visibility pass alone (Snapshot::count_visible), what habituation's history costs per
// earlier frame.
void BM_CountVisible(benchmark::State& state, const char* name) {
  const Scene& s = scene(name);
  SnapshotOptions options;
  options.shade = false;
  Snapshot snap(s, options);
  std::vector<uint64_t> counts;
  const int middle = s.frame_count / 2;
  snap.count_visible(s.frame_view(middle), 900, 900, &counts);  // warm-up
  for (auto _ : state) {
    snap.count_visible(s.frame_view(middle), 900, 900, &counts);
    benchmark::DoNotOptimize(counts.data());
  }
}

BENCHMARK_CAPTURE(BM_Preview, cornell, "cornell")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Preview, test_room, "test_room")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Preview, corridor, "corridor")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Preview, tables, "tables")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Preview, kitchen, "kitchen")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Preview, courtyard, "courtyard")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PreviewAnimation, test_room, "test_room")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PreviewAnimation, corridor, "corridor")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PreviewAnimation, tables, "tables")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PreviewAnimation, courtyard, "courtyard")->Unit(benchmark::kMillisecond);

BENCHMARK_CAPTURE(BM_SnapshotBuffers, cornell, "cornell")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SnapshotBuffers, test_room, "test_room")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SnapshotBuffers, corridor, "corridor")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SnapshotBuffers, tables, "tables")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SnapshotBuffers, kitchen, "kitchen")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SnapshotBuffers, courtyard, "courtyard")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SnapshotBuffersQueries, tables, "tables")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CountVisible, cornell, "cornell")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CountVisible, test_room, "test_room")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CountVisible, corridor, "corridor")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CountVisible, tables, "tables")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CountVisible, kitchen, "kitchen")->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace sel

BENCHMARK_MAIN();
