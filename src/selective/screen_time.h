// Seconds each object has been on screen before a frame, the habituation channel's input.
// An object is on screen in a frame when the centre of at least one pixel of that frame's
// snapshot sees it (its visible-pixel count is above 0); its time is the number of such frames
// before the frame, divided by the frame rate. Because the time at frame N depends only on
// frames 0..N-1, any frame can be computed alone: screen_time_before() draws the earlier frames
// for visibility only (Snapshot::count_visible: ids and depth, no shading).
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "core/scene.h"

namespace sel::selective {

class ScreenTime {
 public:
  explicit ScreenTime(size_t objects) : frames_on_screen_(objects, 0) {}
  // One frame's visible pixels per object, in frame order.
  void add_frame(std::span<const uint64_t> visible_pixels);
  int frames() const { return frames_; }
  std::vector<float> seconds(float fps) const;

 private:
  std::vector<uint32_t> frames_on_screen_;
  int frames_ = 0;
};

// Frames 0..frame-1 of `scene` at width x height, drawn for visibility only. `on_frame` (if set)
// is called after each with the number of frames done, for progress.
ScreenTime screen_time_before(const Scene& scene, int frame, int width, int height,
                              const std::function<void(int)>& on_frame = {});

}  // namespace sel::selective
