// A 64-bit fingerprint of what a scene renders (FNV-1a over its content, field by field so that
// padding bytes never enter): geometry, materials, textures, lights, camera and animation, not
// names, paths or formatting. Two scenes with the same hash render the same images. The bench
// keys its cached references on it, and render --resume compares it with the one a frame was
// rendered from.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/scene.h"

namespace sel {

class ContentHash {
 public:
  void bytes(const void* p, size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) h_ = (h_ ^ b[i]) * 1099511628211ull;
  }
  // Scalars and glm vectors (no padding inside either).
  template <class T>
  void value(const T& v) {
    bytes(&v, sizeof v);
  }
  template <class T>
  void array(const std::vector<T>& v) {
    value(v.size());
    if (!v.empty()) bytes(v.data(), v.size() * sizeof(T));
  }
  uint64_t digest() const { return h_; }

 private:
  uint64_t h_ = 1469598103934665603ull;
};

// The whole scene, every frame: meshes, object and light tracks, materials, textures, the
// camera track, frame count, rate and background (not Scene::settings: a render's own size,
// samples and depth are its settings).
uint64_t scene_content_hash(const Scene& scene);

// One frame as the renderer sees it (cameras, transforms, lights, this frame and the last).
void hash_frame_view(const FrameView& view, ContentHash* h);

// "0123456789abcdef".
std::string hex64(uint64_t v);

}  // namespace sel
