// The selective pipeline of one frame before the trace: snapshot -> saliency map -> sample
// counts. Shared by `render`, `saliency` (the maps alone) and the selective benchmark. Keeps the snapshot, the saliency
// engine and each object's time on screen across frames, so frames must be asked for in order;
// a sequence that starts at frame N draws frames 0..N-1 for visibility first (start()), which
// makes a shard's frames equal a full run's.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/scene.h"
#include "saliency/saliency.h"
#include "selective/allocation.h"
#include "selective/screen_time.h"
#include "snapshot/snapshot.h"

namespace sel::selective {

struct SelectiveFrame {
  ImageU8 counts;
  selective::AllocationStats allocation;
  saliency::Stats saliency;  // empty states when the map came from outside
  SnapshotStats snapshot;
  double snapshot_s = 0, saliency_s = 0, allocation_s = 0;
  std::string channels;  // each channel's state, e.g. "rg, ..., motion (still frame)"
};

class SelectivePipeline {
 public:
  // Throws GlError when OSMesa cannot give the snapshot's context.
  SelectivePipeline(const Scene& scene, int width, int height, const saliency::Options& model,
                    const selective::AllocationOptions& allocation);
  ~SelectivePipeline();

  // Frames before `first` counted for habituation (visibility only), if habituation is used;
  // `on_frame` (if set) after each with the number done.
  void start(int first, const std::function<void(int)>& on_frame = {});
  // Frame `f` (the next in order): the snapshot and its saliency maps (maps()), without the
  // allocation. `out` gets the snapshot and saliency parts.
  void map(int f, SelectiveFrame* out);
  // Frame `f` (the next in order): its counts. `map`, if given, replaces the saliency map.
  // Without `allocate` only the held pixels (fixed()) are found, for a caller that allocates
  // itself (render --adaptive); out->counts stays empty.
  void frame(int f, SelectiveFrame* out, const ImageF* map = nullptr, bool allocate = true);
  // Counts for `map` with other allocation options, holding the last frame's background and
  // directly seen emitters at o.min_spp as frame() does (frame() must have run).
  ImageU8 reallocate(const ImageF& map, const selective::AllocationOptions& o,
                     selective::AllocationStats* stats = nullptr) const;
  // The saliency of `colour` (a render of the frame frame() or map() last made, e.g. a
  // reference) with that frame's depth, motion and ids, the pipeline's model and no time on
  // screen: the weights that judge a render of the frame (compare, bench, pairs), so that a
  // render is not judged by the map that guided it.
  ImageF judging_map(std::span<const vec3> colour) const;
  // The last frame's map as map() or frame() computed it (the same model, depth, motion, ids
  // and time on screen), but of `colour`, a render of that frame, in place of the snapshot's
  // shading: render --adaptive re-maps from its first pass, which has the lighting the preview
  // lacks (shadows, indirect light, glossy highlights). frame() must have computed a map.
  ImageF rendered_map(std::span<const vec3> colour);
  // A frame not rendered (complete already): its visibility still counts for habituation.
  void skip(int f);

  bool still() const { return still_; }
  // The last frame's held pixels (background, emitters seen directly): one byte per pixel.
  std::span<const uint8_t> fixed() const { return fixed_; }
  const saliency::Maps& maps() const { return maps_; }
  const SnapshotBuffers& buffers() const { return buffers_; }

 private:
  void snapshot_and_map(int f, SelectiveFrame* out, bool compute_map);
  // The model's composite of `colour` with the last frame's depth, motion and ids and these
  // seconds on screen per object.
  ImageF composite_of(std::span<const vec3> colour, std::span<const float> seconds,
                      saliency::Engine& engine) const;

  const Scene& scene_;
  int width_, height_;
  saliency::Options model_;
  selective::AllocationOptions allocation_;
  bool still_, habituation_;
  Snapshot snapshot_;
  std::unique_ptr<Snapshot> visibility_;
  saliency::Engine engine_;
  saliency::Maps maps_;
  SnapshotBuffers buffers_;
  ScreenTime screen_;
  std::vector<float> seconds_;  // the last map's time on screen per object
  std::vector<bool> emitter_;
  std::vector<uint8_t> fixed_;
};

}  // namespace sel::selective
