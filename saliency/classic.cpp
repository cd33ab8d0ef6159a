// The classic model's composite: the paper's weighted mean of the normalised channels.
#include "saliency/engine_impl.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <cmath>

#include "core/timing.h"

namespace sel::saliency {

using namespace detail;

void Engine::Impl::classic_composite(Frame& f, const std::array<float, kChannelCount>& raw_max) {
  const Options& o = f.o;
  Maps& out = f.out;
  Stats& st = f.st;
  const int W = f.W, H = f.H;
  const size_t N = f.N;
  Impl& im = *this;
  const auto computed = [&](Channel c) { return f.computed(c); };
  // Normalisation and composite.
  auto t0 = std::chrono::steady_clock::now();
  st.factor.fill(0.f);
  st.raw_max = raw_max;
  float scale[kChannelCount], weight[kChannelCount];
  float* maps[kChannelCount];
  bool image[kChannelCount];
  float total = 0.f, image_total = 0.f, model_total = 0.f;
  int active = 0;
  for (int c = 0; c < kChannelCount; ++c) {
    if (!computed(Channel(c))) continue;
    scale[active] = is_image_space(Channel(c)) ? 1.f / std::max(raw_max[size_t(c)], o.noise_floor) : 1.f;
    weight[active] = o.weights[size_t(c)];
    maps[active] = out.channel[size_t(c)].pixels.data();
    image[active] = is_image_space(Channel(c));
    total += weight[active];
    (image[active] ? image_total : model_total) += weight[active];
    st.factor[size_t(c)] = 1.f;
    if (o.normalization == Normalization::kItti && is_image_space(Channel(c))) {
      st.factor[size_t(c)] = itti_factor(maps[active], W, H, &im.cells);
      weight[active] *= st.factor[size_t(c)];
    }
    ++active;
  }
  // kModulate with both kinds computed: (image-space mean) x (model-space mean), each over its
  // own weights; otherwise one mean over all.
  const bool modulate =
      o.combination == Combination::kModulate && image_total > 0.f && model_total > 0.f;
  out.composite.width = W;
  out.composite.height = H;
  out.composite.pixels.resize(N);
  if (modulate) im.model_sum.resize(N);
  float* comp = out.composite.pixels.data();
  float* model_sum = modulate ? im.model_sum.data() : nullptr;
  float norm[kChannelCount];
  for (int k = 0; k < active; ++k)
    norm[k] = !modulate ? (total > 0.f ? weight[k] / total : 0.f)
                        : weight[k] / (image[k] ? image_total : model_total);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, N, 16384), [&](const tbb::blocked_range<size_t>& r) {
    const size_t a = r.begin(), b = r.end();
    // Without modulation every channel goes into comp; with it the model-space ones into
    // model_sum. The first channel into each writes instead of adding.
    bool first_comp = true, first_model = true;
    for (int k = 0; k < active; ++k) {
      if (scale[k] != 1.f) scale_span(maps[k] + a, b - a, scale[k]);
      const bool to_model = modulate && !image[k];
      bool& first = to_model ? first_model : first_comp;
      float* dst = to_model ? model_sum + a : comp + a;
      if (first)
        add_span<true>(maps[k] + a, b - a, norm[k], dst);
      else
        add_span<false>(maps[k] + a, b - a, norm[k], dst);
      first = false;
    }
    if (active == 0) std::fill(comp + a, comp + b, 0.f);
    if (modulate) {
      float* __restrict c = comp + a;
      const float* __restrict m = model_sum + a;
#pragma omp simd
      for (size_t i = 0; i < b - a; ++i) c[i] *= m[i];
    }
  });
  st.composite_s = seconds_since(t0);
}

}  // namespace sel::saliency
