#include "eval/image_metrics.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/colour.h"

namespace sel {

namespace {

float clamp01(float v) { return v > 0.f ? (v < 1.f ? v : 1.f) : 0.f; }  // NaN -> 0

// Wang et al. 2004's settings: 11x11 circular-symmetric Gaussian window with sigma 1.5, normalised
// to unit sum (Sec. III-C); K1 = 0.01, K2 = 0.03.
constexpr int kWindow = 11;
constexpr double kSigma = 1.5;
constexpr double kC1 = (0.01 * 1.0) * (0.01 * 1.0);  // (K1 L)^2, L = 1
constexpr double kC2 = (0.03 * 1.0) * (0.03 * 1.0);  // (K2 L)^2

// The normalised 2D window is the outer product of this normalised 1D one (the exponential and
// its sum both factor), which is what lets every statistic be filtered in two 11-tap passes.
std::array<double, kWindow> gaussian_weights() {
  std::array<double, kWindow> w{};
  double sum = 0.0;
  for (int i = 0; i < kWindow; ++i) {
    const double d = i - kWindow / 2;
    w[i] = std::exp(-d * d / (2.0 * kSigma * kSigma));
    sum += w[i];
  }
  for (double& v : w) v /= sum;
  return w;
}

template <class T>
std::string size_text(const Image2D<T>& image) {
  return std::to_string(image.width) + "x" + std::to_string(image.height);
}

// The five local statistics of Eq. 14-16 (means of a, b, a^2, b^2, ab), one array each so that
// the filter loops run over contiguous doubles and vectorise.
struct Moments {
  std::vector<double> a, b, aa, bb, ab;
  explicit Moments(size_t n) : a(n), b(n), aa(n), bb(n), ab(n) {}
};

// out[x] = sum_k w[k] in[x + k] for the n outputs whose taps all lie inside `in`.
void filter_valid(const double* in, size_t n, const std::array<double, kWindow>& w, double* out) {
  std::fill(out, out + n, 0.0);
  for (int k = 0; k < kWindow; ++k)
    for (size_t x = 0; x < n; ++x) out[x] += w[k] * in[x + k];
}

}  // namespace

ImageF display_luminance(const ImageRGB& linear) {
  ImageF luma(linear.width, linear.height);
  for (size_t i = 0; i < linear.size(); ++i) {
    const vec3& c = linear.pixels[i];
    luma.pixels[i] = luminance(
        vec3(srgb_encode(clamp01(c.r)), srgb_encode(clamp01(c.g)), srgb_encode(clamp01(c.b))));
  }
  return luma;
}

double ssim(const ImageF& a, const ImageF& b) {
  if (a.width != b.width || a.height != b.height)
    throw std::invalid_argument("ssim: images differ in size (" + size_text(a) + " and " +
                                size_text(b) + ")");
  if (a.width < kWindow || a.height < kWindow)
    throw std::invalid_argument("ssim: images must be at least 11x11 pixels for its window (got " +
                                size_text(a) + ")");

  const size_t width = static_cast<size_t>(a.width);
  const size_t height = static_cast<size_t>(a.height);
  const size_t out_width = width - (kWindow - 1);
  const size_t out_height = height - (kWindow - 1);
  const std::array<double, kWindow> w = gaussian_weights();

  // Rows are filtered horizontally as they are read into a ring of the last kWindow rows, and each
  // output row is filtered vertically from that ring, so memory stays at a few rows whatever the
  // image size. Products of two floats are exact in double, and sigma^2 = E[x^2] - mu^2 (as in
  // ssim_index.m) loses nothing that matters at double precision for values in [0,1].
  Moments row(width);
  Moments ring(kWindow * out_width);
  Moments local(out_width);
  double sum = 0.0;
  for (size_t y = 0; y < height; ++y) {
    for (size_t x = 0; x < width; ++x) {
      const double va = a.pixels[y * width + x];
      const double vb = b.pixels[y * width + x];
      row.a[x] = va;
      row.b[x] = vb;
      row.aa[x] = va * va;
      row.bb[x] = vb * vb;
      row.ab[x] = va * vb;
    }
    const size_t slot = (y % kWindow) * out_width;
    filter_valid(row.a.data(), out_width, w, ring.a.data() + slot);
    filter_valid(row.b.data(), out_width, w, ring.b.data() + slot);
    filter_valid(row.aa.data(), out_width, w, ring.aa.data() + slot);
    filter_valid(row.bb.data(), out_width, w, ring.bb.data() + slot);
    filter_valid(row.ab.data(), out_width, w, ring.ab.data() + slot);
    if (y + 1 < static_cast<size_t>(kWindow)) continue;

    // Output row y - 10 takes input rows y - 10 + k, k = 0..10: ring slot (y - 10 + k) % 11,
    // written (y + 1 + k) % 11 to stay unsigned.
    std::fill(local.a.begin(), local.a.end(), 0.0);
    std::fill(local.b.begin(), local.b.end(), 0.0);
    std::fill(local.aa.begin(), local.aa.end(), 0.0);
    std::fill(local.bb.begin(), local.bb.end(), 0.0);
    std::fill(local.ab.begin(), local.ab.end(), 0.0);
    for (int k = 0; k < kWindow; ++k) {
      const size_t src = ((y + 1 + k) % kWindow) * out_width;
      for (size_t x = 0; x < out_width; ++x) {
        local.a[x] += w[k] * ring.a[src + x];
        local.b[x] += w[k] * ring.b[src + x];
        local.aa[x] += w[k] * ring.aa[src + x];
        local.bb[x] += w[k] * ring.bb[src + x];
        local.ab[x] += w[k] * ring.ab[src + x];
      }
    }
    for (size_t x = 0; x < out_width; ++x) {
      const double mu_a = local.a[x];
      const double mu_b = local.b[x];
      const double var_a = local.aa[x] - mu_a * mu_a;
      const double var_b = local.bb[x] - mu_b * mu_b;
      const double cov = local.ab[x] - mu_a * mu_b;
      // Eq. 13.
      sum += ((2.0 * mu_a * mu_b + kC1) * (2.0 * cov + kC2)) /
             ((mu_a * mu_a + mu_b * mu_b + kC1) * (var_a + var_b + kC2));
    }
  }
  return sum / static_cast<double>(out_width * out_height);
}

size_t count_non_finite(const ImageRGB& linear) {
  return static_cast<size_t>(std::count_if(linear.pixels.begin(), linear.pixels.end(),
                                           [](const vec3& c) { return !is_finite(c); }));
}

double mean_luminance(const ImageRGB& linear) {
  double sum = 0.0;
  size_t finite = 0;
  for (const vec3& c : linear.pixels) {
    if (!is_finite(c)) continue;
    sum += luminance(c);
    ++finite;
  }
  if (finite == 0) throw std::invalid_argument("mean_luminance: the image has no finite pixels");
  return sum / static_cast<double>(finite);
}

double mean_luminance_ratio(const ImageRGB& test, const ImageRGB& reference) {
  if (test.width != reference.width || test.height != reference.height)
    throw std::invalid_argument("mean_luminance_ratio: images differ in size (" + size_text(test) +
                                " and " + size_text(reference) + ")");
  const double reference_mean = mean_luminance(reference);
  if (reference_mean == 0.0)
    throw std::invalid_argument(
        "mean_luminance_ratio: the reference's mean luminance is 0 (a black image)");
  return mean_luminance(test) / reference_mean;
}

double pearson(const ImageF& a, const ImageF& b) {
  if (a.width != b.width || a.height != b.height)
    throw std::invalid_argument("pearson: images of different sizes");
  if (a.empty()) throw std::invalid_argument("pearson: empty images");
  const double n = double(a.size());
  double ma = 0, mb = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    ma += a.pixels[i];
    mb += b.pixels[i];
  }
  ma /= n;
  mb /= n;
  double sab = 0, saa = 0, sbb = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const double da = a.pixels[i] - ma, db = b.pixels[i] - mb;
    sab += da * db;
    saa += da * da;
    sbb += db * db;
  }
  if (!(saa > 0 && sbb > 0)) return std::nan("");
  return sab / std::sqrt(saa * sbb);
}

