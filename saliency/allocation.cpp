#include "saliency/allocation.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace sel::saliency {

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

// Separable Gaussian, radius ceil(3 sigma), indices clamped to the image.
ImageF blur(const ImageF& in, float sigma) {
  const int r = std::max(1, int(std::ceil(3.f * sigma)));
  std::vector<float> k(size_t(2 * r + 1));
  float sum = 0.f;
  for (int i = -r; i <= r; ++i) sum += k[size_t(i + r)] = std::exp(-0.5f * float(i * i) / (sigma * sigma));
  for (float& v : k) v /= sum;
  const int w = in.width, h = in.height;
  ImageF tmp(w, h), out(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float a = 0.f;
      for (int i = -r; i <= r; ++i) a += k[size_t(i + r)] * in.at(std::clamp(x + i, 0, w - 1), y);
      tmp.at(x, y) = a;
    }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float a = 0.f;
      for (int i = -r; i <= r; ++i) a += k[size_t(i + r)] * tmp.at(x, std::clamp(y + i, 0, h - 1));
      out.at(x, y) = a;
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

}  // namespace

ImageU8 allocate(const ImageF& map, const AllocationOptions& o, std::span<const uint8_t> fixed,
                 AllocationStats* stats_ptr) {
  validate(o);
  const size_t n = map.pixels.size();
  if (!fixed.empty() && fixed.size() != n)
    throw std::invalid_argument("allocate: the fixed-pixel mask does not match the map");
  ImageF s(map.width, map.height);
  for (size_t i = 0; i < n; ++i) {
    const float v = map.pixels[i];
    s.pixels[i] = v > 0.f ? std::min(v, 1.f) : 0.f;  // NaN -> 0
  }
  if (o.smooth > 0.f && n > 0) s = blur(s, o.smooth);
  if (o.stretch && n > 0) {
    const float peak = *std::max_element(s.pixels.begin(), s.pixels.end());
    if (peak >= 0.05f)
      for (float& v : s.pixels) v /= peak;
  }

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
    auto fill = [&](double k) {
      double total = 0;
      for (size_t i = 0; i < n; ++i)
        v[i] = o.min_spp + (held(i) ? 0.0 : std::min(k * s.pixels[i] + lift, 1.0) * range);
      if (o.max_jump > 0) cap_jumps(&v, w, h, double(o.max_jump));
      for (double x : v) total += x;
      return total;
    };
    auto integer_counts = [&](double goal) {
      lift = 0.0;
      double lo = 0.0, hi = 1.0;
      while (fill(hi) < goal && hi < 1e12) {
        lo = hi;
        hi *= 4.0;
      }
      if (fill(hi) < goal) {
        // Every pixel with S > 0 is at the maximum: lift the others.
        double tlo = 0.0, thi = 1.0;
        for (int it = 0; it < 100 && thi - tlo > 1e-14; ++it) {
          lift = 0.5 * (tlo + thi);
          (fill(hi) < goal ? tlo : thi) = lift;
        }
        lift = thi;
      } else {
        for (int it = 0; it < 100 && hi - lo > 1e-14 * hi; ++it) {
          const double mid = 0.5 * (lo + hi);
          (fill(mid) < goal ? lo : hi) = mid;
        }
      }
      const double reached = fill(hi);  // >= goal unless the goal is out of reach
      st.scale = hi;
      st.lift = lift;
      std::vector<size_t> order;
      int64_t floor_total = 0;
      for (size_t i = 0; i < n; ++i) {
        counts[i] = int(std::floor(v[i]));
        floor_total += counts[i];
        if (v[i] > counts[i]) order.push_back(i);
      }
      const int64_t want = std::llround(std::min(goal, reached));
      const int64_t extra = std::clamp<int64_t>(want - floor_total, 0, int64_t(order.size()));
      // Largest fractional parts first; ties by index, so equal values stay deterministic.
      std::nth_element(order.begin(), order.begin() + extra, order.end(),
                       [&](size_t a, size_t b) {
                         const double fa = v[a] - counts[a], fb = v[b] - counts[b];
                         return fa > fb || (fa == fb && a < b);
                       });
      for (int64_t e = 0; e < extra; ++e) ++counts[order[size_t(e)]];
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

}  // namespace sel::saliency
