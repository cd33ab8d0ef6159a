#include "saliency/saliency.h"

#include "core/timing.h"
#include "saliency/attention.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace sel::saliency {

int channel_index(std::string_view name) {
  for (int i = 0; i < kChannelCount; ++i)
    if (kChannelNames[size_t(i)] == name) return i;
  return -1;
}

std::string_view state_name(ChannelState s) {
  switch (s) {
    case ChannelState::kComputed: return "computed";
    case ChannelState::kZeroWeight: return "weight 0";
    case ChannelState::kStill: return "still frame";
    case ChannelState::kNoInput: return "no input";
    case ChannelState::kImageTooSmall: return "image too small";
    case ChannelState::kNotInModel: return "not in the classic model";
  }
  return "?";
}

namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument(what);
}

bool positive(float v) { return std::isfinite(v) && v > 0.f; }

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
void downsample(const Planes& src, Planes* dst, Planes* tmp, int planes) {
  const int w2 = src.w / 2, h2 = src.h / 2;
  tmp->resize(w2, src.h, planes);
  dst->resize(w2, h2, planes);
  const bool big = size_t(src.w) * size_t(src.h) > 16384;
  auto rows_x = [&](int y0, int y1) {
    for (int p = 0; p < planes; ++p)
      for (int y = y0; y < y1; ++y) filter_row(src.row(p, y), src.w, tmp->row(p, y), w2);
  };
  auto rows_y = [&](int y0, int y1) {
    for (int p = 0; p < planes; ++p)
      for (int y = y0; y < y1; ++y) {
        const float* a = tmp->row(p, std::max(2 * y - 1, 0));
        const float* b = tmp->row(p, 2 * y);
        const float* c = tmp->row(p, std::min(2 * y + 1, src.h - 1));
        const float* d = tmp->row(p, std::min(2 * y + 2, src.h - 1));
        float* o = dst->row(p, y);
        for (int x = 0; x < w2; ++x) o[x] = 0.125f * (a[x] + d[x]) + 0.375f * (b[x] + c[x]);
      }
  };
  if (big) {
    tbb::parallel_for(tbb::blocked_range<int>(0, src.h, 32),
                      [&](const tbb::blocked_range<int>& r) { rows_x(r.begin(), r.end()); });
    tbb::parallel_for(tbb::blocked_range<int>(0, h2, 16),
                      [&](const tbb::blocked_range<int>& r) { rows_y(r.begin(), r.end()); });
  } else {
    rows_x(0, src.h);
    rows_y(0, h2);
  }
}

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

