// The attention model on its working grid: its channels (contrasts, edges, spectral residual,
// relative motion) and their composite (competition, blur, centre prior, calibration, pooling).
#include "saliency/engine_impl.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <cmath>
#include <limits>


namespace sel::saliency {

using namespace detail;

void Engine::attention_composite(const Input& in, const Options& o, int work,
                                 const int (*pairs)[2], int n_pairs, Stats* st, Maps* out_ptr) {
  Impl& im = *impl_;
  Maps& out = *out_ptr;
  const int W = in.width, H = in.height;
  const size_t N = size_t(W) * size_t(H);
  auto computed = [&](Channel c) { return st->state[size_t(c)] == ChannelState::kComputed; };
  const int wl = std::max(work, 0);
  const int ww = std::max(1, W >> wl), wh = std::max(1, H >> wl);
  const size_t wn = size_t(ww) * size_t(wh);
  for (int c = 0; c < kChannelCount; ++c) {
    st->factor[size_t(c)] = computed(Channel(c)) ? 1.f : 0.f;
    st->raw_max[size_t(c)] = 0.f;
  }
  for (auto& a : im.att) a.resize(wn);

  // The stages on the working grid, each a member of Impl.
  AttentionGrid g{in, o, st};
  g.W = W, g.wl = wl, g.ww = ww, g.wh = wh, g.wn = wn, g.el = std::min(2, wl);
  g.pairs = pairs, g.n_pairs = n_pairs;
  // The four are independent: run them side by side (each stage is small and partly serial).
  tbb::parallel_invoke([&] { im.attention_features(g); }, [&] { im.attention_edges(g); },
                      [&] { im.attention_spectral(g); }, [&] { im.attention_motion(g); });

  // The weighted sum of the additive channels on the grid; without any (or with no signal in
  // them: a black frame) the multiplicative channels alone shape the map.
  std::vector<float>& S = im.work_map;
  S.assign(wn, 0.f);
  for (Channel c : {Channel::kRG, Channel::kBY, Channel::kLuminance, Channel::kEdges,
                    Channel::kSpectral, Channel::kMotion}) {
    if (!computed(c)) continue;
    const float w = o.weights[size_t(c)];
    const float* a = im.att[size_t(c)].data();
    for (size_t i = 0; i < wn; ++i) S[i] += w * a[i];
  }
  float top = 0.f;
  for (float v : S) top = std::max(top, v);
  if (!(top > 0.f)) std::fill(S.begin(), S.end(), 1.f);
  // Final blur of blur_deg degrees (one working pixel is W / ww full-resolution pixels).
  const float dpp = o.degrees_per_pixel > 0.f ? o.degrees_per_pixel : o.view_angle / float(W);
  const float sigma = o.blur_deg / (dpp * float(W) / float(ww));
  if (sigma > 0.f) attention::gaussian_blur(S.data(), ww, wh, sigma, S.data(), &im.att_scratch.local());
  // The centre prior is separable: per column and per row of n pixels, each `step`
  // full-resolution pixels wide, exp(-exponent ((c - extent / 2) / (sigma extent))^2 / 2) at
  // the pixel centres c; the prior at (x, y) is the product.
  auto centre_factors = [&](int n, int extent, float step, float exponent) {
    std::vector<float> f(static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) {
      const float d = ((float(i) + 0.5f) * step - 0.5f * float(extent)) /
                      (o.centre_sigma * float(extent));
      f[size_t(i)] = std::exp(-0.5f * exponent * d * d);
    }
    return f;
  };
  if (computed(Channel::kCentre)) {
    const float wc = o.weights[size_t(Channel::kCentre)];
    const std::vector<float> cx = centre_factors(ww, W, float(W) / float(ww), wc);
    const std::vector<float> cy = centre_factors(wh, H, float(H) / float(wh), wc);
    for (int y = 0; y < wh; ++y)
      for (int x = 0; x < ww; ++x) S[size_t(y) * size_t(ww) + size_t(x)] *= cx[size_t(x)] * cy[size_t(y)];
  }
  top = 0.f;
  for (float v : S) top = std::max(top, v);
  const float inv_top = top > 0.f ? 1.f / top : 0.f;
  const float gamma = o.calibration_gamma;
  for (float& v : S) v = gamma == 1.f ? v * inv_top : std::pow(v * inv_top, gamma);

  // Full resolution: the composite, times depth and habituation.
  out.composite.width = W;
  out.composite.height = H;
  out.composite.pixels.resize(N);
  float* comp = out.composite.pixels.data();
  const float* depth = computed(Channel::kDepth) ? out.channel[size_t(Channel::kDepth)].pixels.data()
                                                 : nullptr;
  const float* hab = computed(Channel::kHabituation)
                         ? out.channel[size_t(Channel::kHabituation)].pixels.data()
                         : nullptr;
  const float wd = o.weights[size_t(Channel::kDepth)], whab = o.weights[size_t(Channel::kHabituation)];
  const float bg = im.depth_background;
  upsample_level(S.data(), ww, wh, wl, W, H, &im.taps[0], &im.up_x, comp, [&](int y0, int y1) {
    const size_t a = size_t(y0) * size_t(W), b = size_t(y1) * size_t(W);
    if (depth) {
      if (wd == 1.f)
        for (size_t i = a; i < b; ++i) comp[i] *= std::max(depth[i], bg);
      else
        for (size_t i = a; i < b; ++i) comp[i] *= std::pow(std::max(depth[i], bg), wd);
    }
    if (hab) {
      if (whab == 1.f)
        for (size_t i = a; i < b; ++i) comp[i] *= hab[i];
      else
        for (size_t i = a; i < b; ++i) comp[i] *= std::pow(hab[i], whab);
    }
  });
  // Object pooling: each object's pixels drawn towards the object's mean.
  if (o.object_pooling > 0.f && !in.object_id.empty()) {
    uint32_t objects = 0;
    for (uint32_t id : in.object_id) objects = std::max(objects, id);
    im.object_sum.assign(size_t(objects) + 1, 0.0);
    im.object_count.assign(size_t(objects) + 1, 0);
    for (size_t i = 0; i < N; ++i) {
      im.object_sum[in.object_id[i]] += comp[i];
      ++im.object_count[in.object_id[i]];
    }
    std::vector<float> mean(size_t(objects) + 1, 0.f);
    for (size_t k = 1; k <= objects; ++k)
      if (im.object_count[k]) mean[k] = float(im.object_sum[k] / double(im.object_count[k]));
    const float p = o.object_pooling;
    for (size_t i = 0; i < N; ++i) {
      const uint32_t id = in.object_id[i];
      if (id) comp[i] = (1.f - p) * comp[i] + p * mean[id];
    }
  }
  // The channels at full resolution, for export.
  if (o.channel_maps) {
    for (Channel c : {Channel::kRG, Channel::kBY, Channel::kLuminance, Channel::kEdges,
                      Channel::kSpectral, Channel::kMotion}) {
      if (!computed(c)) continue;
      float* dst = out.channel[size_t(c)].pixels.data();
      const float* src = im.att[size_t(c)].data();
      float m = 0.f;
      for (size_t i = 0; i < wn; ++i) m = std::max(m, src[i]);
      upsample_level(src, ww, wh, wl, W, H, &im.taps[0], &im.up_x, dst, [&](int y0, int y1) {
        // In [0, 1] for export: competition can leave a map's peak above 1.
        if (m > 1.f) scale_span(dst + size_t(y0) * size_t(W), size_t(y1 - y0) * size_t(W), 1.f / m);
      });
    }
    if (computed(Channel::kCentre)) {
      float* dst = out.channel[size_t(Channel::kCentre)].pixels.data();
      const std::vector<float> cx = centre_factors(W, W, 1.f, 1.f);
      const std::vector<float> cy = centre_factors(H, H, 1.f, 1.f);
      tbb::parallel_for(0, H, [&](int y) {
        float* __restrict row = dst + size_t(y) * size_t(W);
        for (int x = 0; x < W; ++x) row[x] = cx[size_t(x)] * cy[size_t(y)];
      });
    }
  }
}
void Engine::Impl::attention_features(const AttentionGrid& g) {
  Impl& im = *this;
  const Options& o = g.o;
  Stats* st = g.st;
  const int wl = g.wl, ww = g.ww, wh = g.wh;
  const size_t wn = g.wn;
  const int n_pairs = g.n_pairs;
  const int (*pairs)[2] = g.pairs;
  auto computed = [&](Channel c) { return st->state[size_t(c)] == ChannelState::kComputed; };
  // A level sampled on the working grid: working pixel X reads level L bilinearly at
  // u = (X + 0.5) 2^(work - L) - 0.5, clamped (a 2x2 mean for L = work - 1).
  auto to_work = [&](const Planes& lv, const Taps& tx, const Taps& ty, int p, float* dst) {
    const int* __restrict ix0 = tx.i0.data();
    const int* __restrict ix1 = tx.i1.data();
    const float* __restrict t = tx.t.data();
    for (int y = 0; y < wh; ++y) {
      const float* __restrict r0 = lv.row(p, ty.i0[size_t(y)]);
      const float* __restrict r1 = lv.row(p, ty.i1[size_t(y)]);
      const float v = ty.t[size_t(y)];
      float* __restrict d = dst + size_t(y) * size_t(ww);
      for (int x = 0; x < ww; ++x) {
        const float a = r0[ix0[x]] + (r0[ix1[x]] - r0[ix0[x]]) * t[x];
        const float b = r1[ix0[x]] + (r1[ix1[x]] - r1[ix0[x]]) * t[x];
        d[x] = a + (b - a) * v;
      }
    }
  };
  // Planes of the opponent pyramid: 0 R-G, 1 B-Y, 2 luminance.
  const Channel plane_channel[3] = {Channel::kRG, Channel::kBY, Channel::kLuminance};
  const bool need_cs =
      computed(Channel::kRG) || computed(Channel::kBY) || computed(Channel::kLuminance);
  if (need_cs) {
    // Each used level on the working grid once, then every (plane, pair) feature map
    // |C - S| competes on its own, in parallel.
    bool used[kMaxLevels] = {};
    for (int q = 0; q < n_pairs; ++q) used[pairs[q][0]] = used[pairs[q][1]] = true;
    im.pair_maps.resize(wn * size_t(3 * kMaxLevels + 3 * n_pairs));
    float* level_work = im.pair_maps.data();  // 3 * kMaxLevels maps
    float* feature = level_work + wn * size_t(3 * kMaxLevels);
    std::vector<std::pair<int, int>> jobs;
    for (int l = 0; l < kMaxLevels; ++l)
      if (used[l])
        for (int p = 0; p < 3; ++p)
          if (computed(plane_channel[p])) jobs.push_back({l, p});
    // Working pixel X reads level L at u = (X + 0.5) 2^(work - L) - 0.5 (a 2x2 mean for
    // L = work - 1); the taps once per level, for its three planes.
    Taps work_x[kMaxLevels], work_y[kMaxLevels];
    for (int l = 0; l < kMaxLevels; ++l)
      if (used[l]) {
        const float f = std::ldexp(1.f, wl - l);
        work_x[l].make_scaled(ww, im.level[l].w, f);
        work_y[l].make_scaled(wh, im.level[l].h, f);
      }
    tbb::parallel_for(size_t(0), jobs.size(), [&](size_t j) {
      const auto [l, p] = jobs[j];
      to_work(im.level[l], work_x[l], work_y[l], p, level_work + wn * size_t(3 * l + p));
    });
    std::vector<float> raw(size_t(3 * n_pairs), 0.f);
    tbb::parallel_for(0, 3 * n_pairs, [&](int j) {
      const int p = j / n_pairs, q = j % n_pairs;
      if (!computed(plane_channel[p])) return;
      const float* c = level_work + wn * size_t(3 * pairs[q][0] + p);
      const float* s = level_work + wn * size_t(3 * pairs[q][1] + p);
      float* f = feature + wn * size_t(j);
      for (size_t i = 0; i < wn; ++i) f[i] = std::abs(c[i] - s[i]);
      raw[size_t(j)] = attention::compete(f, ww, wh, o.competition_iterations, o.noise_floor,
                                          &im.att_scratch.local());
    });
    tbb::parallel_for(0, 3, [&](int p) {
      if (!computed(plane_channel[p])) return;
      float* sum = im.att[size_t(plane_channel[p])].data();
      std::fill(sum, sum + wn, 0.f);
      float top = 0.f;
      for (int q = 0; q < n_pairs; ++q) {
        const float* f = feature + wn * size_t(p * n_pairs + q);
        for (size_t i = 0; i < wn; ++i) sum[i] += f[i];
        top = std::max(top, raw[size_t(p * n_pairs + q)]);
      }
      st->raw_max[size_t(plane_channel[p])] = top;
      attention::compete(sum, ww, wh, o.competition_iterations, 0.05f, &im.att_scratch.local());
    });
  }
}

void Engine::Impl::attention_edges(const AttentionGrid& g) {
  Impl& im = *this;
  const Options& o = g.o;
  Stats* st = g.st;
  const int ww = g.ww, wh = g.wh, el = g.el;
  auto computed = [&](Channel c) { return st->state[size_t(c)] == ChannelState::kComputed; };
  if (computed(Channel::kEdges)) {
    // |Sobel_x| + |Sobel_y| of the luminance, indices clamped, area-pooled to the grid.
    const Planes& lv = im.level[el];
    const int w1 = lv.w, h1 = lv.h;
    const float* lum = lv.c[2].data();
    std::vector<float>& e = im.edge_map;
    e.resize(size_t(w1) * size_t(h1));
    for (int y = 0; y < h1; ++y) sobel_row(lum, w1, h1, y, e.data() + size_t(y) * size_t(w1));
    float* dst = im.att[size_t(Channel::kEdges)].data();
    attention::resample_area(e.data(), w1, h1, dst, ww, wh, &im.att_scratch.local());
    st->raw_max[size_t(Channel::kEdges)] =
        attention::compete(dst, ww, wh, o.competition_iterations, o.noise_floor,
                           &im.att_scratch.local());
  }
}

void Engine::Impl::attention_spectral(const AttentionGrid& g) {
  Impl& im = *this;
  Stats* st = g.st;
  const int ww = g.ww, wh = g.wh, el = g.el;
  auto computed = [&](Channel c) { return st->state[size_t(c)] == ChannelState::kComputed; };
  if (computed(Channel::kSpectral)) {
    const Planes& lv = im.level[el];
    attention::spectral_residual(lv.c[2].data(), lv.w, lv.h,
                                 im.att[size_t(Channel::kSpectral)].data(), ww, wh,
                                 &im.att_scratch.local());
    st->raw_max[size_t(Channel::kSpectral)] = 1.f;
  }
}

void Engine::Impl::attention_motion(const AttentionGrid& g) {
  Impl& im = *this;
  const Input& in = g.in;
  const Options& o = g.o;
  Stats* st = g.st;
  const int W = g.W;
  const int wl = g.wl, ww = g.ww, wh = g.wh;
  const size_t wn = g.wn;
  auto computed = [&](Channel c) { return st->state[size_t(c)] == ChannelState::kComputed; };
  if (computed(Channel::kMotion)) {
    // Relative motion: block means of the motion field on the grid, minus their Gaussian
    // surround, so that what moves with its surroundings (a camera pan) is not salient.
    im.motion_x.resize(wn);  // every block is written below
    im.motion_y.resize(wn);
    // Block rows in parallel: per block row, the sanitised vectors summed down its b rows
    // (contiguous, so it vectorises), then across each block's b columns. (One add per pixel
    // into its block's sum was a chain of dependent adds: a tenth of the map's time.) The grid
    // covers (ww << wl) x (wh << wl) <= W x H pixels: a partial block at the right or bottom
    // is left out.
    const int b = 1 << wl;
    const float inv = 1.f / float(b * b);  // block sums to block means
    const int span = ww * b;  // pixels of a row that the grid covers
    tbb::enumerable_thread_specific<uint64_t> bad_motion(0);
    tbb::enumerable_thread_specific<std::vector<float>> column_sums;
    tbb::parallel_for(tbb::blocked_range<int>(0, wh), [&](const tbb::blocked_range<int>& r) {
      std::vector<float>& acc = column_sums.local();
      acc.resize(2 * size_t(span));
      uint64_t bad = 0;
      for (int by = r.begin(); by < r.end(); ++by) {
        float* __restrict sum_x = acc.data();
        float* __restrict sum_y = sum_x + span;
        std::fill(sum_x, sum_x + 2 * span, 0.f);
        for (int y = by * b; y < (by + 1) * b; ++y) {
          const float* __restrict row = &in.motion[size_t(y) * size_t(W)].x;  // packed vec2
#pragma omp simd reduction(+ : bad)
          for (int x = 0; x < span; ++x) {
            const float u = row[2 * x], v = row[2 * x + 1];
            const bool ok = u - u == 0.f && v - v == 0.f;  // both finite
            bad += ok ? 0 : 1;
            const float su = ok ? u : 0.f, sv = ok ? v : 0.f;  // a select, not a masked store
            sum_x[x] = sum_x[x] + su;
            sum_y[x] = sum_y[x] + sv;
          }
        }
        float* mx = im.motion_x.data() + size_t(by) * size_t(ww);
        float* my = im.motion_y.data() + size_t(by) * size_t(ww);
        for (int bx = 0; bx < ww; ++bx) {
          float sx = 0.f, sy = 0.f;
          for (int j = 0; j < b; ++j) {
            sx += sum_x[bx * b + j];
            sy += sum_y[bx * b + j];
          }
          mx[bx] = sx * inv;
          my[bx] = sy * inv;
        }
      }
      bad_motion.local() += bad;
    });
    st->nonfinite_motion = bad_motion.combine(std::plus<uint64_t>());
    attention::Scratch& sc = im.att_scratch.local();
    std::vector<float>& sx = im.motion_surround;
    sx.resize(2 * wn);
    attention::surround(im.motion_x.data(), ww, wh, o.motion_surround, sx.data(), &sc);
    attention::surround(im.motion_y.data(), ww, wh, o.motion_surround, sx.data() + wn, &sc);
    const float k = (o.degrees_per_pixel > 0.f ? o.degrees_per_pixel : o.view_angle / float(W)) *
                    o.fps;
    const float kk = falloff_k(o.motion_a, o.motion_m);
    const float threshold = std::max(o.stationary, std::numeric_limits<float>::min());
    float* dst = im.att[size_t(Channel::kMotion)].data();
    for (size_t i = 0; i < wn; ++i) {
      const float dx = im.motion_x[i] - sx[i], dy = im.motion_y[i] - sx[wn + i];
      const float v = std::sqrt(dx * dx + dy * dy) * k;  // retinal speed, deg/s
      // Rising with the relative speed: the paper's fall-off S_M is 1 at the slowest motion,
      // which would make the faint halo a surround leaves around a moving object outshine the
      // object. 1 - S_M is 0 when still and halves at A_M m sqrt(2 ln 2) = 9.4 deg/s.
      dst[i] = v >= threshold ? 1.f - exp_neg(v * v * kk) : 0.f;
    }
    st->raw_max[size_t(Channel::kMotion)] =
        attention::compete(dst, ww, wh, o.competition_iterations, o.noise_floor, &sc);
  }
}

}  // namespace sel::saliency
