#include "saliency/attention.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace sel::saliency::attention {

namespace {

// Mirror index (abc|cba) of i into [0, n).
inline int mirror(int i, int n) {
  if (n == 1) return 0;
  const int period = 2 * n;
  i %= period;
  if (i < 0) i += period;
  return i < n ? i : period - 1 - i;
}

std::vector<float> gaussian_kernel(float sigma, int* radius) {
  const int r = std::max(1, int(std::ceil(3.f * sigma)));
  std::vector<float> k(size_t(2 * r + 1));
  double sum = 0;
  for (int i = -r; i <= r; ++i) {
    const double v = std::exp(-0.5 * double(i) * double(i) / (double(sigma) * double(sigma)));
    k[size_t(i + r)] = float(v);
    sum += v;
  }
  for (float& v : k) v = float(double(v) / sum);
  *radius = r;
  return k;
}

}  // namespace

void gaussian_blur(const float* in, int w, int h, float sigma, float* out, Scratch* s) {
  const size_t n = size_t(w) * size_t(h);
  if (!(sigma > 0.f)) {
    if (out != in) std::copy(in, in + n, out);
    return;
  }
  int r = 0;
  const std::vector<float> k = gaussian_kernel(sigma, &r);
  s->a.resize(n);
  float* tmp = s->a.data();
  // Rows: each row padded by mirroring, then a tap loop over contiguous values (vectorises).
  s->pad.resize(size_t(std::max(w, h) + 2 * r));
  float* pad = s->pad.data();
  // The mirrored border's source columns once per call (a modulo per padded value cost more
  // than the taps on the working grid); the interior is a plain copy.
  s->border.resize(size_t(2 * r));
  int* border = s->border.data();
  for (int i = 0; i < r; ++i) {
    border[i] = mirror(i - r, w);
    border[r + i] = mirror(w + i, w);
  }
  for (int y = 0; y < h; ++y) {
    const float* src = in + size_t(y) * size_t(w);
    for (int i = 0; i < r; ++i) {
      pad[i] = src[border[i]];
      pad[w + r + i] = src[border[r + i]];
    }
    std::copy(src, src + w, pad + r);
    float* dst = tmp + size_t(y) * size_t(w);
    for (int x = 0; x < w; ++x) dst[x] = 0.f;
    for (int t = 0; t <= 2 * r; ++t) {
      const float kt = k[size_t(t)];
      const float* p = pad + t;
      for (int x = 0; x < w; ++x) dst[x] += kt * p[x];
    }
  }
  // Columns: whole rows at a time.
  for (int y = 0; y < h; ++y) {
    float* dst = out + size_t(y) * size_t(w);
    for (int x = 0; x < w; ++x) dst[x] = 0.f;
    for (int t = -r; t <= r; ++t) {
      const float kt = k[size_t(t + r)];
      const float* src = tmp + size_t(mirror(y + t, h)) * size_t(w);
      for (int x = 0; x < w; ++x) dst[x] += kt * src[x];
    }
  }
}

void resample_area(const float* in, int w, int h, float* out, int ow, int oh, Scratch* s) {
  // Per axis: output i covers input [i * w / ow, (i + 1) * w / ow).
  auto weights = [](int n, int on, std::vector<int>* first, std::vector<float>* wt,
                    std::vector<int>* count) {
    const double scale = double(n) / double(on);
    first->assign(size_t(on), 0);
    count->assign(size_t(on), 0);
    wt->clear();
    for (int i = 0; i < on; ++i) {
      const double a = i * scale, b = (i + 1) * scale;
      const int j0 = int(std::floor(a)), j1 = std::min(n - 1, int(std::ceil(b)) - 1);
      (*first)[size_t(i)] = j0;
      for (int j = j0; j <= j1; ++j) {
        const double ov = std::min(b, double(j + 1)) - std::max(a, double(j));
        wt->push_back(float(ov / scale));
      }
      (*count)[size_t(i)] = j1 - j0 + 1;
    }
  };
  std::vector<int> fx, cx, fy, cy;
  std::vector<float> wx, wy;
  weights(w, ow, &fx, &wx, &cx);
  weights(h, oh, &fy, &wy, &cy);
  s->b.assign(size_t(ow) * size_t(h), 0.f);
  float* tmp = s->b.data();
  for (int y = 0; y < h; ++y) {
    const float* src = in + size_t(y) * size_t(w);
    size_t k = 0;
    for (int i = 0; i < ow; ++i) {
      float acc = 0.f;
      for (int j = 0; j < cx[size_t(i)]; ++j) acc += wx[k++] * src[fx[size_t(i)] + j];
      tmp[size_t(y) * size_t(ow) + size_t(i)] = acc;
    }
  }
  size_t k = 0;
  for (int i = 0; i < oh; ++i) {
    float* dst = out + size_t(i) * size_t(ow);
    std::fill(dst, dst + ow, 0.f);
    for (int j = 0; j < cy[size_t(i)]; ++j) {
      const float wj = wy[k++];
      const float* src = tmp + size_t(fy[size_t(i)] + j) * size_t(ow);
      for (int x = 0; x < ow; ++x) dst[x] += wj * src[x];
    }
  }
}

