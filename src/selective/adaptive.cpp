#include "selective/adaptive.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include "core/timing.h"
#include "eval/image_metrics.h"

namespace sel::selective {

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
  if (o.rounds < 2 || o.rounds > 8)
    throw std::invalid_argument("the adaptive render needs 2 to 8 rounds, got " +
                                std::to_string(o.rounds));
  if (!(o.pool_sigma > 0.0 && o.pool_sigma <= 0.5))
    throw std::invalid_argument("the pooling radius must be in (0, 0.5] of the image");
}

namespace {

// Counts in two halves, the larger (by one, for an odd count) first.
void split_counts(const ImageU8& counts, ImageU8* a, ImageU8* b) {
  *a = ImageU8(counts.width, counts.height);
  *b = ImageU8(counts.width, counts.height);
  for (size_t i = 0; i < counts.size(); ++i) {
    a->pixels[i] = uint8_t((counts.pixels[i] + 1) / 2);
    b->pixels[i] = uint8_t(counts.pixels[i] / 2);
  }
}

// The mean of both halves' samples so far (black where neither has any).
ImageRGB halves_mean(const ImageU8& nx, const ImageRGB& x_mean, const ImageU8& ny,
                     const ImageRGB& y_mean) {
  ImageRGB out(nx.width, nx.height);
  for (size_t i = 0; i < out.size(); ++i) {
    const float k = float(nx.pixels[i]) + float(ny.pixels[i]);
    if (k > 0.f)
      out.pixels[i] =
          (float(nx.pixels[i]) * x_mean.pixels[i] + float(ny.pixels[i]) * y_mean.pixels[i]) / k;
  }
  return out;
}

// A top-up round's samples as two halves, the larger to the side with fewer so far: to_x and
// to_y, and after_x, the counts before the round plus x's share (where y's stream continues).
void split_top_up(const ImageU8& top, const ImageU8& nx, const ImageU8& ny, const ImageU8& counts,
                  ImageU8* to_x, ImageU8* to_y, ImageU8* after_x) {
  const int W = top.width, H = top.height;
  *to_x = ImageU8(W, H);
  *to_y = ImageU8(W, H);
  *after_x = ImageU8(W, H);
  for (size_t i = 0; i < top.size(); ++i) {
    const int t = top.pixels[i], big = (t + 1) / 2;
    const bool x_smaller = nx.pixels[i] < ny.pixels[i];
    to_x->pixels[i] = uint8_t(x_smaller ? big : t - big);
    to_y->pixels[i] = uint8_t(t - to_x->pixels[i]);
    after_x->pixels[i] = uint8_t(counts.pixels[i] + to_x->pixels[i]);
  }
}

// A half's running mean, weighted by its counts: `mean` over `k` samples takes `add` over `m`.
void merge_mean(ImageRGB* mean, ImageU8* k, const ImageRGB& add, const ImageU8& m) {
  for (size_t i = 0; i < mean->size(); ++i) {
    const float a0 = k->pixels[i], a1 = m.pixels[i];
    if (a0 + a1 > 0.f)
      mean->pixels[i] = (a0 * mean->pixels[i] + a1 * add.pixels[i]) / (a0 + a1);
    k->pixels[i] = uint8_t(k->pixels[i] + m.pixels[i]);
  }
}

}  // namespace

