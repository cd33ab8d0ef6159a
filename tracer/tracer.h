// The Embree path tracer: unidirectional path tracing with next-event estimation to area lights
// and punctual lights, multiple importance sampling, Russian roulette, colour and emission
// textures, and per-pixel sample counts (see the docs/tracer.md, "How the tracer works").
//
// A Tracer is built once per scene (meshes go to Embree once); set_frame() moves animated objects
// by updating instance transforms and re-committing the top level only.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "core/image.h"
#include "core/scene.h"

namespace sel {

enum class LightSampling : uint8_t {
  kNeeMis,    // next-event estimation + BSDF sampling, combined with the power heuristic
  kBsdfOnly,  // emitters found only by BSDF-sampled rays (reference for tests); punctual
              // lights, which no ray can hit, then light nothing
};

struct TraceOptions {
  int max_depth = 8;  // scattering events per path; 0 = emitters seen directly only
  uint32_t seed = 0;  // with the frame index, fixes every random number
  int threads = 0;    // 0 = all cores
  LightSampling light_sampling = LightSampling::kNeeMis;
  bool russian_roulette = true;
  // Which pass of a render of more than 255 spp this is (render_uniform sets it): pass 0 draws
  // the numbers it always did, pass p > 0 an independent stream of its own for every pixel.
  uint32_t pass = 0;
  // Per pixel, the index of its first sample (null: 0). A render of counts n2 that starts at
  // n1 draws samples n1 .. n1 + n2 - 1 of the pixel's stream, so that several renders of one
  // (seed, pass) together are one stratified set, as a single render of n1 + n2 would be
  // (render --adaptive traces its passes so). Must match the counts' size, with n1 + n2 at
  // most 256 (the sampler's table); render() throws std::invalid_argument otherwise.
  const ImageU8* first_sample = nullptr;
};

struct TraceStats {
  double trace_s = 0;    // wall time of the render loop
  uint64_t samples = 0;  // camera paths
  uint64_t camera_rays = 0;
  uint64_t extension_rays = 0;  // bounce rays after the camera ray
  uint64_t shadow_rays = 0;
  // Samples dropped because they were NaN or infinite (a bug if > 0), the pixels they were in,
  // and the first such pixel in scanline order (-1, -1 when none). A pixel's value is the mean
  // of its finite samples.
  uint64_t nonfinite_samples = 0;
  uint64_t nonfinite_pixels = 0;
  int first_nonfinite_x = -1;
  int first_nonfinite_y = -1;
  uint64_t rays() const { return camera_rays + extension_rays + shadow_rays; }
  double rays_per_s() const { return trace_s > 0 ? double(rays()) / trace_s : 0.0; }
  // The sum of two renders' stats (passes, frames): times and counts add, and the first
  // non-finite pixel is this one's if it has one, else o's. A pixel with non-finite samples in
  // both counts twice in nonfinite_pixels.
  TraceStats& operator+=(const TraceStats& o) {
    trace_s += o.trace_s;
    samples += o.samples;
    camera_rays += o.camera_rays;
    extension_rays += o.extension_rays;
    shadow_rays += o.shadow_rays;
    nonfinite_samples += o.nonfinite_samples;
    nonfinite_pixels += o.nonfinite_pixels;
    if (first_nonfinite_x < 0) {
      first_nonfinite_x = o.first_nonfinite_x;
      first_nonfinite_y = o.first_nonfinite_y;
    }
    return *this;
  }
};

// What a render can record per pixel besides its colour, each the mean over the pixel's samples
// (all of them, finite or not), for the denoiser (src/denoise) and `render --aovs`. Features are
// taken at the path's first non-delta vertex: through mirrors, glass and smooth metal the path
// goes on, and the surface seen in the mirror is what guides the filter (as Open Image Denoise
// asks of its guides). Deterministic for the seed, frame and counts, like the colour.
struct PixelFeatures {
  // Reflectance there (kd + ks, textured, clamped to 1; glass: its tint), times the delta
  // chain's throughput; 0 for surfaces that only emit and for rays that escape to the
  // background, which scatter nothing (their light is in `emitted`).
  ImageRGB albedo;
  // The unit shading normal there, facing the ray, in world space; 0 where the first ray
  // escapes (a delta chain that escapes keeps the last delta surface's normal).
  ImageRGB normal;
  // The path's length to that vertex (the distance along the camera ray for a direct hit);
  // 0 where the first ray escapes.
  ImageF depth;
  // The light emitted towards the camera by that vertex and the delta chain before it (an
  // emitter or the background seen directly or in a mirror): the part of the colour that is no
  // Monte Carlo estimate of scattered light, which the denoiser leaves as it is.
  ImageRGB emitted;
  // The mean of the squared luminance() of each sample's colour less its emitted part: with the
  // means of the colour and of `emitted` it gives the pixel's sample variance of scattered
  // light. Only finite samples count, as for the colour.
  ImageF luma_m2;
};

// Folds `add`, the features of a render of counts `add_counts`, into `into`, those of counts
// `into_counts` (the same size; an empty `into` is taken as zero counts): each buffer becomes
// the count-weighted mean, as if one render had traced both. For renders done in parts
// (render --adaptive, passes above 255 spp).
void merge_features(PixelFeatures* into, const ImageU8& into_counts, const PixelFeatures& add,
                    const ImageU8& add_counts);

// Called from one thread at a time with the number of samples finished so far.
using ProgressFn = std::function<void(uint64_t samples_done, uint64_t samples_total)>;

class Tracer {
 public:
  // Builds acceleration structures for `scene`, which must outlive the tracer.
  explicit Tracer(const Scene& scene);
  ~Tracer();
  Tracer(const Tracer&) = delete;
  Tracer& operator=(const Tracer&) = delete;

