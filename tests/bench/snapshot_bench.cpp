// Snapshot cost per bundled scene at 900x900: the model-space pass (ids, depth, motion) with
// readback, after a warm-up frame (llvmpipe compiles its shaders on the first draw).
//
//   ./build/bench/snapshot_bench
#include <benchmark/benchmark.h>

#include <map>
#include <memory>
#include <string>

#include "core/scene_load.h"
#include "snapshot/snapshot.h"

namespace sel {
namespace {

const Scene& scene(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Scene>> cache;
  auto& s = cache[name];
  if (!s) s = std::make_unique<Scene>(load_scene(SELECTIVE_SOURCE_DIR "/scenes/" + name + ".json"));
  return *s;
}

void run(benchmark::State& state, const std::string& name, VisibilityMethod visibility) {
  const Scene& s = scene(name);
  Snapshot snap(s);
  const FrameView view = s.frame_view(s.frame_count / 2);
  SnapshotBuffers b;
  snap.render(view, 900, 900, &b, visibility);  // warm-up: shader compiles, buffer allocation
  SnapshotStats stats;
  double draw = 0, readback = 0;
  for (auto _ : state) {
    snap.render(view, 900, 900, &b, visibility, &stats);
    benchmark::DoNotOptimize(b.object_id.data());
    draw += stats.draw_s;
    readback += stats.readback_s;
  }
  state.counters["draw_ms"] = 1e3 * draw / double(state.iterations());
  state.counters["readback_ms"] = 1e3 * readback / double(state.iterations());
  state.counters["triangles"] = double(s.triangle_count());
}

void BM_SnapshotBuffers(benchmark::State& state, const char* name) {
  run(state, name, VisibilityMethod::kHistogram);
}
void BM_SnapshotBuffersQueries(benchmark::State& state, const char* name) {
  run(state, name, VisibilityMethod::kQueries);
}

BENCHMARK_CAPTURE(BM_SnapshotBuffers, cornell, "cornell")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SnapshotBuffers, test_room, "test_room")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SnapshotBuffers, corridor, "corridor")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SnapshotBuffers, tables, "tables")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SnapshotBuffers, kitchen, "kitchen")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SnapshotBuffersQueries, tables, "tables")->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace sel

BENCHMARK_MAIN();
