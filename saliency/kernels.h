// The engine's kernels (internal to saliency/): the fast tone map and exponential, the
// pyramid's filter and its planes, and the row and span loops of both models, each written so
// that GCC vectorises it. In a header so that each stage's file inlines them as before.
#pragma once

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/math.h"
#include "saliency/attention.h"

namespace sel::saliency::detail {

// exp(-x) for x >= 0 (0 from x = 87 on, where e^-x is below float's normal range): 2^-n
// times a degree-8 Taylor series of e^y on y in (-ln 2, 0], relative error under 2e-7.
// Written so that the per-pixel loops vectorise; std::exp does not, and costs ~6 ms per
// 900x900 map on one core.
inline float exp_neg(float x) {
  x = x < 87.f ? x : 87.f;
  const float t = x * 1.44269504f;
  const float n = std::floor(t);
  const float y = (n - t) * 0.693147181f;
  float p = 1.f / 40320.f;
  p = p * y + 1.f / 5040.f;
  p = p * y + 1.f / 720.f;
  p = p * y + 1.f / 120.f;
  p = p * y + 1.f / 24.f;
  p = p * y + 1.f / 6.f;
  p = p * y + 0.5f;
  p = p * y + 1.f;
  p = p * y + 1.f;
  const float r = p * std::bit_cast<float>((127 - int(n)) << 23);
  return x < 87.f ? r : 0.f;
}

// The Gaussian fall-off exp(-(x / a)^2 / (2 s^2)) as exp_neg(x^2 * k).
inline float falloff_k(float a, float s) { return 1.f / (2.f * a * a * s * s); }

static_assert(sizeof(vec3) == 3 * sizeof(float), "the tone map reads vec3 arrays as floats");
static_assert(sizeof(vec2) == 2 * sizeof(float), "the motion channel reads vec2 arrays as floats");

constexpr int kMaxLevels = 9;
constexpr int kPairs[6][2] = {{2, 5}, {2, 6}, {3, 6}, {3, 7}, {4, 7}, {4, 8}};

// sRGB encode (IEC 61966-2-1) of exposure * x clamped to [0, 1], NaN -> 0, without a table:
// v^(1/2.4) = 2^(log2(v) / 2.4), log2 v = e + log2(m) from the exponent bits and the mantissa
// m in [1, 2), then 2^y = 2^floor(y) 2^frac(y). log2(m) and 2^f are polynomials of degree 7 and
// 5 interpolating at Chebyshev nodes (max error 3.7e-7 and 1.1e-7). The encoded value is
// within 3e-7 of the formula on [0, 1] in a float32 sweep: the classic model's centre-surround
// differences of nearby values are checked to 1e-6, and lower degrees (7e-7, 9e-6) failed. No
// division and no gathers, so the row loop vectorises: a 4097-entry table with two gathers per
// value cost twice as much; an atanh series of (m - 1) / (m + 1) needs a division.
inline float tonemap_fast(float x, float exposure) {
  float v = exposure * x;
  v = v > 0.f ? v : 0.f;  // NaN -> 0
  v = v < 1.f ? v : 1.f;
  const int bits = std::bit_cast<int>(v);
  const float e = float((bits >> 23) - 127);
  const float m1 = std::bit_cast<float>((bits & 0x7fffff) | 0x3f800000) - 1.f;  // [0, 1)
  float lg = 0.0144403525f;
  lg = lg * m1 - 0.0756513747f;
  lg = lg * m1 + 0.188752738f;
  lg = lg * m1 - 0.321960285f;
  lg = lg * m1 + 0.472086916f;
  lg = lg * m1 - 0.720316064f;
  lg = lg * m1 + 1.44264755f;
  lg = lg * m1 + 3.6856141e-07f;
  const float y = (e + lg) * (1.f / 2.4f);  // <= 0
  const float n = std::floor(y);
  const float f = y - n;                    // [0, 1)
  float p = 0.00189375406f;
  p = p * f + 0.00894959042f;
  p = p * f + 0.0558603371f;
  p = p * f + 0.240141818f;
  p = p * f + 0.69315449f;
  p = p * f + 0.999999898f;
  // n >= -53 (v = 0 has e = -127), so 127 + n is a normal float's exponent: no clamp.
  const float pw = p * std::bit_cast<float>((127 + int(n)) << 23);
  const float encoded = v < 1.f ? 1.055f * pw - 0.055f : 1.f;  // white exactly 1
  return v <= 0.0031308f ? 12.92f * v : encoded;
}

// Three planes of one size (a pyramid level, or an intermediate).
struct Planes {
  int w = 0, h = 0;
  std::vector<float> c[3];
  void resize(int nw, int nh, int planes = 3) {
    w = nw;
    h = nh;
    for (int p = 0; p < 3; ++p) c[p].resize(p < planes ? size_t(nw) * size_t(nh) : 0);
  }
  float* row(int p, int y) { return c[p].data() + size_t(y) * size_t(w); }
  const float* row(int p, int y) const { return c[p].data() + size_t(y) * size_t(w); }
};

// [1 3 3 1] / 8 around 2i + 0.5, indices clamped: out has floor(n / 2) entries.
inline void filter_row(const float* in, int n, float* out, int n_out) {
  auto edge = [&](int i) {
    const int a = std::max(2 * i - 1, 0), b = 2 * i, c = std::min(2 * i + 1, n - 1),
              d = std::min(2 * i + 2, n - 1);
    out[i] = 0.125f * (in[a] + in[d]) + 0.375f * (in[b] + in[c]);
  };
  if (n_out <= 2) {
    for (int i = 0; i < n_out; ++i) edge(i);
    return;
  }
  edge(0);
  // Interior: no clamping, so that it vectorises. 2i + 2 <= n - 1 for i <= (n - 3) / 2.
  const int last = std::min(n_out - 1, (n - 3) / 2);
  for (int i = 1; i <= last; ++i)
    out[i] = 0.125f * (in[2 * i - 1] + in[2 * i + 2]) + 0.375f * (in[2 * i] + in[2 * i + 1]);
  for (int i = last + 1; i < n_out; ++i) edge(i);
}

// Level L -> L + 1: rows filtered in x into `tmp` (w/2 x h), then columns in y.
void downsample(const Planes& src, Planes* dst, Planes* tmp, int planes);

using attention::Taps;

// The row loops of the centre-surround stage, apart so that restrict tells the compiler the
// rows do not overlap (without it they stay scalar: 6.6 ms of a 900x900 map).
// first: the row's first pair, stored rather than added (no zeroing pass).
template <bool first>
void add_pair_itti(const float* __restrict c0, const float* __restrict c1,
                   const float* __restrict c2, const float* __restrict s0,
                   const float* __restrict s1, const float* __restrict s2, int n,
                   float* __restrict rg, float* __restrict by, float* __restrict lo) {
  for (int x = 0; x < n; ++x) {  // planes: R-G, B-Y, L
    const float a = std::abs(c0[x] + s0[x]), b = std::abs(c1[x] + s1[x]),
                c = std::abs(s2[x] - c2[x]);
    rg[x] = first ? a : rg[x] + a;
    by[x] = first ? b : by[x] + b;
    lo[x] = first ? c : lo[x] + c;
  }
}

template <bool first>
void add_pair_printed(const float* __restrict c0, const float* __restrict c1,
                      const float* __restrict c2, const float* __restrict s0,
                      const float* __restrict s1, const float* __restrict s2, int n,
                      float* __restrict rg, float* __restrict by, float* __restrict lo) {
  for (int x = 0; x < n; ++x) {  // planes: R, G, B
    const float a = std::abs(std::abs(c1[x] - s0[x]) - std::abs(c0[x] - s1[x]));
    const float b = std::abs(std::abs(c2[x] - 0.5f * (s1[x] + s0[x])) -
                             std::abs(0.5f * (c1[x] + c0[x]) - s2[x]));
    const float c = std::abs((0.64f * s0[x] + 0.32f * s1[x] + 0.04f * s2[x]) -
                             (0.64f * c0[x] + 0.32f * c1[x] + 0.04f * c2[x]));
    rg[x] = first ? a : rg[x] + a;
    by[x] = first ? b : by[x] + b;
    lo[x] = first ? c : lo[x] + c;
  }
}

inline void lerp_row(const float* __restrict a, const float* __restrict b, float t, int n,
              float* __restrict out) {
  for (int x = 0; x < n; ++x) out[x] = a[x] + (b[x] - a[x]) * t;
}

// A working-level map (w x h, pyramid level `level`) to full resolution W x H with the
// pyramid's pixel-centre convention: first in x at its own height (w-sized gathers, h rows), then
// each output row a vectorised lerp of two of those rows. `after_rows`, if set, runs on each
// band of finished rows [y0, y1).
template <class AfterRows>
void upsample_level(const float* src, int w, int h, int level, int W, int H, Taps* taps,
                    std::vector<float>* xbuf, float* dst, const AfterRows& after_rows) {
  taps->make(W, w, level);
  xbuf->resize(size_t(W) * size_t(h));
  float* up = xbuf->data();
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 8), [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y < r.end(); ++y) {
      const float* s = src + size_t(y) * size_t(w);
      float* d = up + size_t(y) * size_t(W);
      for (int x = 0; x < W; ++x) {
        const float a = s[taps->i0[size_t(x)]], b = s[taps->i1[size_t(x)]];
        d[x] = a + (b - a) * taps->t[size_t(x)];
      }
    }
  });
  const float scale = 1.f / float(1 << level);
  tbb::parallel_for(tbb::blocked_range<int>(0, H, 16), [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y < r.end(); ++y) {
      const float v = std::clamp((float(y) + 0.5f) * scale - 0.5f, 0.f, float(h - 1));
      const int j0 = std::min(int(v), h - 1), j1 = std::min(j0 + 1, h - 1);
      lerp_row(up + size_t(j0) * size_t(W), up + size_t(j1) * size_t(W), v - float(j0), W,
               dst + size_t(y) * size_t(W));
    }
    after_rows(r.begin(), r.end());
  });
}