  double build_s() const;  // time spent building BVHs and light tables in the constructor

  // Places animated objects, punctual lights and the camera for a frame; cheap (top-level
  // re-commit, and the light table when an emitter moved or a punctual light changed). The
  // view's objects and lights must be the scene's (Scene::frame_view).
  void set_frame(const FrameView& view);

  // Renders the current frame; `spp` gives each pixel's sample count (0..255; 0 leaves the
  // pixel black) and the image size. Deterministic for (seed, frame, counts) whatever `threads`.
  // With `features`, its buffers are resized to the counts and filled (costing about 3 % more
  // time); the colour is the same with or without.
  ImageRGB render(const ImageU8& spp, const TraceOptions& options, TraceStats* stats = nullptr,
                  const ProgressFn& progress = {}, PixelFeatures* features = nullptr);

  // Every pixel gets `spp` samples (0 to kMaxUniformSpp). Up to 255 this is one render() of
  // those counts. Above, the samples are traced in P = ceil(spp / 255) passes of nearly equal
  // size n_p (at most 255 each, so the per-pixel counts stay 8 bits), pass p with
  // TraceOptions::pass = p, and each pixel is sum_p n_p mean_p / spp: the mean of all spp samples,
  // accumulated in double. Memory per pixel: the image, one pass image and the 8-bit counts.
  // Deterministic for (seed, frame, spp) whatever `threads`.
  static constexpr int kMaxUniformSpp = 65536;
  ImageRGB render_uniform(int width, int height, int spp, const TraceOptions& options,
                          TraceStats* stats = nullptr, const ProgressFn& progress = {},
                          PixelFeatures* features = nullptr);

  struct Impl;  // tracer/integrator.h

  // What the ray through each pixel centre (x + 0.5, y + 0.5) hits first: the reference the
  // snapshot's model-space buffers are tested against. Row 0 at the top.
  struct PrimaryHit {
    int32_t object = -1;  // -1: nothing
    float t = INFINITY;   // distance along the unit ray
    vec3 dir{0.f};        // the unit ray direction
    vec3 p{0.f};          // world-space hit point
  };
  std::vector<PrimaryHit> primary_hits(int width, int height) const;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace sel