AdaptiveResult render_adaptive(Tracer& tracer, const ImageF& map, std::span<const uint8_t> fixed,
                               const AdaptiveOptions& o, const TraceOptions& trace,
                               const ProgressFn& progress, const RemapFn& remap,
                               PixelFeatures* features, const NoiseShapeFn& shape) {
  validate(o);
  const int W = map.width, H = map.height;
  const size_t n = map.size();
  const double budget = o.mean_spp * double(n);
  AdaptiveResult r;
  // Every pass's features, merged by counts (features_n: the samples behind them so far).
  if (features) *features = PixelFeatures{};
  ImageU8 features_n(W, H, 0);
  PixelFeatures pass_features;
  PixelFeatures* const pf = features ? &pass_features : nullptr;
  const auto fold = [&](const ImageU8& pass_counts) {
    if (!features) return;
    merge_features(features, features_n, pass_features, pass_counts);
    for (size_t i = 0; i < n; ++i)
      features_n.pixels[i] = uint8_t(features_n.pixels[i] + pass_counts.pixels[i]);
  };

  // 1. The pilot: the map's square-root curve (Lagrange's optimum for flat noise) at its share.
  const auto t_pilot = std::chrono::steady_clock::now();
  selective::AllocationOptions a;
  a.min_spp = o.pilot_min_spp;
  a.max_spp = o.max_spp;
  a.mean_spp = float(std::max(double(o.pilot_min_spp), o.pilot_share * o.mean_spp));
  a.curve = selective::AllocationOptions::Curve::kSqrt;
  selective::AllocationStats pilot_stats;
  const ImageU8 pilot = selective::allocate(map, a, fixed, &pilot_stats);
  ImageU8 half_a, half_b;  // the pilot in two halves, the larger first
  split_counts(pilot, &half_a, &half_b);
  // One stratified stream per pixel for every render (TraceOptions::first_sample): B
  // continues after A and each top-up after what came before, so the image is as well
  // stratified as one render of the final counts. Independent streams (TraceOptions::pass)
  // cost 3 to 13 % of weighted RMSE in the bench (tables at 8 spp: 0.956 of uniform's
  // against 0.858).
  TraceOptions ta = trace, tb = trace;
  ta.first_sample = nullptr;
  tb.first_sample = &half_a;
  // Progress over the whole budget: each pass reports on top of the samples before it.
  uint64_t done_before = 0;
  const uint64_t all = uint64_t(std::llround(budget));
  ProgressFn report;
  if (progress)
    report = [&](uint64_t done, uint64_t) { progress(std::min(all, done_before + done), all); };
  // One render of `counts`, its features folded in and its samples counted for the progress.
  const auto trace_pass = [&](const ImageU8& counts, const TraceOptions& t, TraceStats* ts) {
    ImageRGB img = tracer.render(counts, t, ts, report, pf);
    fold(counts);
    done_before += ts->samples;
    return img;
  };
  TraceStats sa, sb;
  const ImageRGB img_a = trace_pass(half_a, ta, &sa);
  const ImageRGB img_b = trace_pass(half_b, tb, &sb);
  r.pilot_s = seconds_since(t_pilot);
  r.pilot_mean = pilot_stats.mean;
  r.trace = sa;
  r.trace += sb;

  // 2. Rounds of: the noise from the two halves so far, and a share of the rest of the budget
  // by it. Each round but the last is traced as two halves again (the larger to the smaller
  // side), so the next estimate has more pairs and more samples behind each.
  r.weights = map;
  const float sigma = std::max(0.5f, float(o.pool_sigma * double(std::max(W, H))));
  ImageU8 counts = pilot, nx = half_a, ny = half_b;
  ImageRGB x_mean = img_a, y_mean = img_b, last;
  ImageU8 last_counts(W, H);
  uint64_t used = pilot_stats.total;
  const double rest = std::max(0.0, budget - double(used));
  // Pixel i's sum over both halves' samples.
  const auto halves_sum = [&](size_t i) {
    return float(nx.pixels[i]) * x_mean.pixels[i] + float(ny.pixels[i]) * y_mean.pixels[i];
  };
  for (int round = 1; round < o.rounds; ++round) {
    const bool final_round = round == o.rounds - 1;
    const auto t_estimate = std::chrono::steady_clock::now();
    const bool shaped = shape && features;
    ImageRGB so_far;
    if (remap || shaped) so_far = halves_mean(nx, x_mean, ny, y_mean);
    if (remap) {
      r.weights = remap(so_far);
      if (r.weights.width != W || r.weights.height != H)
        throw std::invalid_argument("render_adaptive: the re-map differs in size from the map");
    }
    r.variance = selective::pooled_sample_variance(
        display_luminance(x_mean), display_luminance(y_mean), nx, ny, sigma, &r.pool);
    if (shaped) {
      const ImageF g = shape(so_far, *features, features_n);
      if (g.width != W || g.height != H)
        throw std::invalid_argument(
            "render_adaptive: the noise shape differs in size from the map");
      for (size_t i = 0; i < n; ++i) r.variance.pixels[i] *= g.pixels[i];
    }
    const double share = final_round ? std::max(0.0, budget - double(used))
                                     : rest / double(o.rounds - 1);
    const ImageU8 top = selective::allocate_top_up(r.weights, r.variance, counts, fixed,
                                                  uint64_t(std::llround(share)), o.max_spp);
    r.estimate_s += seconds_since(t_estimate);
    TraceOptions tc = trace;
    tc.first_sample = &counts;
    TraceStats sc;
    if (final_round) {
      last = trace_pass(top, tc, &sc);
      last_counts = top;
      r.trace_s += sc.trace_s;
      r.trace += sc;
      for (size_t i = 0; i < n; ++i) counts.pixels[i] = uint8_t(counts.pixels[i] + top.pixels[i]);
      break;
    }
    ImageU8 to_x, to_y, after_x;
    split_top_up(top, nx, ny, counts, &to_x, &to_y, &after_x);
    TraceOptions ty = trace;
    ty.first_sample = &after_x;
    TraceStats sy;
    const ImageRGB img_x = trace_pass(to_x, tc, &sc);
    const ImageRGB img_y = trace_pass(to_y, ty, &sy);
    r.trace_s += sc.trace_s + sy.trace_s;
    r.trace += sc;
    r.trace += sy;
    merge_mean(&x_mean, &nx, img_x, to_x);
    merge_mean(&y_mean, &ny, img_y, to_y);
    for (size_t i = 0; i < n; ++i) {
      counts.pixels[i] = uint8_t(counts.pixels[i] + top.pixels[i]);
      used += top.pixels[i];
    }
  }

  r.image = ImageRGB(W, H);
  uint64_t total = 0;
  for (size_t i = 0; i < n; ++i) {
    const float a0 = nx.pixels[i], b0 = ny.pixels[i], c0 = last_counts.pixels[i];
    const float all = a0 + b0 + c0;
    total += counts.pixels[i];
    if (all > 0.f) {
      vec3 sum = halves_sum(i);
      if (c0 > 0.f) sum += c0 * last.pixels[i];
      r.image.pixels[i] = sum / all;
    }
  }
  r.counts = std::move(counts);
  r.allocation.total = total;
  r.allocation.mean = n ? double(total) / double(n) : 0.0;
  r.allocation.fixed = pilot_stats.fixed;
  return r;
}

}  // namespace sel::selective
