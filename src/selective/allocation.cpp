#include "selective/allocation.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/budget.h"

namespace sel::selective {

void validate(const AllocationOptions& o) {
  if (o.min_spp < 1 || o.min_spp > 255)
    throw std::invalid_argument("min spp must be 1 to 255, got " + std::to_string(o.min_spp));
  if (o.max_spp < o.min_spp || o.max_spp > 255)
    throw std::invalid_argument("max spp must be from min spp (" + std::to_string(o.min_spp) +
                                ") to 255, got " + std::to_string(o.max_spp));
  if (!std::isfinite(o.mean_spp) || o.mean_spp < 0.f ||
      (o.mean_spp > 0.f && (o.mean_spp < float(o.min_spp) || o.mean_spp > float(o.max_spp))))
    throw std::invalid_argument("mean spp must be from min spp (" + std::to_string(o.min_spp) +
                                ") to max spp (" + std::to_string(o.max_spp) + ")");
  if (!std::isfinite(o.smooth) || o.smooth < 0.f || o.smooth > 1000.f)
    throw std::invalid_argument("smoothing must be 0 to 1000 pixels");
  if (o.max_jump < 0 || o.max_jump > 255)
    throw std::invalid_argument("max jump must be 0 (none) to 255");
}

namespace {

// The budget's largest scale on S (4^20): a pixel with S above 1e-12 of the peak is at max_spp.
constexpr double kMaxScale = 0x1p40;

// Separable Gaussian, radius ceil(3 sigma), indices clamped to the image. Each row is padded
// (clamped) once and the taps run over whole rows, so both passes vectorise; the per-pixel
// clamped gathers this replaced cost 540 ms at 900x900, sigma 2.
ImageF blur(const ImageF& in, float sigma) {
  const int r = std::max(1, int(std::ceil(3.f * sigma)));
  std::vector<float> k(size_t(2 * r + 1));
  float sum = 0.f;
  for (int i = -r; i <= r; ++i) sum += k[size_t(i + r)] = std::exp(-0.5f * float(i * i) / (sigma * sigma));
  for (float& v : k) v /= sum;
  const int w = in.width, h = in.height;
  ImageF tmp(w, h), out(w, h);
  std::vector<float> pad(size_t(w + 2 * r));
  for (int y = 0; y < h; ++y) {
    const float* src = &in.pixels[size_t(y) * size_t(w)];
    for (int i = -r; i < w + r; ++i) pad[size_t(i + r)] = src[std::clamp(i, 0, w - 1)];
    float* __restrict dst = &tmp.pixels[size_t(y) * size_t(w)];
    std::fill(dst, dst + w, 0.f);
    for (int t = 0; t <= 2 * r; ++t) {
      const float kt = k[size_t(t)];
      const float* __restrict p = pad.data() + t;
      for (int x = 0; x < w; ++x) dst[x] += kt * p[x];
    }
  }
  for (int y = 0; y < h; ++y) {
    float* __restrict dst = &out.pixels[size_t(y) * size_t(w)];
    std::fill(dst, dst + w, 0.f);
    for (int t = -r; t <= r; ++t) {
      const float kt = k[size_t(t + r)];
      const float* __restrict src = &tmp.pixels[size_t(std::clamp(y + t, 0, h - 1)) * size_t(w)];
      for (int x = 0; x < w; ++x) dst[x] += kt * src[x];
    }
  }
  return out;
}

// Raises each pixel to at least (any pixel's value) - jump * (chessboard distance between
// them): two raster passes give that exactly (the max-plus transform of the 8-neighbourhood).
template <class T>
void cap_jumps(std::vector<T>* values, int w, int h, T jump) {
  std::vector<T>& v = *values;
  auto at = [&](int x, int y) -> T& { return v[size_t(y) * size_t(w) + size_t(x)]; };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      T m = at(x, y);
      if (x > 0) m = std::max(m, at(x - 1, y) - jump);
      if (y > 0)
        for (int dx = -1; dx <= 1; ++dx)
          if (x + dx >= 0 && x + dx < w) m = std::max(m, at(x + dx, y - 1) - jump);
      at(x, y) = m;
    }
  for (int y = h - 1; y >= 0; --y)
    for (int x = w - 1; x >= 0; --x) {
      T m = at(x, y);
      if (x < w - 1) m = std::max(m, at(x + 1, y) - jump);
      if (y < h - 1)
        for (int dx = -1; dx <= 1; ++dx)
          if (x + dx >= 0 && x + dx < w) m = std::max(m, at(x + dx, y + 1) - jump);
      at(x, y) = m;
    }
}

// The map as the counts follow it: clamped to [0, 1] (NaN as 0), blurred (--smooth), through
// the square-root curve, stretched to a peak of 1.
ImageF shaped_map(const ImageF& map, const AllocationOptions& o) {
  const size_t n = map.pixels.size();
  ImageF s(map.width, map.height);
  for (size_t i = 0; i < n; ++i) {
    const float v = map.pixels[i];
    s.pixels[i] = v > 0.f ? std::min(v, 1.f) : 0.f;  // NaN -> 0
  }
  if (o.smooth > 0.f && n > 0) s = blur(s, o.smooth);
  if (o.curve == AllocationOptions::Curve::kSqrt)
    for (float& v : s.pixels) v = std::sqrt(v);
  if (o.stretch && n > 0) {
    const float peak = *std::max_element(s.pixels.begin(), s.pixels.end());
    if (peak >= 0.05f)
      for (float& v : s.pixels) v /= peak;
  }
  return s;
}

// Integer counts from continuous ones v totalling `want`: each pixel's floor, and one more for
// the pixels with the largest fractional parts (ties by index, so equal values stay
// deterministic) until the total is want (or every pixel with a fraction has one).
void round_largest_remainders(const std::vector<double>& v, int64_t want,
                              std::vector<int>* counts_out) {
  std::vector<int>& counts = *counts_out;
  const size_t n = v.size();
  // Fractional parts in a histogram first: only the bin where the extra samples run out needs
  // sorting (nth_element over every pixel took most of the budget's time).
  constexpr int kBins = 4096;
  std::vector<int64_t> bin_count(kBins, 0);
  std::vector<uint16_t> bin(n);
  int64_t floor_total = 0, with_fraction = 0;
  for (size_t i = 0; i < n; ++i) {
    counts[i] = int(std::floor(v[i]));
    floor_total += counts[i];
    const double f = v[i] - counts[i];
    bin[i] = uint16_t(std::min(kBins - 1, int(f * kBins)));
    if (f > 0) {
      ++bin_count[bin[i]];
      ++with_fraction;
    }
  }
  int64_t extra = std::clamp<int64_t>(want - floor_total, 0, with_fraction);
  int cut = kBins;  // bins above cut all get one more
  while (cut > 0 && extra >= bin_count[size_t(cut - 1)]) extra -= bin_count[size_t(--cut)];
  std::vector<size_t> edge;
  for (size_t i = 0; i < n; ++i) {
    const double f = v[i] - counts[i];
    if (!(f > 0)) continue;
    if (bin[i] >= cut) ++counts[i];
    else if (cut > 0 && bin[i] == cut - 1) edge.push_back(i);
  }
  if (extra > 0) {
    std::vector<double> frac(edge.size());
    for (size_t j = 0; j < edge.size(); ++j) frac[j] = v[edge[j]] - counts[edge[j]];
    std::vector<size_t> order(edge.size());
    for (size_t j = 0; j < order.size(); ++j) order[j] = j;
    std::nth_element(order.begin(), order.begin() + extra, order.end(), [&](size_t a, size_t b) {
      return frac[a] > frac[b] || (frac[a] == frac[b] && edge[a] < edge[b]);
    });
    for (int64_t e = 0; e < extra; ++e) ++counts[edge[order[size_t(e)]]];
  }
}

}  // namespace

