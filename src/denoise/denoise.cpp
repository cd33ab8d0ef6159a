#include "denoise/denoise.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "core/timing.h"

namespace sel::denoise {

namespace {

// Below this a channel's albedo is not divided out any further: a black texel would turn its
// pixel's noise into an infinite lighting value.
constexpr float kMinAlbedo = 0.02f;
// The B3-spline's taps (1, 4, 6, 4, 1) / 16, whose 2D product is the a-trous kernel.
constexpr float kKernel[5] = {1.f / 16.f, 1.f / 4.f, 3.f / 8.f, 1.f / 4.f, 1.f / 16.f};

// exp(-x) for x >= 0 to about 1e-6 relative, on plain floats so that the tap loops vectorise
// (std::exp does not without -ffast-math): 2^t = 2^floor(t) 2^frac(t), the fraction by its
// Taylor polynomial.
inline float exp_neg(float x) {
  x = x < 87.f ? x : 87.f;
  const float t = -x * 1.44269504f;
  const float fi = std::floor(t);
  const float f = t - fi;
  const float p =
      1.f + f * (0.69314718f +
                 f * (0.24022651f + f * (0.05550411f + f * (0.00961813f + f * 0.00133336f))));
  const int32_t e = (int32_t(fi) + 127) << 23;
  return p * std::bit_cast<float>(e);
}

// The mean of v[0..n) without its largest value: robust to one firefly in a neighbourhood,
// yet not blind, as a median is, to the rare bright samples that make up the mean of
// path-traced noise (where most pixels' samples are all black, the median variance is 0).
float mean_but_largest(const float* v, int n) {
  int largest = 0;
  for (int k = 1; k < n; ++k)
    if (v[k] > v[largest]) largest = k;
  float s = 0.f;  // summed without it: subtracting a firefly from the sum would cancel the rest
  for (int k = 0; k < n; ++k)
    if (k != largest) s += v[k];
  return s / float(n - 1);
}

// One tap of the a-trous kernel for a row's pixels [xa, xb): pixel p = row + x against
// q = qrow + x, added into the row's accumulators. Plain pointers, restrict-qualified, and the
// normals' exponent a template parameter, so that the loop vectorises.
struct TapRow {
  const float* l;
  const float* use;
  const float* inv_dl;
  const float* z;
  const float* inv_dz;
  const float *nx, *ny, *nz, *hit;
  const float *r, *g, *b, *var;
  float *aw, *ar, *ag, *ab, *av;
};

template <int kSquarings>
void tap_row_n(const TapRow& t, size_t row, ptrdiff_t qrow, int xa, int xb, float h,
               float inv_dist) {
  // Each plane at p's row and at q's: the loop indexes by x alone.
  const float* __restrict lp = t.l + row;
  const float* __restrict lq = t.l + qrow;
  const float* __restrict use = t.use + qrow;
  const float* __restrict inv_dl = t.inv_dl + row;
  const float* __restrict zp = t.z + row;
  const float* __restrict zq = t.z + qrow;
  const float* __restrict inv_dz = t.inv_dz + row;
  const float* __restrict nxp = t.nx + row;
  const float* __restrict nyp = t.ny + row;
  const float* __restrict nzp = t.nz + row;
  const float* __restrict hp = t.hit + row;
  const float* __restrict nxq = t.nx + qrow;
  const float* __restrict nyq = t.ny + qrow;
  const float* __restrict nzq = t.nz + qrow;
  const float* __restrict hq = t.hit + qrow;
  const float* __restrict r = t.r + qrow;
  const float* __restrict g = t.g + qrow;
  const float* __restrict b = t.b + qrow;
  const float* __restrict var = t.var + qrow;
  float* __restrict aw = t.aw;
  float* __restrict ar = t.ar;
  float* __restrict ag = t.ag;
  float* __restrict ab = t.ab;
  float* __restrict av = t.av;
  // GCC does not take local restrict pointers as a promise; the planes never overlap the
  // accumulators.
#pragma GCC ivdep
  for (int x = xa; x < xb; ++x) {
    const float dl = std::abs(lp[x] - lq[x]) * inv_dl[x];
    const float dz = std::abs(zp[x] - zq[x]) * inv_dz[x] * inv_dist;
    float c = nxp[x] * nxq[x] + nyp[x] * nyq[x] + nzp[x] * nzq[x];
    c = c > 0.f ? c : 0.f;
    for (int k = 0; k < kSquarings; ++k) c *= c;
    // Background pixels (no normal) are alike only to each other.
    c = hp[x] * hq[x] * c + (1.f - hp[x]) * (1.f - hq[x]);
    const float w = h * exp_neg(dl + dz) * c * use[x];
    aw[x] += w;
    ar[x] += w * r[x];
    ag[x] += w * g[x];
    ab[x] += w * b[x];
    av[x] += w * w * var[x];
  }
}

// tap_row_n for 0 to 8 squarings (the normals' exponent 1 to 256), chosen at run time.
template <size_t... K>
constexpr auto tap_rows(std::index_sequence<K...>) {
  return std::array{&tap_row_n<int(K)>...};
}
constexpr auto kTapRows = tap_rows(std::make_index_sequence<9>{});

void tap_row(const TapRow& t, int squarings, size_t row, ptrdiff_t qrow, int xa, int xb, float h,
             float inv_dist) {
  kTapRows[size_t(std::clamp(squarings, 0, 8))](t, row, qrow, xa, xb, h, inv_dist);
}

float median(float* v, int n) {
  std::sort(v, v + n);
  return n % 2 ? v[n / 2] : 0.5f * (v[n / 2 - 1] + v[n / 2]);
}

bool finite3(const vec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

template <class T>
void check_size(const Image2D<T>* img, int w, int h, const char* name) {
  if (!img) throw std::invalid_argument(std::string("denoise: no ") + name + " buffer");
  if (img->width != w || img->height != h)
    throw std::invalid_argument(std::string("denoise: the ") + name +
                                " buffer differs in size from the colour");
}

// Structure-of-arrays planes: the tap loops read a handful of floats per pixel.
struct Planes {
  std::vector<float> r, g, b, var;
  void resize(size_t n) {
    r.assign(n, 0.f);
    g.assign(n, 0.f);
    b.assign(n, 0.f);
    var.assign(n, 0.f);
  }
};

// The filter's working state over one image: the guides and the lighting as planes, and its
// stages, which Filter::run calls in order (docs/denoise.md, "How it works").
class Filter {
 public:
  Filter(const Input& in, const Options& o, int W, int H)
      : in(in), o(o), W(W), H(H), N(size_t(W) * size_t(H)),
        arena(o.threads > 0 ? o.threads : tbb::task_arena::automatic) {
    for (std::vector<float>* v : {&valid, &ar, &ag, &ab, &nx, &ny, &nz, &hit, &z, &lum, &own,
                                  &slum, &inv_dz, &guide, &usable, &inv_dl})
      v->resize(N);
    emit.resize(N);
    cur.resize(N);
    next.resize(N);
  }

  // The filtered image; `remaining` (when o.report_remaining) gets each pixel's variance after
  // the passes over its variance before them.
  ImageRGB run(ImageF* remaining) {
    prepare();
    estimate_noise();
    first_pass_guides();
    const std::vector<float> var_in = o.report_remaining ? cur.var : std::vector<float>{};
    normal_squarings = 0;
    for (float e = 1.f; e < o.sigma_normal; e *= 2.f) ++normal_squarings;
    for (int pass = 0; pass < o.passes; ++pass) atrous_pass(pass);
    ImageRGB out(W, H);
    remodulate(&out);
    if (remaining && o.report_remaining) {
      *remaining = ImageF(W, H, 1.f);
      for (size_t i = 0; i < N; ++i)
        if (valid[i] && var_in[i] > 0.f)
          remaining->pixels[i] = std::clamp(cur.var[i] / var_in[i], 0.f, 1.f);
    }
    return out;
  }

  std::atomic<uint64_t> nonfinite{0}, outliers{0};

 private:
  // body(y) for every row, in parallel in the filter's arena.
  template <class Body>
  void rows(Body&& body) {
    arena.execute([&] {
      tbb::parallel_for(tbb::blocked_range<int>(0, H), [&](const tbb::blocked_range<int>& r) {
        for (int y = r.begin(); y != r.end(); ++y) body(y);
      });
    });
  }

  void prepare() {
  // 1. Per pixel: whether it counts, the demodulating albedo, the lighting, the guides, and its
  // own sample variance of the lighting's luminance (-1 where it has fewer than two samples).
  rows([&](int y) {
    uint64_t bad = 0;
    for (int x = 0; x < W; ++x) {
      const size_t i = size_t(y) * W + x;
      vec3 e = in.emitted ? in.emitted->pixels[i] : vec3(0.f);
      if (!finite3(e)) e = vec3(0.f);
      emit[i] = e;
      const vec3 c = in.colour->pixels[i] - e;
      const int n = in.counts->pixels[i];
      const bool ok = n > 0 && finite3(c);
      if (n > 0 && !finite3(c)) ++bad;
      vec3 a = in.albedo->pixels[i];
      if (!finite3(a)) a = vec3(1.f);
      a = glm::max(a, vec3(kMinAlbedo));
      vec3 nn = in.normal->pixels[i];
      const float len = finite3(nn) ? glm::length(nn) : 0.f;
      const float d = in.depth->pixels[i];
      const bool h = len > 1e-3f && std::isfinite(d) && d > 0.f;
      nn = h ? nn / len : vec3(0.f);
      valid[i] = ok ? 1.f : 0.f;
      ar[i] = a.r, ag[i] = a.g, ab[i] = a.b;
      nx[i] = nn.x, ny[i] = nn.y, nz[i] = nn.z;
      hit[i] = h ? 1.f : 0.f;
      z[i] = h ? d : 0.f;
      const vec3 l = ok ? c / a : vec3(0.f);
      cur.r[i] = l.r, cur.g[i] = l.g, cur.b[i] = l.b;
      lum[i] = luminance(l);
      float s2 = -1.f;
      const float m2 = in.luma_m2->pixels[i];
      if (ok && n >= 2 && std::isfinite(m2)) {
        const float lc = luminance(c), la = luminance(a);
        s2 = std::max(0.f, m2 - lc * lc) * float(n) / float(n - 1) / (la * la);
      }
      own[i] = s2;
      const float s = in.importance ? std::clamp(in.importance->pixels[i], 0.f, 1.f) : 0.f;
      slum[i] = o.sigma_luminance * (1.f - o.saliency_strength * s);
    }
    nonfinite += bad;
  });
  }

  void estimate_noise() {
  // 2. Each pixel's noise: the median of its 3x3 neighbourhood's own variances (robust to a
  // firefly among them), or with too few of those, the neighbourhood's spread by the median
  // absolute deviation; an outlier keeps its own. And the depth's local gradient, the scale of
  // the depth test (the smaller one-sided difference, so that an edge does not widen it).
  rows([&](int y) {
    uint64_t found = 0;
    float v[9], l[9];
    for (int x = 0; x < W; ++x) {
      const size_t i = size_t(y) * W + x;
      int nv = 0, nl = 0;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = x + dx, yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= W || yy >= H) continue;
          const size_t j = size_t(yy) * W + xx;
          if (!valid[j]) continue;
          if (own[j] >= 0.f) v[nv++] = own[j];
          l[nl++] = lum[j];
        }
      const int n = in.counts->pixels[i];
      float var = 0.f;
      bool outlier = false;
      if (valid[i]) {
        if (nv >= 3) {
          const float loc = mean_but_largest(v, nv);
          var = loc / float(n);
          if (own[i] > o.outlier_ratio * loc && own[i] > 0.f) outlier = true;
        } else if (nl >= 3) {
          // One sample per pixel: the spread of the pixels themselves, the largest left out.
          std::sort(l, l + nl);
          const float m = mean_but_largest(l, nl);
          float ss = 0.f;
          for (int k = 0; k + 1 < nl; ++k) ss += (l[k] - m) * (l[k] - m);
          var = ss / float(nl - 2);
          const float dev = (lum[i] - m) * (lum[i] - m);
          if (dev > o.outlier_ratio * var && dev > 0.f) outlier = true;
        }
      }
      cur.var[i] = var;
      found += outlier;
      usable[i] = valid[i] && !outlier ? 1.f : 0.f;
      float gx = INFINITY, gy = INFINITY;
      if (hit[i]) {
        if (x > 0 && hit[i - 1]) gx = std::min(gx, std::abs(z[i] - z[i - 1]));
        if (x + 1 < W && hit[i + 1]) gx = std::min(gx, std::abs(z[i + 1] - z[i]));
        if (y > 0 && hit[i - W]) gy = std::min(gy, std::abs(z[i] - z[i - W]));
        if (y + 1 < H && hit[i + W]) gy = std::min(gy, std::abs(z[i + W] - z[i]));
      }
      gx = std::isfinite(gx) ? gx : 0.f;
      gy = std::isfinite(gy) ? gy : 0.f;
      const float g = std::sqrt(gx * gx + gy * gy);
      inv_dz[i] = 1.f / (o.sigma_depth * g + 1e-3f * z[i] + 1e-12f);
    }
    outliers += found;
  });
  }