// Row y of |Sobel_x| + |Sobel_y| of `lum` (w x h), indices clamped (both models' edges).
inline void sobel_row(const float* lum, int w, int h, int y, float* __restrict e) {
  const float* a = lum + size_t(std::max(y - 1, 0)) * size_t(w);
  const float* b = lum + size_t(y) * size_t(w);
  const float* c = lum + size_t(std::min(y + 1, h - 1)) * size_t(w);
  for (int x = 0; x < w; ++x) {
    const int xl = std::max(x - 1, 0), xr = std::min(x + 1, w - 1);
    const float gx = (a[xr] - a[xl]) + 2.f * (b[xr] - b[xl]) + (c[xr] - c[xl]);
    const float gy = (c[xl] + 2.f * c[x] + c[xr]) - (a[xl] + 2.f * a[x] + a[xr]);
    e[x] = std::abs(gx) + std::abs(gy);
  }
}

// v *= scale, returning max(m, max v). The values are finite and >= 0, so the order of the
// max reduction does not matter (omp simd: vectorised without -ffast-math).
inline float scale_and_max(float* __restrict v, int n, float scale, float m) {
#pragma omp simd reduction(max : m)
  for (int x = 0; x < n; ++x) {
    const float a = v[x] * scale;
    v[x] = a;
    m = a > m ? a : m;
  }
  return m;
}

