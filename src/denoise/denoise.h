// A feature-guided Monte Carlo denoiser for the tracer's frames (docs/denoise.md).
//
// The colour is divided by the albedo (demodulated), so that what is filtered is the lighting,
// smooth across texture edges, and multiplied back afterwards: texture detail is never blurred.
// The lighting is then filtered by an edge-stopping a-trous wavelet (Dammertz et al. 2010, as
// SVGF, Schied et al. 2017, uses it): five passes of a 5x5 B3-spline kernel at strides 1, 2, 4, 8
// and 16, each tap weighted by how alike the two pixels' normals and depths are and by how far
// apart their lighting is in units of the expected noise. The noise comes from the samples: each
// pixel's sample variance (from the tracer's squared-luminance buffer), pooled by a median over
// its 3x3 neighbourhood so that a firefly's own variance does not open its neighbours to it, and
// carried through the passes as the variance of a weighted mean. Pixels with one sample take a
// robust spatial estimate (the median absolute deviation of their neighbourhood).
//
// Fireflies: a pixel whose own samples disagree far more than its neighbourhood's (or, with one
// sample, that stands far out of it) is an outlier; its noise estimate is its own, so it blends
// into its neighbours, while its neighbours, judging by theirs, reject it. Nothing is clamped
// in the tracer.
//
// Depends on core and TBB only; knows nothing of the tracer, the CLI or files.
#pragma once

#include <cstdint>

#include "core/image.h"

namespace sel::denoise {

// Per pixel, each the mean over the pixel's samples (tracer/tracer.h, PixelFeatures).
struct Input {
  const ImageRGB* colour = nullptr;  // linear radiance
  const ImageRGB* albedo = nullptr;  // reflectance at the first non-delta vertex (0: none)
  const ImageRGB* normal = nullptr;  // shading normal there (0: nothing hit)
  const ImageF* depth = nullptr;     // path length to it (0: nothing hit)
  // Optional: the light emitted towards the camera at the first non-delta vertex (emitters
  // and background seen directly or in mirrors), which is left out of the filter and added
  // back: it has no Monte Carlo noise, only the pixel's own antialiasing, and a lamp's edge
  // blurred at its radiance costs more than all the noise around it.
  const ImageRGB* emitted = nullptr;
  // Mean squared luminance of the samples (less their emitted part, when `emitted` is given).
  const ImageF* luma_m2 = nullptr;
  const ImageU8* counts = nullptr;  // samples per pixel
  // Optional: the saliency map (values in [0, 1]). Where it is high the filter keeps more
  // detail (Options::saliency_strength).
  const ImageF* importance = nullptr;
};

struct Options {
  int passes = 5;               // a-trous passes (strides 1, 2, 4, ...), 1 to 8
  float sigma_luminance = 8.f;  // lighting difference accepted, in noise standard deviations
  float sigma_normal = 16.f;    // exponent of the normals' cosine
  float sigma_depth = 1.f;      // depth difference accepted, in units of the local gradient
  // Where the importance map is S, sigma_luminance is multiplied by 1 - saliency_strength S,
  // in [0, 1): 0 ignores the map. 0.5 halves the lighting test's tolerance where people look
  // (3 % less map-weighted RMSE in the test room, 1 % in the tables room, docs/denoise.md).
  float saliency_strength = 0.5f;
  // A pixel is an outlier when its own sample variance exceeds its neighbourhood's median by
  // this factor (or, with one sample, when it stands this many squared deviations out).
  float outlier_ratio = 64.f;
  bool report_remaining = false;  // fill Stats::remaining
  int threads = 0;                // 0: all cores
};

struct Stats {
  double seconds = 0;
  // With Options::report_remaining: per pixel, the share of its noise variance that the
  // filter leaves (the variance of the weighted mean the passes carry over the input's), in
  // [0, 1]; 1 where the pixel did not count. What a sample there still buys after denoising.
  ImageF remaining;
  uint64_t outliers = 0;      // pixels found to be fireflies
  uint64_t nonfinite_in = 0;  // input pixels with a NaN or infinite value (left out)
  size_t bytes = 0;           // working memory
};

// Throws std::invalid_argument when a buffer is missing, the sizes differ or an option is out of
// range. The output has no NaN or infinity, whatever the input holds.
ImageRGB denoise(const Input& in, const Options& options = {}, Stats* stats = nullptr);

// The options' one-line description for stats.json and reports.
const char* method_name();

}  // namespace sel::denoise