  void first_pass_guides() {
  // The first pass's lighting test compares 3x3 medians of the usable pixels' lighting, not the
  // pixels' own values: weights that depend on the very value they average favour the values
  // near the centre's, and with the skewed noise of path tracing (rare bright samples) that
  // lowers the mean (1.5 % on a furnace at 4 spp). The later passes compare the filtered
  // values, whose noise is mostly gone.
  rows([&](int y) {
    float l[9];
    for (int x = 0; x < W; ++x) {
      const size_t i = size_t(y) * W + x;
      int nl = 0;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = x + dx, yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= W || yy >= H) continue;
          const size_t j = size_t(yy) * W + xx;
          // Only pixels alike in their guides: a median across an edge would blur it.
          if (!usable[j] || hit[j] != hit[i]) continue;
          if (hit[i] && nx[i] * nx[j] + ny[i] * ny[j] + nz[i] * nz[j] < 0.9f) continue;
          l[nl++] = lum[j];
        }
      guide[i] = nl ? median(l, nl) : lum[i];
    }
  });
  }

  // 3. One a-trous pass, of step 2^pass.
  void atrous_pass(int pass) {
    const int step = 1 << pass;
    // The lighting test's scale: the pixel's own noise deviation. (SVGF's 3x3 blur of the
    // variance would let a firefly's variance open its neighbours to it: docs/denoise.md.)
    rows([&](int y) {
      for (int x = 0; x < W; ++x) {
        const size_t i = size_t(y) * W + x;
        lum[i] = 0.2126f * cur.r[i] + 0.7152f * cur.g[i] + 0.0722f * cur.b[i];
        inv_dl[i] = 1.f / (slum[i] * std::sqrt(cur.var[i]) + 1e-4f * std::abs(lum[i]) + 1e-12f);
      }
    });
    rows([&](int y) {
      std::vector<float> acc(size_t(W) * 5, 0.f);
      float* aw = acc.data();
      float* a_r = aw + W;
      float* a_g = a_r + W;
      float* a_b = a_g + W;
      float* a_v = a_b + W;
      const size_t row = size_t(y) * W;
      for (int dy = -2; dy <= 2; ++dy) {
        const int yq = y + dy * step;
        if (yq < 0 || yq >= H) continue;
        const size_t qrow = size_t(yq) * W;
        for (int dx = -2; dx <= 2; ++dx) {
          const int off = dx * step;
          const float h = kKernel[dx + 2] * kKernel[dy + 2];
          const float inv_dist = 1.f / (float(step) * std::sqrt(float(dx * dx + dy * dy)) + 1e-6f);
          const int xa = std::max(0, -off), xb = std::min(W, W - off);
          // The first pass: the medians, and outliers left out (their own value too: an
          // outlier becomes the mean of its neighbourhood).
          const float* l = pass == 0 ? guide.data() : lum.data();
          const float* use = pass == 0 ? usable.data() : valid.data();
          TapRow t;
          t.l = l;
          t.use = use;
          t.inv_dl = inv_dl.data();
          t.z = z.data();
          t.inv_dz = inv_dz.data();
          t.nx = nx.data(), t.ny = ny.data(), t.nz = nz.data(), t.hit = hit.data();
          t.r = cur.r.data(), t.g = cur.g.data(), t.b = cur.b.data(), t.var = cur.var.data();
          t.aw = aw, t.ar = a_r, t.ag = a_g, t.ab = a_b, t.av = a_v;
          tap_row(t, normal_squarings, row, ptrdiff_t(qrow) + off, xa, xb, h, inv_dist);
        }
      }
      for (int x = 0; x < W; ++x) {
        const size_t p = row + x;
        if (valid[p] && aw[x] > 0.f) {
          const float inv = 1.f / aw[x];
          next.r[p] = a_r[x] * inv;
          next.g[p] = a_g[x] * inv;
          next.b[p] = a_b[x] * inv;
          next.var[p] = a_v[x] * inv * inv;
        } else {
          next.r[p] = cur.r[p];
          next.g[p] = cur.g[p];
          next.b[p] = cur.b[p];
          next.var[p] = cur.var[p];
        }
      }
    });
    std::swap(cur, next);
  }

  void remodulate(ImageRGB* out_ptr) {
    ImageRGB& out = *out_ptr;
  // 4. The albedo multiplied back; a pixel that did not count keeps its input where that is
  // finite.
  rows([&](int y) {
    for (int x = 0; x < W; ++x) {
      const size_t i = size_t(y) * W + x;
      const vec3 f(cur.r[i], cur.g[i], cur.b[i]);
      vec3 c =
          valid[i] ? vec3(f.r * ar[i], f.g * ag[i], f.b * ab[i]) + emit[i] : in.colour->pixels[i];
      if (!finite3(c)) c = finite3(in.colour->pixels[i]) ? in.colour->pixels[i] : vec3(0.f);
      out.pixels[i] = c;
    }
  });
  }

  const Input& in;
  const Options& o;
  const int W, H;
  const size_t N;
  tbb::task_arena arena;
  std::vector<float> valid, ar, ag, ab, nx, ny, nz, hit, z, lum, own, slum, inv_dz;
  std::vector<vec3> emit;
  Planes cur, next;
  std::vector<float> guide, usable;  // the first pass's lighting test: medians, and no outliers
  std::vector<float> inv_dl;
  int normal_squarings = 0;
};

}  // namespace