ImageU8 allocate(const ImageF& map, const AllocationOptions& o, std::span<const uint8_t> fixed,
                 AllocationStats* stats_ptr) {
  validate(o);
  const size_t n = map.pixels.size();
  if (!fixed.empty() && fixed.size() != n)
    throw std::invalid_argument("allocate: the fixed-pixel mask does not match the map");
  const ImageF s = shaped_map(map, o);

  AllocationStats st;
  const float range = float(o.max_spp - o.min_spp);
  const int w = map.width, h = map.height;
  auto held = [&](size_t i) { return !fixed.empty() && fixed[i] != 0; };
  ImageU8 out(w, h);
  std::vector<int> counts(n);
  if (o.mean_spp <= 0.f || n == 0) {
    for (size_t i = 0; i < n; ++i)
      counts[i] = o.min_spp + (held(i) ? 0 : int(std::floor(s.pixels[i] * range + 0.5f)));
  } else {
    // Budget: continuous counts min + clamp(k S + t) (max - min), capped, are continuous and
    // monotone in k and t, so bisection finds the k whose total is the goal (t = 0); the
    // largest remainders then make the integer total exactly round(goal). When even every
    // salient pixel at the maximum falls short (a flat or black preview has S = 0 everywhere),
    // the rest of the budget lifts all free pixels alike (t > 0) instead of being lost.
    const double target = double(o.mean_spp) * double(n);
    std::vector<double> v(n);
    double lift = 0.0;  // t
    // Held pixels as S = -1: their count is min whatever k and t (clamped below at 0).
    std::vector<float> sv(n);
    for (size_t i = 0; i < n; ++i) sv[i] = held(i) ? -1.f : s.pixels[i];
    const double min_spp = o.min_spp;
    auto fill = [&](double k) {
      double total = 0;
      const float* __restrict sp = sv.data();
      double* __restrict vp = v.data();
      const double r = range;
      // The held pixels' S of -1 gives k * -1 + t < 0 for any k above t, so 0 after the clamp.
#pragma omp simd reduction(+ : total)
      for (size_t i = 0; i < n; ++i) {
        const double x = sp[i] < 0.f ? 0.0 : std::min(k * double(sp[i]) + lift, 1.0);
        vp[i] = min_spp + x * r;
        total += vp[i];
      }
      if (o.max_jump > 0) {
        cap_jumps(&v, w, h, double(o.max_jump));
        total = 0;
        for (double x : v) total += x;
      }
      return total;
    };
    auto integer_counts = [&](double goal) {
      lift = 0.0;
      // The total is monotone and piecewise linear in k. Stop once it is within a thousandth
      // of a sample of the goal (the counts are integers).
      const double hi = budget_scale(fill, goal, 1e-3, kMaxScale);
      if (fill(hi) < goal) {
        // Every pixel with S > 0 is at the maximum: lift the others.
        double tlo = 0.0, thi = 1.0;
        for (int it = 0; it < 100 && thi - tlo > 1e-14; ++it) {
          lift = 0.5 * (tlo + thi);
          (fill(hi) < goal ? tlo : thi) = lift;
        }
        lift = thi;
      }
      const double reached = fill(hi);  // >= goal unless the goal is out of reach
      st.scale = hi;
      st.lift = lift;
      round_largest_remainders(v, std::llround(std::min(goal, reached)), &counts);
    };
    integer_counts(target);
    if (o.max_jump > 0) {
      // Rounding both ways can leave steps of max_jump + 1, which the integer cap below
      // raises; aim lower by what it added, a few times (it converges in one or two).
      double goal = target;
      for (int attempt = 0; attempt < 4; ++attempt) {
        std::vector<int> capped = counts;
        cap_jumps(&capped, w, h, o.max_jump);
        int64_t total = 0;
        for (int c : capped) total += c;
        const double over = double(total) - target;
        if (std::abs(over) <= 1e-3 * target) break;
        goal -= over;
        integer_counts(goal);
      }
    }
  }
  if (o.max_jump > 0) {
    // Integer counts can still step by max_jump + 1 where rounding went both ways: raise.
    std::vector<int> before = counts;
    cap_jumps(&counts, w, h, o.max_jump);
    for (size_t i = 0; i < n; ++i) st.raised += counts[i] > before[i];
  }
  for (size_t i = 0; i < n; ++i) {
    out.pixels[i] = uint8_t(counts[i]);
    st.total += uint64_t(counts[i]);
  }
  if (!fixed.empty())
    for (uint8_t f : fixed) st.fixed += f != 0;
  st.mean = n ? double(st.total) / double(n) : 0.0;
  if (stats_ptr) *stats_ptr = st;
  return out;
}

