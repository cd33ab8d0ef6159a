// The snapshot: a rasterized preview of one frame, drawn with OSMesa (llvmpipe) into CPU
// buffers that line up pixel for pixel with the tracer's image (same camera model, same pixel
// centres, row 0 at the top).
//
// Built so far (issue #3, first part): the model-space buffers (object id, linear view depth,
// screen motion) and per-object visibility counts, from an id-buffer histogram or from
// occlusion queries. Not built yet: the shaded preview colour (materials, shadow maps, cube
// environment maps, ambient term).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "core/scene.h"

namespace sel {

enum class VisibilityMethod {
  kHistogram,  // count the id buffer's pixels per object (cheap with many objects)
  kQueries,    // the paper's way: depth pre-pass, then one occlusion query per object
};

struct SnapshotBuffers {
  int width = 0;
  int height = 0;
  // Per pixel, row 0 at the top.
  std::vector<uint32_t> object_id;  // object index + 1; 0 where no object covers the centre
  std::vector<float> depth;         // linear view depth (along the view axis); +inf on background
  std::vector<vec2> motion;         // raster position now minus in the previous frame, in pixels
                                    // (x right, y down); 0 on background
  // Per object: pixels whose centre it covers, and whether it was drawn at all.
  std::vector<uint64_t> visible_pixels;
};

struct SnapshotStats {
  double draw_s = 0;      // GL work (finished), readback excluded
  double readback_s = 0;  // copying the buffers to the CPU
  uint64_t triangles_drawn = 0;
  uint32_t objects_drawn = 0;
  uint32_t occlusion_queries = 0;
};

class Snapshot {
 public:
  // Creates the GL context and uploads every mesh once. Throws GlError when OSMesa lacks what
  // the snapshot needs.
  explicit Snapshot(const Scene& scene);
  ~Snapshot();
  Snapshot(const Snapshot&) = delete;
  Snapshot& operator=(const Snapshot&) = delete;

  // The buffers of `view` at width x height into `out`, whose vectors are reused: per-frame
  // work should not allocate (fresh pages cost ~8 us each on these machines).
  void render(const FrameView& view, int width, int height, SnapshotBuffers* out,
              VisibilityMethod visibility = VisibilityMethod::kHistogram,
              SnapshotStats* stats = nullptr);
  // The same, into new buffers.
  SnapshotBuffers render(const FrameView& view, int width, int height,
                         VisibilityMethod visibility = VisibilityMethod::kHistogram,
                         SnapshotStats* stats = nullptr);

  std::string renderer() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sel
