#include "selective/screen_time.h"

#include <stdexcept>

#include "snapshot/snapshot.h"

namespace sel::selective {

void ScreenTime::add_frame(std::span<const uint64_t> visible_pixels) {
  if (visible_pixels.size() != frames_on_screen_.size())
    throw std::invalid_argument("ScreenTime: a frame's counts do not match the scene's objects");
  for (size_t i = 0; i < visible_pixels.size(); ++i) frames_on_screen_[i] += visible_pixels[i] > 0;
  ++frames_;
}

std::vector<float> ScreenTime::seconds(float fps) const {
  std::vector<float> s(frames_on_screen_.size());
  for (size_t i = 0; i < s.size(); ++i) s[i] = float(frames_on_screen_[i]) / fps;
  return s;
}

ScreenTime screen_time_before(const Scene& scene, int frame, int width, int height,
                              const std::function<void(int)>& on_frame) {
  ScreenTime t(scene.objects.size());
  if (frame <= 0) return t;
  SnapshotOptions options;
  options.shade = false;
  Snapshot snap(scene, options);
  std::vector<uint64_t> visible;
  for (int f = 0; f < frame; ++f) {
    snap.count_visible(scene.frame_view(f), width, height, &visible);
    t.add_frame(visible);
    if (on_frame) on_frame(f + 1);
  }
  return t;
}

}  // namespace sel::selective
