// The selective render with a noise estimate (render --adaptive, bench hybrid@M): the saliency
// map alone assumes every pixel's samples are equally noisy, which is far from true (a glossy
// highlight or a caustic needs many more than a matte wall). In rounds:
//   1. `pilot_share` of the budget spread by the map (the square-root curve), each pixel's
//      samples traced as two halves (a pixel with one sample has one half);
//   2. the map S is computed again from the samples so far (when a re-map is given), the
//      halves' difference in display luma gives each pixel's noise v, pooled over a
//      neighbourhood as far as the pairs show real local structure
//      (selective::pooled_sample_variance), and a share of the rest of the budget tops the
//      counts up towards n ~ sqrt(S v) (selective::allocate_top_up), which minimises the error
//      weighted by S; repeated `rounds - 1` times, each top-up but the last traced as two
//      halves again so that the next estimate rests on more samples.
// The halves and the top-ups are consecutive parts of each pixel's one stratified sample
// sequence (TraceOptions::first_sample), so the image, the mean of all samples, is as well
// stratified as a single render of the final counts. The halves are then not independent and
// v is not exactly the per-sample variance, but the top-up only needs its relative values
// (its scale cancels in n ~ sqrt(S v)). With a flat map it is plain variance-adaptive
// sampling (the bench's adaptive@M baseline). docs/attention.md, "Saliency and noise".
#pragma once

#include <functional>
#include <span>

#include "core/image.h"
#include "selective/allocation.h"
#include "tracer/tracer.h"

namespace sel::selective {

struct AdaptiveOptions {
  double mean_spp = 4;      // the whole budget, both passes, per pixel
  int max_spp = 64;         // per pixel, both passes together (render --adaptive's default)
  // Of the budget, in the first pass. The first pass's samples are not lost (they are part of
  // the image) but are spread by the map alone; the second's estimate needs enough of them.
  double pilot_share = 0.7;
  int pilot_min_spp = 1;  // first pass: fewest per pixel (a pixel with one has no halves and
                          // takes its neighbours' estimate)
  // The variance estimate's local pooling radius as a fraction of the image's longer side (a
  // Gaussian's sigma: half a pixel at 900, and never less); the wide one is 8 times it, and
  // the frame's pairs decide how the two mix (selective::pooled_sample_variance). Noise changes
  // sharply at shadow and highlight edges, so pooling wider blurs what the estimate is for.
  double pool_sigma = 0.5 / 900.0;
  // Rounds in all, the first pass included: the rest of the budget is spread over rounds - 1
  // top-ups, each estimated from all the samples before it (3: 15 % and 15 % after 70 %; 2: one
  // top-up of 30 %, up to 10 % more weighted RMSE in the bench, docs/attention.md).
  int rounds = 3;
};

struct AdaptiveResult {
  ImageRGB image;
  ImageU8 counts;        // both passes
  ImageF variance;       // the pooled noise estimate v (display luma, relative)
  ImageF weights;        // the map the last top-up followed (`map`, or the last re-map)
  selective::PoolStats pool;  // the last estimate's dispersion and local trust
  double pilot_mean = 0; // the first pass's mean spp
  // Every pass's counts together: total, mean, and the held pixels (fixed).
  selective::AllocationStats allocation;
  double pilot_s = 0, estimate_s = 0, trace_s = 0;  // first pass; estimates + top-ups; their traces
  TraceStats trace;      // every pass
};

// Throws std::invalid_argument naming the option when the options are impossible (a budget
// under the pilot's least, max below the budget, a share outside (0, 1]).
void validate(const AdaptiveOptions& o);

// `map` (values in [0, 1]) weights the error; pixels in `fixed` (non-zero bytes: background,
// emitters seen directly) get pilot_min_spp and nothing more, as the selective render holds
// them. `trace` gives the seed, pass, depth and threads (its first_sample is replaced).
// `progress` (if set) gets the samples done out of the whole budget. `remap` (if set) gives
// the saliency of a render of the frame (values in [0, 1], the map's size): before each top-up
// the map is replaced by remap(the mean of every sample so far), so that the top-ups follow the
// attention of the lit frame rather than of the preview (render passes
// SelectivePipeline::rendered_map). The first pass always follows `map`.
// With `features`, every pass records the tracer's feature buffers and they are merged by the
// passes' counts into the features of the whole render.
// With `features` and `shape`, each top-up also weighs every pixel's noise by shape(the
// colour so far, the features so far, their counts): the share of the noise that the
// denoiser will leave there (render passes denoise::Stats::remaining), so that the samples go
// where the frame that is shipped, the denoised one, still needs them.
using RemapFn = std::function<ImageF(const ImageRGB& colour)>;
using NoiseShapeFn = std::function<ImageF(const ImageRGB& colour, const PixelFeatures& features,
                                          const ImageU8& counts)>;
AdaptiveResult render_adaptive(Tracer& tracer, const ImageF& map, std::span<const uint8_t> fixed,
                               const AdaptiveOptions& o, const TraceOptions& trace,
                               const ProgressFn& progress = {}, const RemapFn& remap = {},
                               PixelFeatures* features = nullptr, const NoiseShapeFn& shape = {});

}  // namespace sel::selective
