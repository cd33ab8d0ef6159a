// Samples per pixel from a saliency map: the paper's mapping n = min + round(S (max - min))
// (with min 1 and max 16 its n = 1 + round(S (max - 1))), or a budget that scales the map to a
// requested mean; optionally smoothed and with a cap on the jump between neighbouring pixels
// (a large step in sampling between an object and its background shows as a halo of different
// noise). Pure functions on plain images, like the rest of saliency/.
#pragma once

#include <cstdint>
#include <span>

#include "core/image.h"

namespace sel::selective {

struct AllocationOptions {
  int min_spp = 1;
  int max_spp = 16;      // at most 255 (the tracer's per-pixel counts are 8 bits)
  float mean_spp = 0.f;  // > 0: budget mode, the total is this times the pixel count
  float smooth = 0.f;    // > 0: the map blurred by a Gaussian of this sigma (pixels) first
  int max_jump = 0;      // > 0: 8-neighbours differ by at most this many samples
  // Divide the map by its maximum first, so that the most salient pixel gets max_spp (the
  // paper's maps are normalised to [0, 1]); a map whose maximum is under 0.05 is left as it is
  // (stretching it would turn noise into samples).
  bool stretch = false;
  // The allocation curve: samples from S itself (the paper's linear mapping) or from sqrt(S).
  // The square root is Lagrange's optimum n ~ sqrt(w) for an error weighted by w = S with
  // flat per-sample variance; the linear curve puts more on the peaks (docs/benchmarks.md,
  // "Allocation curve").
  enum class Curve { kLinear, kSqrt };
  Curve curve = Curve::kLinear;
};

struct AllocationStats {
  uint64_t total = 0;   // samples
  double mean = 0;      // total / pixels
  double scale = 1;     // the budget mode's factor on S (1 for the paper's mapping)
  double lift = 0;      // budget mode: what was added to every free pixel's S (0 unless the map
                        // could not reach the budget alone, e.g. a black preview)
  uint64_t fixed = 0;   // pixels held at min_spp by the caller's mask
  uint64_t raised = 0;  // pixels the jump cap raised
};

// Throws std::invalid_argument naming the option (min < 1, max < min, max > 255, a mean outside
// [min, max], negative smoothing or jump).
void validate(const AllocationOptions& o);

// The counts for `map` (values in [0, 1]; NaN counts as 0). `fixed`, if not empty, has one byte
// per pixel: non-zero pixels get min_spp whatever their saliency (pixels where more samples
// cannot change the result: background, an emitter seen directly). In budget mode the total is
// the closest the integer counts come to mean_spp * pixels (within one pixel's step of it,
// unless the fixed pixels and max_spp make the mean unreachable: then every free pixel gets
// max_spp). With the jump cap, pixels are only raised, never lowered, so the budget is met with
// the cap included.
ImageU8 allocate(const ImageF& map, const AllocationOptions& o, std::span<const uint8_t> fixed = {},
                 AllocationStats* stats = nullptr);

// Saliency and noise together (render --adaptive, bench hybrid@M): a first pass spread by the
// map gives every pixel two independent half estimates, their difference a per-sample
// variance v, and the rest of the budget tops the counts up towards Lagrange's optimum for the
// error weighted by the map, n ~ sqrt(w v) (docs/attention.md, "Saliency and noise").

// Each pixel's per-sample variance from two estimates a and b of it (e.g. display luma of two
// half renders) with na and nb samples: for independent halves var(a - b) = s^2 (1/na + 1/nb),
// so e = (a - b)^2 / (1/na + 1/nb) is a one-sample estimate of s^2. One sample is far too noisy
// to allocate by, so the result pools them (normalised convolution: the Gaussian-weighted mean
// over the pixels that have both halves) at two scales and mixes them by what the frame's pairs
// say about themselves (empirical Bayes):
//   wide  = e pooled at 8 sigma (without pairs within reach, the image's mean);
//   local = e pooled at sigma (without pairs within reach, wide);
//   v     = wide + trust (local - wide),   trust = clamp(kTrust (D - 3) / (D - 1), 0, 1),
// where D is the mean of (e / wide)^2 over the pairs. Were e Gaussian noise around a variance
// that changes only at the wide scale, e / wide would be chi-square with one degree of freedom,
// D = 3, and the local scale would add only noise (trust 0); the excess D - 3 of D - 1 is the
// share of e's spread that is real local structure (a glossy highlight, a caustic, heavy-tailed
// paths). kTrust = 1.5 > 1 because a local pair also tells where this frame's own samples are
// off, which more samples there repair; docs/attention.md has the fit. All 0 when no pixel has
// a pair; non-finite a or b count as no pair. `stats` (if set) gets D and trust. Throws
// std::invalid_argument when the sizes differ or sigma is not in (0, 1000].
struct PoolStats {
  double dispersion = 0;  // D
  double trust = 0;       // the local estimate's share
};
ImageF pooled_sample_variance(const ImageF& a, const ImageF& b, const ImageU8& na,
                              const ImageU8& nb, float sigma, PoolStats* stats = nullptr);

// Counts to add to `already` (integers, total = `samples` where reachable) so that the totals
// n = already + extra approach argmin sum w v / n: n_i = max(already_i, min(max_spp,
// k sqrt(w_i v_i))) with k fixed by the total, the fractions settled by largest remainders.
// Pixels in `fixed` (non-zero bytes) and pixels at max_spp get nothing. When the pixels with
// w v > 0 are all at max_spp before the samples run out, the rest lifts the other free pixels
// evenly (a level L: n_i = max(already_i, min(max_spp, L))); what even that cannot place is
// not spent (stats->total says what was). NaN or negative w and v count as 0. Throws
// std::invalid_argument on mismatched sizes or max_spp outside 1..255.
ImageU8 allocate_top_up(const ImageF& weights, const ImageF& variance, const ImageU8& already,
                        std::span<const uint8_t> fixed, uint64_t samples, int max_spp,
                        AllocationStats* stats = nullptr);

}  // namespace sel::selective