const char* method_name() { return "a-trous, albedo-demodulated, variance-guided"; }

ImageRGB denoise(const Input& in, const Options& o, Stats* stats) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!in.colour) throw std::invalid_argument("denoise: no colour buffer");
  const int W = in.colour->width, H = in.colour->height;
  check_size(in.albedo, W, H, "albedo");
  check_size(in.normal, W, H, "normal");
  check_size(in.depth, W, H, "depth");
  check_size(in.luma_m2, W, H, "luma_m2");
  check_size(in.counts, W, H, "counts");
  if (in.importance) check_size(in.importance, W, H, "importance");
  if (in.emitted) check_size(in.emitted, W, H, "emitted");
  if (o.passes < 1 || o.passes > 8)
    throw std::invalid_argument("denoise: passes must be 1 to 8, got " + std::to_string(o.passes));
  if (!(o.sigma_luminance > 0.f) || !(o.sigma_normal >= 0.f) || !(o.sigma_depth > 0.f) ||
      !(o.saliency_strength >= 0.f && o.saliency_strength < 1.f) || !(o.outlier_ratio > 1.f) ||
      !std::isfinite(o.sigma_luminance) || !std::isfinite(o.sigma_normal) ||
      !std::isfinite(o.sigma_depth) || !std::isfinite(o.saliency_strength) ||
      !std::isfinite(o.outlier_ratio))
    throw std::invalid_argument("denoise: an option is out of range");

  const size_t N = size_t(W) * size_t(H);
  ImageRGB out(W, H);
  if (N == 0) return out;

  Filter filter(in, o, W, H);
  ImageF remaining;
  out = filter.run(stats ? &remaining : nullptr);
  if (stats && o.report_remaining) stats->remaining = std::move(remaining);
  if (stats) {
    stats->seconds = seconds_since(t0);
    stats->outliers = filter.outliers.load();
    stats->nonfinite_in = filter.nonfinite.load();
    // 13 planes of guides and scratch, the guide and usable planes, the emitted light, two of four
    // for the passes, one for inv_dl, and the output.
    stats->bytes = N * sizeof(float) * (13 + 2 + 8 + 1) + 2 * N * sizeof(vec3);
  }
  return out;
}

}  // namespace sel::denoise