// One input row (packed RGB floats) tone-mapped into three planes; returns the pixels with a
// non-finite channel (x - x is NaN for NaN and +-inf, 0 otherwise). Split first, then one
// plane at a time: with the three channels in one loop the polynomials' constants no longer
// fit the vector registers and spill.
inline int tonemap_row(const float* __restrict rgb, int n, float exposure, float* __restrict p0,
                float* __restrict p1, float* __restrict p2) {
  int bad = 0;
#pragma omp simd reduction(+ : bad)
  for (int x = 0; x < n; ++x) {
    const float r = rgb[3 * x], g = rgb[3 * x + 1], b = rgb[3 * x + 2];
    bad += !(r - r == 0.f && g - g == 0.f && b - b == 0.f) ? 1 : 0;
    p0[x] = r;
    p1[x] = g;
    p2[x] = b;
  }
  for (float* __restrict p : {p0, p1, p2}) {
#pragma omp simd
    for (int x = 0; x < n; ++x) p[x] = tonemap_fast(p[x], exposure);
  }
  return bad;
}

// R, G, B -> Itti's R-G, B-Y and the luminance, in place.
inline void opponent_row(float* __restrict p0, float* __restrict p1, float* __restrict p2, int n) {
#pragma omp simd
  for (int x = 0; x < n; ++x) {
    const float R = p0[x], G = p1[x], B = p2[x];
    p0[x] = R - G;
    p1[x] = B - 0.5f * (R + G);
    p2[x] = 0.64f * R + 0.32f * G + 0.04f * B;
  }
}