namespace {

template <class A, class B>
void require_same_size(const A& a, const B& b, const char* what) {
  if (a.width != b.width || a.height != b.height)
    throw std::invalid_argument(std::string(what) + ": images differ in size (" + size_text(a) +
                                " and " + size_text(b) + ")");
}

bool all_finite(const ImageRGB& a) {
  for (const vec3& p : a.pixels)
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) return false;
  return true;
}

}  // namespace

double rmse(const ImageRGB& a, const ImageRGB& ref) {
  require_same_size(a, ref, "rmse");
  if (a.pixels.empty()) throw std::invalid_argument("rmse: empty images");
  if (!all_finite(a) || !all_finite(ref)) return std::nan("");
  double sum = 0.0;
  for (size_t i = 0; i < a.pixels.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      const double d = double(a.pixels[i][c]) - double(ref.pixels[i][c]);
      sum += d * d;
    }
  return std::sqrt(sum / (3.0 * double(a.pixels.size())));
}

double relmse(const ImageRGB& a, const ImageRGB& ref, double epsilon) {
  require_same_size(a, ref, "relmse");
  if (a.pixels.empty()) throw std::invalid_argument("relmse: empty images");
  if (!(epsilon > 0.0)) throw std::invalid_argument("relmse: epsilon must be > 0");
  if (!all_finite(a) || !all_finite(ref)) return std::nan("");
  double sum = 0.0;
  for (size_t i = 0; i < a.pixels.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      const double r = double(ref.pixels[i][c]), d = double(a.pixels[i][c]) - r;
      sum += d * d / (r * r + epsilon);
    }
  return sum / (3.0 * double(a.pixels.size()));
}