ImageF pooled_sample_variance(const ImageF& a, const ImageF& b, const ImageU8& na,
                              const ImageU8& nb, float sigma, PoolStats* stats) {
  const size_t n = a.pixels.size();
  if (b.width != a.width || b.height != a.height || na.width != a.width ||
      na.height != a.height || nb.width != a.width || nb.height != a.height)
    throw std::invalid_argument("pooled_sample_variance: the images differ in size");
  if (!(sigma > 0.f) || sigma > 1000.f)
    throw std::invalid_argument("pooled_sample_variance: sigma must be above 0 and at most 1000");
  if (stats) *stats = {};
  ImageF estimate(a.width, a.height), has(a.width, a.height);
  double global_sum = 0, global_count = 0;
  for (size_t i = 0; i < n; ++i) {
    const float d = a.pixels[i] - b.pixels[i];
    const int x = na.pixels[i], y = nb.pixels[i];
    if (x == 0 || y == 0 || !std::isfinite(d)) continue;
    estimate.pixels[i] = d * d / (1.f / float(x) + 1.f / float(y));
    has.pixels[i] = 1.f;
    global_sum += estimate.pixels[i];
    global_count += 1;
  }
  if (n == 0 || global_count == 0) return ImageF(a.width, a.height);
  constexpr float kWide = 8.f;
  constexpr double kTrust = 1.5;
  const float global = float(global_sum / global_count);
  const ImageF wide_sum = blur(estimate, kWide * sigma), wide_weight = blur(has, kWide * sigma);
  ImageF out(a.width, a.height);
  double t2 = 0, pairs = 0;
  for (size_t i = 0; i < n; ++i) {
    const float wide =
        wide_weight.pixels[i] > 1e-3f ? wide_sum.pixels[i] / wide_weight.pixels[i] : global;
    out.pixels[i] = wide;
    if (has.pixels[i] > 0.f && wide > 0.f) {
      const double t = double(estimate.pixels[i]) / double(wide);
      t2 += t * t;
      pairs += 1;
    }
  }
  const double dispersion = pairs > 0 ? t2 / pairs : 0.0;
  const double trust =
      dispersion > 3.0 ? std::min(1.0, kTrust * (dispersion - 3.0) / (dispersion - 1.0)) : 0.0;
  if (stats) {
    stats->dispersion = dispersion;
    stats->trust = trust;
  }
  if (trust > 0.0) {
    const ImageF sum = blur(estimate, sigma), weight = blur(has, sigma);
    for (size_t i = 0; i < n; ++i) {
      const float wide = out.pixels[i];
      const float local = weight.pixels[i] > 1e-3f ? sum.pixels[i] / weight.pixels[i] : wide;
      out.pixels[i] = std::max(0.f, wide + float(trust) * (local - wide));
    }
  }
  return out;
}