// Values that are NaN or infinite (x - x is NaN for both, 0 otherwise).
inline int count_nonfinite(const float* __restrict v, size_t n) {
  int bad = 0;
#pragma omp simd reduction(+ : bad)
  for (size_t i = 0; i < n; ++i) bad += v[i] - v[i] == 0.f ? 0 : 1;
  return bad;
}

// S_M of motion vectors (packed x, y floats); k2: (deg/s per px/frame)^2; threshold2: the
// squared stationary speed, above 0. NaN and infinite motion give v^2 = 1e30 and so S_M = 0.
// Written so that GCC 12 vectorises it: a `finite ? raw : 0` select or a second comparison
// in the store keeps it scalar (4x slower).
inline void motion_span(const float* __restrict m, size_t n, float k2, float kk, float threshold2,
                 float* __restrict out) {
#pragma omp simd
  for (size_t i = 0; i < n; ++i) {
    const float x = m[2 * i], y = m[2 * i + 1];
    const float raw = (x * x + y * y) * k2;
    const float v2 = raw < 1e30f ? raw : 1e30f;
    const float s = exp_neg(v2 * kk);
    out[i] = v2 >= threshold2 ? s : 0.f;
  }
}

// S_D; background (+inf) and NaN give |d| = 1e18 and so 0.
inline void depth_span(const float* __restrict z, size_t n, float offset, float scale, float kk,
                float* __restrict out) {
#pragma omp simd
  for (size_t i = 0; i < n; ++i) {
    const float raw = std::abs((z[i] - offset) * scale);
    const float d = raw < 1e18f ? raw : 1e18f;
    out[i] = exp_neg(d * d * kk);
  }
}

inline void lookup_span(const uint32_t* __restrict id, size_t n, const float* __restrict table,
                 float* __restrict out) {
#pragma omp simd
  for (size_t i = 0; i < n; ++i) out[i] = table[id[i]];
}

inline void scale_span(float* __restrict m, size_t n, float s) {
#pragma omp simd
  for (size_t i = 0; i < n; ++i) m[i] *= s;
}

template <bool first>
void add_span(const float* __restrict m, size_t n, float w, float* __restrict out) {
#pragma omp simd
  for (size_t i = 0; i < n; ++i) out[i] = first ? w * m[i] : out[i] + w * m[i];
}

// Itti's N(.) factor of a channel map (any positive scale): (1 - m)^2, m the mean of the local
// maxima of its cell maxima other than the global maximum, relative to it. Cells are square,
// max(1, width / 48) pixels, and a local maximum is a cell at least as large as its 8
// neighbours and at least a tenth of the maximum (smaller ones are texture, not peaks).
float itti_factor(const float* map, int width, int height, std::vector<float>* cells_buf);

}  // namespace sel::saliency::detail