double psnr(const ImageRGB& a, const ImageRGB& ref) {
  require_same_size(a, ref, "psnr");
  if (a.pixels.empty()) throw std::invalid_argument("psnr: empty images");
  if (!all_finite(a) || !all_finite(ref)) return std::nan("");
  double sum = 0.0;
  for (size_t i = 0; i < a.pixels.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      const double d = double(srgb_encode(clamp01(a.pixels[i][c]))) -
                       double(srgb_encode(clamp01(ref.pixels[i][c])));
      sum += d * d;
    }
  const double mse = sum / (3.0 * double(a.pixels.size()));
  return mse > 0.0 ? 10.0 * std::log10(1.0 / mse) : INFINITY;
}

namespace {

// The weights' sum; throws std::invalid_argument naming `what` for a negative or non-finite
// weight, or a sum of 0.
double weight_sum(const ImageF& weights, const char* what) {
  double total = 0.0;
  for (float w : weights.pixels) {
    if (!std::isfinite(w) || w < 0.f)
      throw std::invalid_argument(std::string(what) + ": weights must be finite and >= 0");
    total += double(w);
  }
  if (!(total > 0.0)) throw std::invalid_argument(std::string(what) + ": the weights sum to 0");
  return total;
}

}  // namespace

double weighted_rmse(const ImageRGB& a, const ImageRGB& ref, const ImageF& weights) {
  require_same_size(a, ref, "weighted_rmse");
  require_same_size(a, weights, "weighted_rmse (weights)");
  const double total = weight_sum(weights, "weighted_rmse");
  if (!all_finite(a) || !all_finite(ref)) return std::nan("");
  const ImageF ya = display_luminance(a), yr = display_luminance(ref);
  double sum = 0.0;
  for (size_t i = 0; i < ya.pixels.size(); ++i) {
    const double d = double(ya.pixels[i]) - double(yr.pixels[i]);
    sum += double(weights.pixels[i]) * d * d;
  }
  return std::sqrt(sum / total);
}

std::vector<size_t> most_salient_pixels(const ImageF& weights, double fraction) {
  if (!(fraction > 0.0 && fraction <= 1.0))
    throw std::invalid_argument("most_salient_pixels: the fraction must be in (0, 1]");
  weight_sum(weights, "most_salient_pixels");
  const size_t n = weights.pixels.size();
  // ceil, less a hair so that e.g. 0.1 x 30 (3.0000000000000004 in double) is 3.
  const size_t k = std::clamp<size_t>(size_t(std::ceil(fraction * double(n) - 1e-6)), 1, n);
  std::vector<size_t> order(n);
  for (size_t i = 0; i < n; ++i) order[i] = i;
  const auto first = [&](size_t a, size_t b) {
    const float wa = weights.pixels[a], wb = weights.pixels[b];
    return wa > wb || (wa == wb && a < b);
  };
  if (k < n) std::nth_element(order.begin(), order.begin() + std::ptrdiff_t(k), order.end(), first);
  order.resize(k);
  std::sort(order.begin(), order.end());
  return order;
}

double salient_rmse(const ImageRGB& a, const ImageRGB& ref, const ImageF& weights,
                    double fraction) {
  require_same_size(a, ref, "salient_rmse");
  require_same_size(a, weights, "salient_rmse (weights)");
  const std::vector<size_t> top = most_salient_pixels(weights, fraction);
  if (!all_finite(a) || !all_finite(ref)) return std::nan("");
  const ImageF ya = display_luminance(a), yr = display_luminance(ref);
  double sum = 0.0;
  for (size_t i : top) {
    const double d = double(ya.pixels[i]) - double(yr.pixels[i]);
    sum += d * d;
  }
  return std::sqrt(sum / double(top.size()));
}

