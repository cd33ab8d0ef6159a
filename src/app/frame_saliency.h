// The saliency engine's input from a snapshot frame: the wiring between snapshot/ and
// saliency/, which know nothing of each other.
#pragma once

#include <span>

#include "saliency/saliency.h"
#include "snapshot/snapshot.h"

namespace sel::app {

// Views of `b`'s buffers (b and screen_time must outlive the result). `colour` replaces the
// preview's colour when given (e.g. a path-traced image of the same frame).
inline saliency::Input saliency_input(const SnapshotBuffers& b, std::span<const float> screen_time,
                                      bool still, std::span<const vec3> colour = {}) {
  saliency::Input in;
  in.width = b.width;
  in.height = b.height;
  in.rgb = colour.empty() ? std::span<const vec3>(b.colour) : colour;
  in.depth = b.depth;
  in.motion = b.motion;
  in.object_id = b.object_id;
  in.screen_time = screen_time;
  in.still = still;
  return in;
}

}  // namespace sel::app