void Taps::make_scaled(int n, int m, float scale) {
  i0.resize(size_t(n));
  i1.resize(size_t(n));
  t.resize(size_t(n));
  for (int x = 0; x < n; ++x) {
    float u = (float(x) + 0.5f) * scale - 0.5f;
    u = std::clamp(u, 0.f, float(m - 1));
    const int a = std::min(int(u), m - 1);
    i0[size_t(x)] = a;
    i1[size_t(x)] = std::min(a + 1, m - 1);
    t[size_t(x)] = u - float(a);
  }
}

void resample_bilinear(const float* in, int w, int h, float* out, int ow, int oh, Taps* taps,
                       int y0_out, int y1_out) {
  const float sx = float(w) / float(ow), sy = float(h) / float(oh);
  if (y1_out < 0) y1_out = oh;
  // The x taps once per call, not per pixel (the clamps and conversions kept the loop scalar).
  taps->make_scaled(ow, w, sx);
  const int* __restrict ix0 = taps->i0.data();
  const int* __restrict ix1 = taps->i1.data();
  const float* __restrict tx = taps->t.data();
  for (int y = y0_out; y < y1_out; ++y) {
    const float v = std::clamp((float(y) + 0.5f) * sy - 0.5f, 0.f, float(h - 1));
    const int y0 = std::min(int(v), h - 1), y1 = std::min(y0 + 1, h - 1);
    const float ty = v - float(y0);
    const float* __restrict r0 = in + size_t(y0) * size_t(w);
    const float* __restrict r1 = in + size_t(y1) * size_t(w);
    float* __restrict dst = out + size_t(y) * size_t(ow);
    for (int x = 0; x < ow; ++x) {
      const float a = r0[ix0[x]] + (r0[ix1[x]] - r0[ix0[x]]) * tx[x];
      const float b = r1[ix0[x]] + (r1[ix1[x]] - r1[ix0[x]]) * tx[x];
      dst[x] = a + (b - a) * ty;
    }
  }
}

void surround(const float* map, int w, int h, float sigma_fraction, float* out, Scratch* s) {
  const int qw = std::max(1, w / 4), qh = std::max(1, h / 4);
  s->small.resize(size_t(qw) * size_t(qh));
  resample_area(map, w, h, s->small.data(), qw, qh, s);
  gaussian_blur(s->small.data(), qw, qh, sigma_fraction * float(qw), s->small.data(), s);
  resample_bilinear(s->small.data(), qw, qh, out, w, h, &s->taps);
}

float compete(float* map, int w, int h, int iterations, float floor, Scratch* s) {
  const size_t n = size_t(w) * size_t(h);
  float top = 0.f;
  for (size_t i = 0; i < n; ++i) top = std::max(top, map[i]);
  const float scale = 1.f / std::max(top, floor);
  for (size_t i = 0; i < n; ++i) map[i] *= scale;
  constexpr float kEx2 = 0.25f, kInh2 = 2.25f, kInhibition = 0.02f;
  const float sigma_ex = 0.02f * float(w);
  s->c.resize(n);
  s->small2.resize(n);
  for (int it = 0; it < iterations; ++it) {
    gaussian_blur(map, w, h, sigma_ex, s->c.data(), s);
    surround(map, w, h, 0.25f, s->small2.data(), s);
    const float* ex = s->c.data();
    const float* inh = s->small2.data();
    for (size_t i = 0; i < n; ++i)
      map[i] = std::max(map[i] + kEx2 * ex[i] - kInh2 * inh[i] - kInhibition, 0.f);
  }
  return top;
}

