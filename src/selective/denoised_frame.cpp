#include "selective/denoised_frame.h"

namespace sel::selective {

namespace {

// The denoiser's view of a render: its colour, the tracer's features and the counts.
denoise::Input input_of(const ImageRGB& colour, const PixelFeatures& features,
                        const ImageU8& counts) {
  denoise::Input in;
  in.colour = &colour;
  in.albedo = &features.albedo;
  in.normal = &features.normal;
  in.depth = &features.depth;
  in.emitted = &features.emitted;
  in.luma_m2 = &features.luma_m2;
  in.counts = &counts;
  return in;
}

}  // namespace

DenoisedFrame denoise_frame(const ImageRGB& colour, const PixelFeatures& features,
                            const ImageU8& counts, const ImageF* map, int threads) {
  denoise::Input in = input_of(colour, features, counts);
  in.importance = map && !map->empty() ? map : nullptr;
  DenoisedFrame d;
  d.options.threads = threads;
  d.saliency_aware = in.importance && d.options.saliency_strength > 0.f;
  d.image = denoise::denoise(in, d.options, &d.stats);
  return d;
}

NoiseShapeFn denoiser_noise_shape(int threads) {
  return [threads](const ImageRGB& colour, const PixelFeatures& features, const ImageU8& counts) {
    denoise::Options o;
    o.threads = threads;
    o.report_remaining = true;
    denoise::Stats st;
    denoise::denoise(input_of(colour, features, counts), o, &st);
    return std::move(st.remaining);
  };
}

}  // namespace sel::selective
