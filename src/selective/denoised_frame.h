// The denoiser as render and bench run it: the tracer's feature buffers, the frame's sample
// counts and (selective) the map the samples followed, with the default options.
#pragma once

#include "core/image.h"
#include "denoise/denoise.h"
#include "selective/adaptive.h"
#include "tracer/tracer.h"

namespace sel::selective {

struct DenoisedFrame {
  ImageRGB image;
  denoise::Options options;
  denoise::Stats stats;
  bool saliency_aware = false;  // a map was given and the options use it
};

// `map` may be null (uniform renders).
DenoisedFrame denoise_frame(const ImageRGB& colour, const PixelFeatures& features,
                            const ImageU8& counts, const ImageF* map, int threads);

// render_adaptive's noise shape for a frame that will be denoised: the share of each pixel's
// noise variance that denoise_frame would leave (denoise::Stats::remaining), so that the top-ups
// go where the denoiser cannot average the noise away.
NoiseShapeFn denoiser_noise_shape(int threads);

}  // namespace sel::selective