ImageU8 allocate_top_up(const ImageF& weights, const ImageF& variance, const ImageU8& already,
                        std::span<const uint8_t> fixed, uint64_t samples, int max_spp,
                        AllocationStats* stats_ptr) {
  const size_t n = weights.pixels.size();
  if (variance.width != weights.width || variance.height != weights.height ||
      already.width != weights.width || already.height != weights.height ||
      (!fixed.empty() && fixed.size() != n))
    throw std::invalid_argument("allocate_top_up: the images differ in size");
  if (max_spp < 1 || max_spp > 255)
    throw std::invalid_argument("max spp must be 1 to 255, got " + std::to_string(max_spp));
  // score < 0: no top-up (held, or already at the cap); 0: only the even lift; > 0: sqrt(w v).
  std::vector<float> score(n);
  std::vector<float> base(n);  // already, as float
  double room_scored = 0, room_free = 0;
  for (size_t i = 0; i < n; ++i) {
    base[i] = float(already.pixels[i]);
    const bool held = (!fixed.empty() && fixed[i] != 0) || already.pixels[i] >= max_spp;
    const float w = weights.pixels[i], v = variance.pixels[i];
    const float wv = (w > 0.f && v > 0.f) ? w * v : 0.f;  // NaN -> 0
    score[i] = held ? -1.f : (std::isfinite(wv) ? std::sqrt(wv) : 0.f);
    if (score[i] > 0.f) room_scored += max_spp - base[i];
    else if (score[i] == 0.f) room_free += max_spp - base[i];
  }
  const double cap = max_spp;
  // The total of the continuous extras for scale k (scored pixels) and level L (the others);
  // `fill` also writes them, once k and L are settled.
  std::vector<double> extra(n, 0.0);
  auto extra_of = [&](size_t i, double k, double level) {
    const float s = score[i];
    const double t = s > 0.f ? std::min(cap, k * double(s)) : s == 0.f ? std::min(cap, level) : 0.0;
    return std::max(0.0, t - double(base[i]));
  };
  auto total = [&](double k, double level) {
    double sum = 0;
    for (size_t i = 0; i < n; ++i) sum += extra_of(i, k, level);
    return sum;
  };
  auto fill = [&](double k, double level) {
    double sum = 0;
    for (size_t i = 0; i < n; ++i) sum += extra[i] = extra_of(i, k, level);
    return sum;
  };
  const double goal = double(samples);
  double k = 0, level = 0;
  if (goal >= room_scored) {
    k = 1e30;  // every scored pixel at the cap
    if (goal > room_scored && room_free > 0) {
      double lo = 0, hi = cap;
      for (int it = 0; it < 60; ++it) {
        const double mid = 0.5 * (lo + hi);
        (total(k, mid) < goal ? lo : hi) = mid;
      }
      level = hi;
    }
  } else if (goal > 0) {
    // The total is continuous, non-decreasing and piecewise linear in k, and reachable (the
    // goal is under the scored pixels' room): to a thousandth of a sample. The bound, 4^50,
    // only brackets.
    k = budget_scale([&](double x) { return total(x, 0); }, goal, 1e-3, 0x1p100);
  }
  const double reached = goal > 0 ? fill(k, level) : fill(0, 0);
  // Integers: floors, then one more to the largest fractional parts until the total is met.
  ImageU8 out(weights.width, weights.height);
  int64_t floor_total = 0;
  std::vector<size_t> fractional;
  for (size_t i = 0; i < n; ++i) {
    const double f = std::floor(extra[i]);
    out.pixels[i] = uint8_t(f);
    floor_total += int64_t(f);
    if (extra[i] - f > 0) fractional.push_back(i);
  }
  int64_t more = std::clamp<int64_t>(std::llround(std::min(goal, reached)) - floor_total, 0,
                                     int64_t(fractional.size()));
  if (more > 0) {
    auto larger = [&](size_t x, size_t y) {
      const double fx = extra[x] - std::floor(extra[x]), fy = extra[y] - std::floor(extra[y]);
      return fx > fy || (fx == fy && x < y);
    };
    std::nth_element(fractional.begin(), fractional.begin() + (more - 1), fractional.end(), larger);
    for (int64_t j = 0; j < more; ++j) ++out.pixels[fractional[size_t(j)]];
  }
  AllocationStats st;
  for (size_t i = 0; i < n; ++i) st.total += out.pixels[i];
  st.mean = n ? double(st.total) / double(n) : 0.0;
  st.scale = k;
  st.lift = level;
  if (!fixed.empty())
    for (uint8_t f : fixed) st.fixed += f != 0;
  if (stats_ptr) *stats_ptr = st;
  return out;
}

}  // namespace sel::selective