namespace {

// In-place radix-2 FFT of n = 2^k complex values with stride; inverse without the 1/n.
void fft(std::complex<float>* v, int n, int stride, bool inverse) {
  for (int i = 1, j = 0; i < n; ++i) {
    int bit = n >> 1;
    for (; j & bit; bit >>= 1) j ^= bit;
    j ^= bit;
    if (i < j) std::swap(v[size_t(i) * size_t(stride)], v[size_t(j) * size_t(stride)]);
  }
  for (int len = 2; len <= n; len <<= 1) {
    const double angle = 2.0 * std::numbers::pi / double(len) * (inverse ? 1.0 : -1.0);
    const std::complex<float> step(float(std::cos(angle)), float(std::sin(angle)));
    for (int i = 0; i < n; i += len) {
      std::complex<float> t(1.f, 0.f);
      for (int j = 0; j < len / 2; ++j) {
        std::complex<float>& a = v[size_t(i + j) * size_t(stride)];
        std::complex<float>& b = v[size_t(i + j + len / 2) * size_t(stride)];
        const std::complex<float> u = a, x = b * t;
        a = u + x;
        b = u - x;
        t *= step;
      }
    }
  }
}

void fft2(std::complex<float>* v, int n, bool inverse) {
  for (int y = 0; y < n; ++y) fft(v + size_t(y) * size_t(n), n, 1, inverse);
  for (int x = 0; x < n; ++x) fft(v + x, n, n, inverse);
}

}  // namespace

void spectral_residual(const float* lum, int w, int h, float* out, int ow, int oh, Scratch* s) {
  constexpr int kN = 64;
  std::vector<float> thumb(size_t(kN) * kN);
  resample_area(lum, w, h, thumb.data(), kN, kN, s);
  double mean = 0, var = 0;
  for (float v : thumb) mean += v;
  mean /= double(thumb.size());
  for (float v : thumb) var += (v - mean) * (v - mean);
  if (!(var / double(thumb.size()) > 1e-10)) {  // flat: no structure to single out
    std::fill(out, out + size_t(ow) * size_t(oh), 0.f);
    return;
  }
  s->spectrum.resize(size_t(kN) * kN);
  std::complex<float>* f = s->spectrum.data();
  for (size_t i = 0; i < thumb.size(); ++i) f[i] = {thumb[i], 0.f};
  fft2(f, kN, false);
  std::vector<float> logamp(size_t(kN) * kN), residual(size_t(kN) * kN);
  for (size_t i = 0; i < logamp.size(); ++i) logamp[i] = std::log(std::abs(f[i]) + 1e-9f);
  // Minus the 3x3 mean, indices clamped (replicated border).
  for (int y = 0; y < kN; ++y)
    for (int x = 0; x < kN; ++x) {
      float acc = 0.f;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = std::clamp(x + dx, 0, kN - 1), yy = std::clamp(y + dy, 0, kN - 1);
          acc += logamp[size_t(yy) * kN + size_t(xx)];
        }
      residual[size_t(y) * kN + size_t(x)] = logamp[size_t(y) * kN + size_t(x)] - acc / 9.f;
    }
  for (size_t i = 0; i < logamp.size(); ++i) {
    const float a = std::abs(f[i]);
    const std::complex<float> phase = a > 0.f ? f[i] / a : std::complex<float>(1.f, 0.f);
    f[i] = std::exp(residual[i]) * phase;
  }
  fft2(f, kN, true);
  for (size_t i = 0; i < thumb.size(); ++i) thumb[i] = std::norm(f[i]);
  resample_bilinear(thumb.data(), kN, kN, out, ow, oh, &s->taps);
  const size_t n = size_t(ow) * size_t(oh);
  float top = 0.f;
  for (size_t i = 0; i < n; ++i) top = std::max(top, out[i]);
  const float inv = top > 0.f ? 1.f / top : 0.f;
  for (size_t i = 0; i < n; ++i) out[i] *= inv;
}

}  // namespace sel::saliency::attention