void lerp_row(const float* __restrict a, const float* __restrict b, float t, int n,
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
void sobel_row(const float* lum, int w, int h, int y, float* __restrict e) {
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
float scale_and_max(float* __restrict v, int n, float scale, float m) {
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
int tonemap_row(const float* __restrict rgb, int n, float exposure, float* __restrict p0,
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
void opponent_row(float* __restrict p0, float* __restrict p1, float* __restrict p2, int n) {
#pragma omp simd
  for (int x = 0; x < n; ++x) {
    const float R = p0[x], G = p1[x], B = p2[x];
    p0[x] = R - G;
    p1[x] = B - 0.5f * (R + G);
    p2[x] = 0.64f * R + 0.32f * G + 0.04f * B;
  }
}

// Values that are NaN or infinite (x - x is NaN for both, 0 otherwise).
int count_nonfinite(const float* __restrict v, size_t n) {
  int bad = 0;
#pragma omp simd reduction(+ : bad)
  for (size_t i = 0; i < n; ++i) bad += v[i] - v[i] == 0.f ? 0 : 1;
  return bad;
}

// S_M of motion vectors (packed x, y floats); k2: (deg/s per px/frame)^2; threshold2: the
// squared stationary speed, above 0. NaN and infinite motion give v^2 = 1e30 and so S_M = 0.
// Written so that GCC 12 vectorises it: a `finite ? raw : 0` select or a second comparison
// in the store keeps it scalar (4x slower).
void motion_span(const float* __restrict m, size_t n, float k2, float kk, float threshold2,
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
void depth_span(const float* __restrict z, size_t n, float offset, float scale, float kk,
                float* __restrict out) {
#pragma omp simd
  for (size_t i = 0; i < n; ++i) {
    const float raw = std::abs((z[i] - offset) * scale);
    const float d = raw < 1e18f ? raw : 1e18f;
    out[i] = exp_neg(d * d * kk);
  }
}

void lookup_span(const uint32_t* __restrict id, size_t n, const float* __restrict table,
                 float* __restrict out) {
#pragma omp simd
  for (size_t i = 0; i < n; ++i) out[i] = table[id[i]];
}

// Itti's N(.) factor of a channel map (any positive scale): (1 - m)^2, m the mean of the local
// maxima of its cell maxima other than the global maximum, relative to it. Cells are square,
// max(1, width / 48) pixels, and a local maximum is a cell at least as large as its 8
// neighbours and at least a tenth of the maximum (smaller ones are texture, not peaks).
float itti_factor(const float* map, int width, int height, std::vector<float>* cells_buf) {
  const int b = std::max(1, width / 48);
  const int cw = (width + b - 1) / b, ch = (height + b - 1) / b;
  std::vector<float>& cells = *cells_buf;
  cells.assign(size_t(cw) * size_t(ch), 0.f);
  tbb::parallel_for(tbb::blocked_range<int>(0, ch), [&](const tbb::blocked_range<int>& r) {
    for (int cy = r.begin(); cy < r.end(); ++cy)
      for (int y = cy * b; y < std::min(height, (cy + 1) * b); ++y) {
        const float* row = map + size_t(y) * size_t(width);
        float* c = cells.data() + size_t(cy) * size_t(cw);
        for (int cx = 0; cx < cw; ++cx) {
          float m = c[cx];
          for (int x = cx * b; x < std::min(width, (cx + 1) * b); ++x) m = std::max(m, row[x]);
          c[cx] = m;
        }
      }
  });
  float top = 0.f;
  for (float v : cells) top = std::max(top, v);
  if (!(top > 0.f)) return 1.f;
  double sum = 0;
  size_t count = 0;
  bool skipped_top = false;
  for (int cy = 0; cy < ch; ++cy)
    for (int cx = 0; cx < cw; ++cx) {
      const float v = cells[size_t(cy) * size_t(cw) + size_t(cx)];
      if (v < 0.1f * top) continue;
      bool peak = true;
      for (int dy = -1; dy <= 1 && peak; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int x = cx + dx, y = cy + dy;
          if ((dx || dy) && x >= 0 && y >= 0 && x < cw && y < ch &&
              cells[size_t(y) * size_t(cw) + size_t(x)] > v) {
            peak = false;
            break;
          }
        }
      if (!peak) continue;
      if (v == top && !skipped_top) {
        skipped_top = true;  // the global maximum itself
        continue;
      }
      sum += v;
      ++count;
    }
  const double m = count ? sum / double(count) / double(top) : 0.0;
  return float((1.0 - m) * (1.0 - m));
}

void scale_span(float* __restrict m, size_t n, float s) {
#pragma omp simd
  for (size_t i = 0; i < n; ++i) m[i] *= s;
}

template <bool first>
void add_span(const float* __restrict m, size_t n, float w, float* __restrict out) {
#pragma omp simd
  for (size_t i = 0; i < n; ++i) out[i] = first ? w * m[i] : out[i] + w * m[i];
}

}  // namespace

Options Options::classic() {
  Options o;
  o.model = Model::kClassic;
  o.weights = {1, 1, 1, 1, 0, 1, 1, 1, 0};
  o.habituation_h = 8.f;
  return o;
}

void validate(const Options& o) {
  float total = 0.f;
  for (int i = 0; i < kChannelCount; ++i) {
    const float w = o.weights[size_t(i)];
    require(std::isfinite(w) && w >= 0.f, "saliency: the weight of " +
                                              std::string(kChannelNames[size_t(i)]) +
                                              " must be a finite number >= 0");
    total += w;
  }
  require(total > 0.f, "saliency: at least one channel needs a weight above 0");
  require(positive(o.exposure), "saliency: exposure must be > 0");
  require(std::isfinite(o.noise_floor) && o.noise_floor > 0.f,
          "saliency: noise floor must be > 0");
  require(positive(o.view_angle) && o.view_angle < 360.f,
          "saliency: view angle must be in (0, 360) degrees");
  require(std::isfinite(o.degrees_per_pixel) && o.degrees_per_pixel >= 0.f,
          "saliency: degrees per pixel must be >= 0 (0: from the view angle)");
  require(positive(o.fps), "saliency: fps must be > 0");
  require(std::isfinite(o.stationary) && o.stationary >= 0.f,
          "saliency: the stationary threshold must be >= 0 deg/s");
  require(positive(o.motion_m) && positive(o.motion_a), "saliency: motion m and A_M must be > 0");
  require(positive(o.depth_d) && positive(o.depth_a), "saliency: depth d and A_D must be > 0");
  require(std::isfinite(o.depth_unit) && o.depth_unit >= 0.f,
          "saliency: depth unit must be >= 0 (0: the frame's depth range)");
  require(positive(o.habituation_h) && positive(o.habituation_a),
          "saliency: habituation h and A_H must be > 0");
  require(o.competition_iterations >= 0 && o.competition_iterations <= 20,
          "saliency: competition iterations must be 0 to 20");
  require(std::isfinite(o.blur_deg) && o.blur_deg >= 0.f && o.blur_deg <= 90.f,
          "saliency: the final blur must be 0 to 90 degrees");
  require(positive(o.centre_sigma), "saliency: the centre prior's sigma must be > 0");
  require(positive(o.calibration_gamma) && o.calibration_gamma <= 10.f,
          "saliency: the calibration gamma must be in (0, 10]");
  require(positive(o.motion_surround), "saliency: the motion surround must be > 0");
  require(std::isfinite(o.object_pooling) && o.object_pooling >= 0.f && o.object_pooling <= 1.f,
          "saliency: object pooling must be 0 to 1");
}

float tonemap_display(float linear, float exposure) {
  return tonemap_fast(linear, exposure);
}

float motion_saliency(float v, const Options& o) {
  if (!(v >= o.stationary)) return 0.f;
  return exp_neg(v * v * falloff_k(o.motion_a, o.motion_m));
}

float depth_saliency(float d, const Options& o) {
  return exp_neg(d * d * falloff_k(o.depth_a, o.depth_d));
}

float habituation_saliency(float t, const Options& o) {
  return exp_neg(t * t * falloff_k(o.habituation_a, o.habituation_h));
}

// One compute call: its input, options and outputs, the pyramid's levels and centre-surround
// pairs, and which channels are computed (Stats::state).
struct Frame {
  const Input& in;
  const Options& o;
  Maps& out;
  Stats& st;
  int W = 0, H = 0;
  size_t N = 0;
  bool attention = false;
  bool itti = false;  // Itti's opponent planes (always in the attention model)
  int levels = 1, work = 0, n_pairs = 0;
  int pairs[6][2] = {};
  bool need_cs = false, need_edges = false, need_spectral = false;

  bool computed(Channel c) const { return st.state[size_t(c)] == ChannelState::kComputed; }
  void set_state(Channel c, ChannelState s) {
    if (computed(c)) st.state[size_t(c)] = s;
  }
};

// The attention model's working grid: level wl of the pyramid, ww x wh = wn cells; edges and
// the spectral residual read level el.
struct AttentionGrid {
  const Input& in;
  const Options& o;
  Stats* st;
  int W = 0;
  int wl = 0, ww = 1, wh = 1, el = 0;
  size_t wn = 1;
  const int (*pairs)[2] = nullptr;
  int n_pairs = 0;
};

struct Engine::Impl {
  // The stages of Engine::compute.
  void tonemap_pyramid(Frame& f);
  std::array<float, kChannelCount> centre_surround(Frame& f);  // the maps' raw maxima
  void model_space(Frame& f);
  void classic_composite(Frame& f, const std::array<float, kChannelCount>& raw_max);
  // The attention model's channels on its working grid (Engine::attention_composite).
  void attention_features(const AttentionGrid& g);  // colour and luminance contrasts
  void attention_edges(const AttentionGrid& g);
  void attention_spectral(const AttentionGrid& g);
  void attention_motion(const AttentionGrid& g);  // relative motion

  Planes level[kMaxLevels];  // level 0 is not kept: its rows are filtered as they are made
  Planes tmp;                // the downsampling's intermediate
  Planes up[kMaxLevels];     // level L upsampled in x: full width, level height
  Planes edges_level;        // Sobel of level 1's luminance (plane 0)
  Planes edges_up;
  Taps taps[kMaxLevels];
  std::vector<float> lum1;   // level 1's luminance (printed opponency keeps R, G, B)
  std::vector<float> cells;  // itti_factor's
  std::vector<float> model_sum;  // Combination::kModulate's model-space mean
  struct Scratch {
    std::vector<float> rows;     // per level and plane, one full-width row
    std::vector<float> display;  // one input row, tone-mapped, three planes
    std::vector<float> band;     // a band's input rows filtered in x, three planes
  };
  tbb::enumerable_thread_specific<Scratch> scratch;
  std::vector<float> habituation_of_object;
  // Attention model: per channel, its map at the working level; the pair maps; the composite
  // at the working level; relative motion; per-object sums for pooling.
  std::vector<float> att[kChannelCount];
  std::vector<float> pair_maps;
  std::vector<float> work_map, motion_x, motion_y;
  float depth_background = 0.f;  // S_D of the farthest visible depth
  std::vector<double> object_sum;
  std::vector<uint64_t> object_count;
  tbb::enumerable_thread_specific<attention::Scratch> att_scratch;
  std::vector<float> up_x;  // a working-level map upsampled in x
  std::vector<float> edge_map, motion_surround;
};

Engine::Engine() : impl_(std::make_unique<Impl>()) {}
Engine::~Engine() = default;

void Engine::compute(const Input& in, const Options& o, Maps* out_ptr, Stats* stats_ptr) {
  validate(o);
  const auto t_start = std::chrono::steady_clock::now();
  const int W = in.width, H = in.height;
  require(W > 0 && H > 0, "saliency: image size must be positive");
  const size_t N = size_t(W) * size_t(H);
  auto check_size = [&](size_t n, const char* what) {
    require(n == 0 || n == N, std::string("saliency: the ") + what + " buffer has " +
                                  std::to_string(n) + " pixels, the image " + std::to_string(N));
  };
  check_size(in.rgb.size(), "colour");
  check_size(in.depth.size(), "depth");
  check_size(in.motion.size(), "motion");
  check_size(in.object_id.size(), "object id");

  Maps& out = *out_ptr;
  Stats st;
  out.width = W;
  out.height = H;
  auto wants = [&](Channel c) { return o.weights[size_t(c)] > 0.f; };
  auto& state = st.state;
  for (int c = 0; c < kChannelCount; ++c)
    state[size_t(c)] = wants(Channel(c)) ? ChannelState::kComputed : ChannelState::kZeroWeight;
  auto set_state = [&](Channel c, ChannelState s) {
    if (state[size_t(c)] == ChannelState::kComputed) state[size_t(c)] = s;
  };
  const bool attention = o.model == Model::kAttention;
  if (!attention) {
    set_state(Channel::kSpectral, ChannelState::kNotInModel);
    set_state(Channel::kCentre, ChannelState::kNotInModel);
  }

  // Which image-space work exists.
  int levels = 1;
  while (levels < kMaxLevels && (W >> levels) >= 1 && (H >> levels) >= 1) ++levels;
  st.pyramid_levels = levels;
  int pairs[6][2], n_pairs = 0;
  for (const auto& p : kPairs)
    if (p[1] < levels) {
      pairs[n_pairs][0] = p[0];
      pairs[n_pairs][1] = p[1];
      ++n_pairs;
    }
  st.pairs_used = n_pairs;
  // The attention model's working level: 3 (1/8 of the size), or the coarsest there is.
  const int work = std::min(3, levels - 1);
  for (Channel c : {Channel::kRG, Channel::kBY, Channel::kLuminance, Channel::kEdges,
                    Channel::kSpectral}) {
    if (in.rgb.empty()) set_state(c, ChannelState::kNoInput);
    if (c != Channel::kEdges && c != Channel::kSpectral && n_pairs == 0)
      set_state(c, ChannelState::kImageTooSmall);
    if ((c == Channel::kEdges || c == Channel::kSpectral) && levels < 2)
      set_state(c, ChannelState::kImageTooSmall);
  }
  auto computed = [&](Channel c) { return state[size_t(c)] == ChannelState::kComputed; };
  const bool need_cs =
      computed(Channel::kRG) || computed(Channel::kBY) || computed(Channel::kLuminance);
  const bool need_edges = computed(Channel::kEdges);
  const bool need_spectral = computed(Channel::kSpectral);
  // The attention model always works on the opponent planes.
  const bool itti = attention || o.opponency == Opponency::kItti;
  // Full-resolution maps: every computed channel in the classic model; in the attention model
  // depth and habituation (they multiply the full-resolution composite), the rest only when
  // asked for.
  auto full_res = [&](Channel c) {
    return computed(c) && (!attention || o.channel_maps || c == Channel::kDepth ||
                           c == Channel::kHabituation);
  };

  for (int c = 0; c < kChannelCount; ++c) {
    ImageF& m = out.channel[size_t(c)];
    if (full_res(Channel(c))) {
      m.width = W;
      m.height = H;
      m.pixels.resize(N);
    } else {
      m.width = m.height = 0;
      m.pixels.clear();
    }
  }

  Frame f{in, o, out, st};
  f.W = W, f.H = H, f.N = N;
  f.attention = attention, f.itti = itti;
  f.levels = levels, f.work = work, f.n_pairs = n_pairs;
  std::memcpy(f.pairs, pairs, sizeof pairs);
  f.need_cs = need_cs, f.need_edges = need_edges, f.need_spectral = need_spectral;

  // The stages, each a member of Impl: the tone-mapped pyramid, centre-surround and edges at
  // full resolution (the classic model), the model-space channels, then a composite.
  impl_->tonemap_pyramid(f);
  const std::array<float, kChannelCount> raw_max = impl_->centre_surround(f);
  impl_->model_space(f);

  if (attention) {
    const auto t0 = std::chrono::steady_clock::now();
    attention_composite(in, o, work, pairs, n_pairs, &st, &out);
    st.composite_s = seconds_since(t0);
    st.total_s = seconds_since(t_start);
    if (stats_ptr) *stats_ptr = st;
    return;
  }

  impl_->classic_composite(f, raw_max);
  st.total_s = seconds_since(t_start);
  if (stats_ptr) *stats_ptr = st;
}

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
