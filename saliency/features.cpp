// The features: the tone map and pyramid, the classic model's centre-surround maps, and the
// model-space channels (motion, depth, habituation) both models use.
#include "saliency/engine_impl.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/timing.h"

namespace sel::saliency {

using namespace detail;

void Engine::Impl::tonemap_pyramid(Frame& f) {
  const Input& in = f.in;
  const Options& o = f.o;
  Stats& st = f.st;
  const int W = f.W, H = f.H;
  const bool attention = f.attention, itti = f.itti;
  const bool need_cs = f.need_cs, need_edges = f.need_edges;
  const int n_pairs = f.n_pairs, work = f.work;
  const auto& pairs = f.pairs;
  Impl& im = *this;
  // Tone map and level 1 in one pass over bands of level-1 rows: each input row a band reads
  // is made display-referred (and, for Itti's opponency, R-G, B-Y, L, which are linear in the
  // display values and so commute with the filter) and filtered in x into the band's scratch,
  // then the band's rows are filtered in y. Nothing full-size between the two filters (a
  // level-0-height intermediate was 5 MB written and read again at 900x900); the two rows a
  // band shares with each neighbour are tone-mapped twice (3 %).
  auto t0 = std::chrono::steady_clock::now();
  if (need_cs || need_edges || f.need_spectral) {
    const int w1 = W / 2, h1 = H / 2;
    Planes& l1 = im.level[1];
    l1.resize(w1, h1);
    constexpr int kBand = 32;  // level-1 rows per task
    const int bands = (h1 + kBand - 1) / kBand;
    tbb::enumerable_thread_specific<uint64_t> bad_rgb(0);
    tbb::parallel_for(0, bands, [&](int band) {
      const int y0 = band * kBand, y1 = std::min(h1, y0 + kBand);
      // Input rows read: 2 y0 - 1 .. 2 y1, clamped. Rows counted for non-finite values: the
      // band's own, 2 y0 .. 2 y1 - 1 (the last band also row H - 1 of an odd height).
      const int a = std::max(2 * y0 - 1, 0), b = std::min(2 * y1, H - 1);
      const int own0 = 2 * y0, own1 = y1 == h1 ? H : 2 * y1;
      Impl::Scratch& s = im.scratch.local();
      s.display.resize(size_t(3) * size_t(W));
      const size_t plane = size_t(b - a + 1) * size_t(w1);
      s.band.resize(3 * plane);
      float* p0 = s.display.data();
      float* p1 = p0 + W;
      float* p2 = p1 + W;
      uint64_t bad = 0;
      for (int y = a; y <= b; ++y) {
        const float* src = &in.rgb[size_t(y) * size_t(W)].x;  // vec3 is three packed floats
        const int n_bad = tonemap_row(src, W, o.exposure, p0, p1, p2);
        if (y >= own0 && y < own1) bad += uint64_t(n_bad);
        if (itti) opponent_row(p0, p1, p2, W);
        for (int p = 0; p < 3; ++p)
          filter_row(s.display.data() + size_t(p) * W, W,
                     s.band.data() + size_t(p) * plane + size_t(y - a) * size_t(w1), w1);
      }
      for (int p = 0; p < 3; ++p) {
        const float* rows = s.band.data() + size_t(p) * plane;
        auto row = [&](int y) { return rows + size_t(std::clamp(y, 0, H - 1) - a) * size_t(w1); };
        for (int y = y0; y < y1; ++y) {
          const float* __restrict ra = row(2 * y - 1);
          const float* __restrict rb = row(2 * y);
          const float* __restrict rc = row(2 * y + 1);
          const float* __restrict rd = row(2 * y + 2);
          float* __restrict dst = l1.row(p, y);
          for (int x = 0; x < w1; ++x)
            dst[x] = 0.125f * (ra[x] + rd[x]) + 0.375f * (rb[x] + rc[x]);
        }
      }
      bad_rgb.local() += bad;
    });
    st.nonfinite_rgb = bad_rgb.combine(std::plus<uint64_t>());
    int top = need_cs ? pairs[n_pairs - 1][1] : 1;
    if (attention) top = std::max(top, work);
    for (int l = 2; l <= top; ++l) downsample(im.level[l - 1], &im.level[l], &im.tmp, 3);
  }
  st.tonemap_pyramid_s = seconds_since(t0);
}

std::array<float, kChannelCount> Engine::Impl::centre_surround(Frame& f) {
  Maps& out = f.out;
  Stats& st = f.st;
  const int W = f.W, H = f.H;
  const bool attention = f.attention, itti = f.itti;
  const bool need_cs = f.need_cs, need_edges = f.need_edges;
  const int n_pairs = f.n_pairs;
  const auto& pairs = f.pairs;
  Impl& im = *this;
  const auto computed = [&](Channel c) { return f.computed(c); };
  std::array<float, kChannelCount> raw_max{};
  // Centre-surround and edges at full resolution. Every level is upsampled once, not once per
  // pair and channel: first in x at its own height (small), then per output row in y into a
  // row buffer, from which all six pairs are evaluated.
  auto t0 = std::chrono::steady_clock::now();
  if (!attention && (need_cs || need_edges)) {
    bool used[kMaxLevels] = {};
    if (need_cs)
      for (int p = 0; p < n_pairs; ++p) used[pairs[p][0]] = used[pairs[p][1]] = true;
    auto upsample_x = [&](const Planes& src, Planes* dst, const Taps& taps, int planes) {
      dst->resize(W, src.h, planes);
      auto body = [&](int y0, int y1) {
        for (int p = 0; p < planes; ++p)
          for (int y = y0; y < y1; ++y) {
            const float* s = src.row(p, y);
            float* d = dst->row(p, y);
            for (int x = 0; x < W; ++x) {
              const float a = s[taps.i0[size_t(x)]], b = s[taps.i1[size_t(x)]];
              d[x] = a + (b - a) * taps.t[size_t(x)];
            }
          }
      };
      tbb::parallel_for(tbb::blocked_range<int>(0, src.h, 8),
                        [&](const tbb::blocked_range<int>& r) { body(r.begin(), r.end()); });
    };
    for (int l = 2; l < kMaxLevels; ++l)
      if (used[l]) {
        im.taps[l].make(W, im.level[l].w, l);
        upsample_x(im.level[l], &im.up[l], im.taps[l], 3);
      }
    if (need_edges) {
      // |Sobel_x| + |Sobel_y| of level 1's luminance, indices clamped.
      const Planes& l1 = im.level[1];
      const int w1 = l1.w, h1 = l1.h;
      const float* lum = l1.c[2].data();
      if (!itti) {
        im.lum1.resize(size_t(w1) * size_t(h1));
        for (size_t i = 0; i < im.lum1.size(); ++i)
          im.lum1[i] = 0.64f * l1.c[0][i] + 0.32f * l1.c[1][i] + 0.04f * l1.c[2][i];
        lum = im.lum1.data();
      }
      im.edges_level.resize(w1, h1, 1);
      tbb::parallel_for(tbb::blocked_range<int>(0, h1, 16), [&](const tbb::blocked_range<int>& r) {
        for (int y = r.begin(); y < r.end(); ++y) sobel_row(lum, w1, h1, y, im.edges_level.row(0, y));
      });
      im.taps[1].make(W, w1, 1);
      upsample_x(im.edges_level, &im.edges_up, im.taps[1], 1);
    }
    const float inv_n = n_pairs > 0 ? 1.f / float(n_pairs) : 0.f;
    float* out_rg = computed(Channel::kRG) ? out.channel[size_t(Channel::kRG)].pixels.data() : nullptr;
    float* out_by = computed(Channel::kBY) ? out.channel[size_t(Channel::kBY)].pixels.data() : nullptr;
    float* out_l = computed(Channel::kLuminance)
                       ? out.channel[size_t(Channel::kLuminance)].pixels.data()
                       : nullptr;
    float* out_e = need_edges ? out.channel[size_t(Channel::kEdges)].pixels.data() : nullptr;
    struct Max {
      float rg = 0, by = 0, l = 0, e = 0;
    };
    tbb::enumerable_thread_specific<Max> maxima;
    // Vertical taps of a level for output row y.
    auto vtap = [](int y, int m, int level, int* j0, int* j1, float* t) {
      float v = (float(y) + 0.5f) / float(1 << level) - 0.5f;
      v = std::clamp(v, 0.f, float(m - 1));
      *j0 = std::min(int(v), m - 1);
      *j1 = std::min(*j0 + 1, m - 1);
      *t = v - float(*j0);
    };
    tbb::parallel_for(tbb::blocked_range<int>(0, H, 8), [&](const tbb::blocked_range<int>& r) {
      Impl::Scratch& s = im.scratch.local();
      s.rows.resize(size_t(kMaxLevels + 1) * 3 * size_t(W));
      auto row_of = [&](int l, int p) { return s.rows.data() + (size_t(l) * 3 + size_t(p)) * W; };
      Max& mx = maxima.local();
      for (int y = r.begin(); y < r.end(); ++y) {
        for (int l = 2; l < kMaxLevels; ++l) {
          if (!used[l]) continue;
          int j0, j1;
          float t;
          vtap(y, im.up[l].h, l, &j0, &j1, &t);
          for (int p = 0; p < 3; ++p) {
            const float* a = im.up[l].row(p, j0);
            const float* b = im.up[l].row(p, j1);
            lerp_row(a, b, t, W, row_of(l, p));
          }
        }
        const size_t base = size_t(y) * size_t(W);
        if (need_cs) {
          // Each pair a pass over the row, so that the loops vectorise; rows of channels not
          // computed go to scratch.
          float* acc = s.rows.data() + size_t(kMaxLevels) * 3 * size_t(W);
          float* rg = out_rg ? out_rg + base : acc;
          float* by = out_by ? out_by + base : acc + W;
          float* lo = out_l ? out_l + base : acc + 2 * size_t(W);
          for (int q = 0; q < n_pairs; ++q) {
            const float* c0 = row_of(pairs[q][0], 0);
            const float* c1 = row_of(pairs[q][0], 1);
            const float* c2 = row_of(pairs[q][0], 2);
            const float* s0 = row_of(pairs[q][1], 0);
            const float* s1 = row_of(pairs[q][1], 1);
            const float* s2 = row_of(pairs[q][1], 2);
            if (itti && q == 0)
              add_pair_itti<true>(c0, c1, c2, s0, s1, s2, W, rg, by, lo);
            else if (itti)
              add_pair_itti<false>(c0, c1, c2, s0, s1, s2, W, rg, by, lo);
            else if (q == 0)
              add_pair_printed<true>(c0, c1, c2, s0, s1, s2, W, rg, by, lo);
            else
              add_pair_printed<false>(c0, c1, c2, s0, s1, s2, W, rg, by, lo);
          }
          mx.rg = scale_and_max(rg, W, inv_n, mx.rg);
          mx.by = scale_and_max(by, W, inv_n, mx.by);
          mx.l = scale_and_max(lo, W, inv_n, mx.l);
        }
        if (need_edges) {
          int j0, j1;
          float t;
          vtap(y, im.edges_up.h, 1, &j0, &j1, &t);
          const float* a = im.edges_up.row(0, j0);
          const float* b = im.edges_up.row(0, j1);
          float* e = out_e + base;
          lerp_row(a, b, t, W, e);
          mx.e = scale_and_max(e, W, 1.f, mx.e);
        }
      }
    });
    for (const Max& m : maxima) {
      raw_max[size_t(Channel::kRG)] = std::max(raw_max[size_t(Channel::kRG)], m.rg);
      raw_max[size_t(Channel::kBY)] = std::max(raw_max[size_t(Channel::kBY)], m.by);
      raw_max[size_t(Channel::kLuminance)] = std::max(raw_max[size_t(Channel::kLuminance)], m.l);
      raw_max[size_t(Channel::kEdges)] = std::max(raw_max[size_t(Channel::kEdges)], m.e);
    }
  }
  st.centre_surround_s = seconds_since(t0);
  return raw_max;
}

void Engine::Impl::model_space(Frame& f) {
  const Input& in = f.in;
  const Options& o = f.o;
  Maps& out = f.out;
  Stats& st = f.st;
  const int W = f.W;
  const size_t N = f.N;
  const bool attention = f.attention;
  Impl& im = *this;
  const auto computed = [&](Channel c) { return f.computed(c); };
  const auto set_state = [&](Channel c, ChannelState cs) { f.set_state(c, cs); };
  // Model space.
  auto t0 = std::chrono::steady_clock::now();
  if (in.still) {
    set_state(Channel::kMotion, ChannelState::kStill);
    set_state(Channel::kHabituation, ChannelState::kStill);
  }
  if (in.motion.empty()) set_state(Channel::kMotion, ChannelState::kNoInput);
  if (in.depth.empty()) set_state(Channel::kDepth, ChannelState::kNoInput);
  if (in.object_id.empty() || in.screen_time.empty())
    set_state(Channel::kHabituation, ChannelState::kNoInput);
  for (Channel c : {Channel::kMotion, Channel::kDepth, Channel::kHabituation})
    if (!computed(c)) {
      out.channel[size_t(c)].width = out.channel[size_t(c)].height = 0;
      out.channel[size_t(c)].pixels.clear();
    }
  if (computed(Channel::kMotion) && !attention) {
    const float k = (o.degrees_per_pixel > 0.f ? o.degrees_per_pixel : o.view_angle / float(W)) *
                    o.fps;
    const float kk = falloff_k(o.motion_a, o.motion_m);
    // Stationary below o.stationary, and always at 0 (a threshold of 0 still leaves no motion
    // at 0, not 1).
    const float threshold2 =
        std::max(o.stationary * o.stationary, std::numeric_limits<float>::min());
    float* dst = out.channel[size_t(Channel::kMotion)].pixels.data();
    tbb::enumerable_thread_specific<uint64_t> bad(0);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, N, 16384), [&](const tbb::blocked_range<size_t>& r) {
      const float* m = &in.motion[r.begin()].x;  // vec2 is two packed floats
      bad.local() += uint64_t(count_nonfinite(m, 2 * r.size()));
      motion_span(m, r.size(), k * k, kk, threshold2, dst + r.begin());
    });
    st.nonfinite_motion = bad.combine(std::plus<uint64_t>());
  }
  if (computed(Channel::kDepth)) {
    const float inf = std::numeric_limits<float>::infinity();
    const float* zs = in.depth.data();
    struct Range {
      float zmin = std::numeric_limits<float>::infinity();
      float zmax = -std::numeric_limits<float>::infinity();
      uint64_t bad = 0;
    };
    tbb::enumerable_thread_specific<Range> ranges;
    tbb::parallel_for(tbb::blocked_range<size_t>(0, N, 65536), [&](const tbb::blocked_range<size_t>& r) {
      float zmin = inf, zmax = -inf;
      int bad = 0;
#pragma omp simd reduction(min : zmin) reduction(max : zmax) reduction(+ : bad)
      for (size_t i = r.begin(); i < r.end(); ++i) {
        const float z = zs[i];
        const bool finite = z - z == 0.f;
        zmin = std::min(zmin, finite ? z : inf);
        zmax = std::max(zmax, finite ? z : -inf);
        bad += finite || z == inf ? 0 : 1;  // NaN or -inf; +inf is the background
      }
      Range& g = ranges.local();
      g.zmin = std::min(g.zmin, zmin);
      g.zmax = std::max(g.zmax, zmax);
      g.bad += uint64_t(bad);
    });
    float zmin = inf, zmax = -inf;
    st.nonfinite_depth = 0;
    for (const Range& g : ranges) {
      zmin = std::min(zmin, g.zmin);
      zmax = std::max(zmax, g.zmax);
      st.nonfinite_depth += g.bad;
    }
    float offset = 0.f, scale = 0.f;
    if (o.depth_unit > 0.f) {
      scale = 1.f / o.depth_unit;
    } else if (zmax > zmin) {
      offset = zmin;
      scale = 1.f / (zmax - zmin);
    }
    const float kk = falloff_k(o.depth_a, o.depth_d);
    {
      const float far = zmax >= zmin ? std::abs((zmax - offset) * scale) : 0.f;
      im.depth_background = zmax >= zmin ? exp_neg(std::min(far, 1e18f) * std::min(far, 1e18f) * kk) : 1.f;
    }
    float* dst = out.channel[size_t(Channel::kDepth)].pixels.data();
    tbb::parallel_for(tbb::blocked_range<size_t>(0, N, 16384), [&](const tbb::blocked_range<size_t>& r) {
      depth_span(zs + r.begin(), r.size(), offset, scale, kk, dst + r.begin());
    });
  }
  if (computed(Channel::kHabituation)) {
    const size_t objects = in.screen_time.size();
    im.habituation_of_object.resize(objects + 1);
    // Background: no saliency of its own in the classic mean; in the attention model a factor of
    // 1 (nothing there to habituate to).
    im.habituation_of_object[0] = attention ? 1.f : 0.f;
    for (size_t i = 0; i < objects; ++i) {
      const float t = in.screen_time[i];
      require(std::isfinite(t) && t >= 0.f,
              "saliency: screen time of object " + std::to_string(i) + " is not a time >= 0");
      im.habituation_of_object[i + 1] = habituation_saliency(t, o);
    }
    float* dst = out.channel[size_t(Channel::kHabituation)].pixels.data();
    const uint32_t* ids = in.object_id.data();
    tbb::enumerable_thread_specific<uint32_t> largest(0);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, N, 65536), [&](const tbb::blocked_range<size_t>& r) {
      uint32_t m = 0;
#pragma omp simd reduction(max : m)
      for (size_t i = r.begin(); i < r.end(); ++i) m = std::max(m, ids[i]);
      largest.local() = std::max(largest.local(), m);
    });
    const uint32_t worst = largest.combine([](uint32_t a, uint32_t b) { return std::max(a, b); });
    require(worst <= objects, "saliency: object id " + std::to_string(worst) +
                                  " has no screen time (" + std::to_string(objects) + " objects)");
    const float* table = im.habituation_of_object.data();
    tbb::parallel_for(tbb::blocked_range<size_t>(0, N, 16384), [&](const tbb::blocked_range<size_t>& r) {
      lookup_span(ids + r.begin(), r.size(), table, dst + r.begin());
    });
  }
  st.model_s = seconds_since(t0);
}

}  // namespace sel::saliency