EqualErrorFraction equal_error_fraction(const ImageRGB& uniform, const ImageRGB& ref,
                                        const ImageF& weights, int radius) {
  require_same_size(uniform, ref, "equal_error_fraction");
  require_same_size(uniform, weights, "equal_error_fraction (weights)");
  if (radius < 0) throw std::invalid_argument("equal_error_fraction: radius must be >= 0");
  const double sum_w = weight_sum(weights, "equal_error_fraction");
  double sum_sqrt_w = 0.0;
  for (float w : weights.pixels) sum_sqrt_w += std::sqrt(double(w));
  const double n = double(weights.pixels.size());
  EqualErrorFraction f;
  f.flat = sum_sqrt_w * sum_sqrt_w / (n * sum_w);
  if (!all_finite(uniform) || !all_finite(ref)) {
    f.oracle = std::nan("");
    return f;
  }
  const ImageF ya = display_luminance(uniform), yr = display_luminance(ref);
  const int w = uniform.width, h = uniform.height;
  // Squared errors, then a box mean in x and in y (separable; the window is clamped, and the
  // mean divides by the taps that exist).
  std::vector<double> e2(size_t(w) * size_t(h)), row(e2.size());
  for (size_t i = 0; i < e2.size(); ++i) {
    const double d = double(ya.pixels[i]) - double(yr.pixels[i]);
    e2[i] = d * d;
  }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double s = 0.0;
      const int x0 = std::max(x - radius, 0), x1 = std::min(x + radius, w - 1);
      for (int k = x0; k <= x1; ++k) s += e2[size_t(y) * size_t(w) + size_t(k)];
      row[size_t(y) * size_t(w) + size_t(x)] = s / double(x1 - x0 + 1);
    }
  double sum_wv = 0.0, sum_sqrt_wv = 0.0;
  for (int y = 0; y < h; ++y) {
    const int y0 = std::max(y - radius, 0), y1 = std::min(y + radius, h - 1);
    for (int x = 0; x < w; ++x) {
      double s = 0.0;
      for (int k = y0; k <= y1; ++k) s += row[size_t(k) * size_t(w) + size_t(x)];
      const double wv = double(weights.pixels[size_t(y) * size_t(w) + size_t(x)]) * s /
                        double(y1 - y0 + 1);
      sum_wv += wv;
      sum_sqrt_wv += std::sqrt(wv);
    }
  }
  f.oracle = sum_wv > 0.0 ? sum_sqrt_wv * sum_sqrt_wv / (n * sum_wv) : std::nan("");
  return f;
}

ImageErrors image_errors(const ImageRGB& a, const ImageRGB& ref, const ImageF& weights,
                         double relmse_epsilon) {
  ImageErrors e;
  e.rmse = rmse(a, ref);
  e.relmse = relmse(a, ref, relmse_epsilon);
  e.psnr = psnr(a, ref);
  e.ssim = a.width >= 11 && a.height >= 11 ? ssim(display_luminance(a), display_luminance(ref))
                                           : std::nan("");
  double total = 0.0;
  for (float w : weights.pixels) total += double(w);
  e.weighted = total > 0.0 ? weighted_rmse(a, ref, weights) : std::nan("");
  return e;
}

BlockRatios block_luminance_ratios(const ImageRGB& image, const ImageRGB& reference,
                                   const ImageF& reference_alpha, std::string* grid) {
  constexpr int kBlock = 10;
  const int w = reference.width, h = reference.height;
  std::vector<double> ratios;
  if (grid) grid->clear();
  for (int by = 0; by + kBlock <= h; by += kBlock) {
    for (int bx = 0; bx + kBlock <= w; bx += kBlock) {
      double mine = 0, theirs = 0;
      bool covered = true;
      for (int y = by; y < by + kBlock; ++y)
        for (int x = bx; x < bx + kBlock; ++x) {
          covered = covered && reference_alpha.at(x, y) >= 0.999f;
          mine += luminance(image.at(x, y));
          theirs += luminance(reference.at(x, y));
        }
      mine /= kBlock * kBlock;
      theirs /= kBlock * kBlock;
      const bool counted = covered && theirs >= 0.02;
      const double r = counted ? mine / theirs : 0.0;
      if (counted) ratios.push_back(r);
      if (grid) *grid += !counted ? ' ' : r < 0.75 ? '-' : r > 1.25 ? '+' : '.';
    }
    if (grid) *grid += '\n';
  }
  BlockRatios out;
  out.blocks = ratios.size();
  if (ratios.empty()) return out;
  size_t within = 0;
  for (double r : ratios) within += std::abs(r - 1.0) <= 0.25;
  out.within_25 = double(within) / double(ratios.size());
  std::nth_element(ratios.begin(), ratios.begin() + ptrdiff_t(ratios.size() / 2), ratios.end());
  out.median = ratios[ratios.size() / 2];
  return out;
}

}  // namespace sel
