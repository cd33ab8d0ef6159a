// The saliency engine's input from a snapshot frame: the wiring between snapshot/ and
// saliency/, which know nothing of each other.
#pragma once

#include <span>
#include <string>

#include "saliency/saliency.h"
#include "snapshot/snapshot.h"

namespace sel::selective {

// A still: one frame, or nothing moves. It has no motion or habituation channel.
inline bool is_still(const Scene& scene) { return scene.frame_count == 1 || !scene.animated(); }

// Each channel's name, with its state when not computed: "rg, ..., motion (still frame)".
inline std::string channel_summary(const saliency::Stats& st) {
  std::string s;
  for (int c = 0; c < saliency::kChannelCount; ++c) {
    if (!s.empty()) s += ", ";
    s += std::string(saliency::kChannelNames[size_t(c)]);
    if (st.state[size_t(c)] != saliency::ChannelState::kComputed)
      s += " (" + std::string(saliency::state_name(st.state[size_t(c)])) + ")";
  }
  return s;
}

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

}  // namespace sel::selective
