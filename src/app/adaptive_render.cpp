#include "app/adaptive_render.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include "core/image_metrics.h"

namespace sel::app {

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

void validate(const AdaptiveOptions& o) {
  if (o.max_spp < 2 || o.max_spp > 255)
    throw std::invalid_argument("--max-spp: the adaptive render needs 2 to 255, got " +
                                std::to_string(o.max_spp));
  if (o.pilot_min_spp < 1 || o.pilot_min_spp > o.max_spp)
    throw std::invalid_argument("the pilot's fewest samples must be 1 to --max-spp");
  if (!std::isfinite(o.mean_spp) || o.mean_spp < o.pilot_min_spp || o.mean_spp > o.max_spp)
    throw std::invalid_argument("--mean-spp: the adaptive render needs " +
                                std::to_string(o.pilot_min_spp) + " to --max-spp (" +
                                std::to_string(o.max_spp) + ") samples per pixel");
  if (!(o.pilot_share > 0.0 && o.pilot_share <= 1.0))
    throw std::invalid_argument("the pilot's share of the budget must be in (0, 1]");
  if (!(o.pool_sigma > 0.0 && o.pool_sigma <= 0.5))
    throw std::invalid_argument("the pooling radius must be in (0, 0.5] of the image");
}

AdaptiveResult render_adaptive(Tracer& tracer, const ImageF& map, std::span<const uint8_t> fixed,
                               const AdaptiveOptions& o, const TraceOptions& trace,
                               const ProgressFn& progress) {
  validate(o);
  const int W = map.width, H = map.height;
  const size_t n = map.size();
  const double budget = o.mean_spp * double(n);
  AdaptiveResult r;

  // 1. The pilot: the map's square-root curve (Lagrange's optimum for flat noise) at its share.
  const auto t_pilot = std::chrono::steady_clock::now();
  saliency::AllocationOptions a;
  a.min_spp = o.pilot_min_spp;
  a.max_spp = o.max_spp;
  a.mean_spp = float(std::max(double(o.pilot_min_spp), o.pilot_share * o.mean_spp));
  a.curve = saliency::AllocationOptions::Curve::kSqrt;
  saliency::AllocationStats pilot_stats;
  const ImageU8 pilot = saliency::allocate(map, a, fixed, &pilot_stats);
  ImageU8 half_a(W, H), half_b(W, H);
  for (size_t i = 0; i < n; ++i) {
    half_a.pixels[i] = uint8_t((pilot.pixels[i] + 1) / 2);
    half_b.pixels[i] = uint8_t(pilot.pixels[i] / 2);
  }
  // One stratified stream per pixel for all three renders (TraceOptions::first_sample): B
  // continues after A and the top-up after both, so the image is as well stratified as one
  // render of the final counts. Three independent streams (TraceOptions::pass) cost 3 to 13 %
  // of weighted RMSE in the bench (tables at 8 spp: 0.956 of uniform's against 0.858).
  TraceOptions ta = trace, tb = trace, tc = trace;
  tb.first_sample = &half_a;
  tc.first_sample = &pilot;
  // Progress over the whole budget: each pass reports on top of the samples before it.
  uint64_t done_before = 0;
  const uint64_t all = uint64_t(std::llround(budget));
  ProgressFn report;
  if (progress)
    report = [&](uint64_t done, uint64_t) { progress(std::min(all, done_before + done), all); };
  TraceStats sa, sb, sc;
  const ImageRGB img_a = tracer.render(half_a, ta, &sa, report);
  done_before += sa.samples;
  const ImageRGB img_b = tracer.render(half_b, tb, &sb, report);
  done_before += sb.samples;
  r.pilot_s = seconds_since(t_pilot);
  r.pilot_mean = pilot_stats.mean;

  // 2. The noise, and the rest of the budget by it.
  const auto t_estimate = std::chrono::steady_clock::now();
  const float sigma = float(o.pool_sigma * double(std::max(W, H)));
  r.variance = saliency::pooled_sample_variance(display_luminance(img_a), display_luminance(img_b),
                                                half_a, half_b, std::max(sigma, 0.5f));
  const double left = std::max(0.0, budget - double(pilot_stats.total));
  saliency::AllocationStats top_stats;
  const ImageU8 top = saliency::allocate_top_up(map, r.variance, pilot, fixed,
                                                uint64_t(std::llround(left)), o.max_spp, &top_stats);
  r.estimate_s = seconds_since(t_estimate);
  const ImageRGB img_c = tracer.render(top, tc, &sc, report);
  r.trace_s = sc.trace_s;

  r.image = ImageRGB(W, H);
  r.counts = ImageU8(W, H);
  uint64_t total = 0;
  for (size_t i = 0; i < n; ++i) {
    const float na = half_a.pixels[i], nb = half_b.pixels[i], nc = top.pixels[i];
    const float all = na + nb + nc;
    r.counts.pixels[i] = uint8_t(pilot.pixels[i] + top.pixels[i]);
    total += r.counts.pixels[i];
    if (all > 0.f)
      r.image.pixels[i] =
          (na * img_a.pixels[i] + nb * img_b.pixels[i] + nc * img_c.pixels[i]) / all;
  }
  r.mean = n ? double(total) / double(n) : 0.0;
  r.trace = sa;
  r.trace += sb;
  r.trace += sc;
  return r;
}

}  // namespace sel::app
