// How much memory a render will need, estimated before any work so that a frame too large for
// the machine is refused with the numbers instead of failing minutes later in whichever
// allocation comes first (the G-buffer's framebuffer, an image buffer, the denoiser).
//
// The per-pixel bytes are the sizeof of the buffers each stage allocates (memory_estimate.cpp
// says which), summed by phase: what lives for the whole run (the snapshot's GL targets and
// readbacks, the saliency engine's pyramid and maps) plus the largest of the phases that come
// and go (the trace with its features and the adaptive allocation's halves, the denoiser, the
// writers). The snapshot's targets count as main memory: llvmpipe, the renderer the snapshot
// runs on, keeps them there. Checked against measured peak RSS in docs/usage.md ("Memory").
#pragma once

#include <cstdint>
#include <string>

#include "core/scene.h"

namespace sel::selective {

// What the scene itself costs, counted from its contents (SceneFootprint of a Scene).
struct SceneSize {
  uint64_t vertices = 0;
  uint64_t triangles = 0;
  uint64_t texels = 0;            // over every texture, level 0
  uint32_t point_lights = 0;      // point and spot: a shadow cube each
  uint32_t directional_lights = 0;
};
SceneSize scene_size(const Scene& scene);

struct MemoryRequest {
  int width = 0, height = 0;
  bool selective = true;
  bool adaptive = true;  // selective only
  bool denoise = true;
  bool aovs = false;
  bool uniform_passes = false;  // uniform above 255 spp: traced in passes (Tracer::render_uniform)
  SceneSize scene;
};

// Bytes, by what they are for. Persistent parts live through the run; the trace, denoise and
// write phases follow one another, so only the largest counts towards the peak.
struct MemoryEstimate {
  uint64_t base = 0;       // the process before any frame: libraries, Embree's and GL's setup
  uint64_t scene = 0;      // meshes (scene, tracer's world copies and BVH, GL buffers), textures
  uint64_t snapshot = 0;   // G-buffer targets, readbacks, CPU buffers, shadow/environment maps
  uint64_t saliency = 0;   // the engine's pyramid and maps, the pipeline's per-pixel state
  uint64_t trace = 0;      // the image and features, and the adaptive allocation's halves
  uint64_t denoise = 0;    // the denoiser's planes, with the frame it holds
  uint64_t write = 0;      // the EXR/PNG encoders' copies
  uint64_t total() const;  // base + scene + snapshot + saliency + the largest phase
  // "image and features 3.1 GiB, snapshot 4.0 GiB, ...": the parts, largest first.
  std::string describe() const;
};

MemoryEstimate estimate_memory(const MemoryRequest& request);

// "10.2 GiB", "512 MiB": binary units, as render's --memory-limit reads them.
std::string format_bytes(uint64_t bytes);

}  // namespace sel::selective
