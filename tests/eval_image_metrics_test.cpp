#include "eval/image_metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace sel {
namespace {

// The paper's constants, restated here rather than taken from the implementation.
constexpr double kC1 = 0.01 * 0.01;  // (K1 L)^2, K1 = 0.01, L = 1
constexpr double kC2 = 0.03 * 0.03;  // (K2 L)^2, K2 = 0.03
constexpr int kWindow = 11;
constexpr int kRadius = 5;

ImageF constant(int w, int h, float v) { return ImageF(w, h, v); }

ImageF uniform_noise(int w, int h, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  ImageF img(w, h);
  for (float& v : img.pixels) v = u(rng);
  return img;
}

// a + noise_sigma * N(0,1): correlated with `a`, so every SSIM term is away from its trivial value.
ImageF add_gaussian_noise(const ImageF& a, float noise_sigma, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> n(0.f, 1.f);
  ImageF b = a;
  for (float& v : b.pixels) v += noise_sigma * n(rng);
  return b;
}

// Structured content (SSIM of pure noise against noise says little about structure).
ImageF waves(int w, int h) {
  ImageF img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) img.at(x, y) = 0.5f + 0.3f * std::sin(x / 5.f) * std::cos(y / 7.f);
  return img;
}

ImageF crop(const ImageF& img, int x0, int y0, int w, int h) {
  ImageF out(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) out.at(x, y) = img.at(x0 + x, y0 + y);
  return out;
}

// Wang et al. 2004 Eq. 13-16 written out directly, differently from the library: the 2D window
// built and normalised as a whole, and centred moments sum w (x - mu)(y - mu) instead of
// E[xy] - mu_x mu_y. Local statistics of the window centred on (cx, cy).
struct Local {
  double mu_a, mu_b, var_a, var_b, cov;
};

Local local_stats(const ImageF& a, const ImageF& b, int cx, int cy) {
  double w[kWindow][kWindow];
  double total = 0.0;
  for (int j = 0; j < kWindow; ++j)
    for (int i = 0; i < kWindow; ++i) {
      const double dx = i - kRadius, dy = j - kRadius;
      w[j][i] = std::exp(-(dx * dx + dy * dy) / (2.0 * 1.5 * 1.5));
      total += w[j][i];
    }
  Local s{};
  for (int j = 0; j < kWindow; ++j)
    for (int i = 0; i < kWindow; ++i) {
      s.mu_a += w[j][i] / total * a.at(cx - kRadius + i, cy - kRadius + j);
      s.mu_b += w[j][i] / total * b.at(cx - kRadius + i, cy - kRadius + j);
    }
  for (int j = 0; j < kWindow; ++j)
    for (int i = 0; i < kWindow; ++i) {
      const double da = a.at(cx - kRadius + i, cy - kRadius + j) - s.mu_a;
      const double db = b.at(cx - kRadius + i, cy - kRadius + j) - s.mu_b;
      s.var_a += w[j][i] / total * da * da;
      s.var_b += w[j][i] / total * db * db;
      s.cov += w[j][i] / total * da * db;
    }
  return s;
}

double brute_force_ssim_at(const ImageF& a, const ImageF& b, int cx, int cy) {
  const Local s = local_stats(a, b, cx, cy);
  return (2 * s.mu_a * s.mu_b + kC1) * (2 * s.cov + kC2) /
         ((s.mu_a * s.mu_a + s.mu_b * s.mu_b + kC1) * (s.var_a + s.var_b + kC2));
}

// Mean over the centres whose window fits, as ssim_index.m's filter2(..., 'valid').
double brute_force_ssim(const ImageF& a, const ImageF& b) {
  double sum = 0.0;
  int n = 0;
  for (int cy = kRadius; cy < a.height - kRadius; ++cy)
    for (int cx = kRadius; cx < a.width - kRadius; ++cx) {
      sum += brute_force_ssim_at(a, b, cx, cy);
      ++n;
    }
  return sum / n;
}

TEST(Ssim, IdenticalImagesScoreOne) {
  const ImageF a = uniform_noise(40, 30, 1);
  EXPECT_NEAR(ssim(a, a), 1.0, 1e-12);
}

// Constant images have zero variances and covariance, so the contrast-structure factor is
// C2 / C2 = 1 and SSIM is the luminance term (2ab + C1) / (a^2 + b^2 + C1). The tolerance covers
// only the rounding of the filtered means (relative ~1e-16, amplified by 1/C2 in the variances).
TEST(Ssim, ConstantImagesMatchTheLuminanceTerm) {
  const float pairs[][2] = {{0.3f, 0.6f}, {0.5f, 0.5f}, {0.f, 1.f}, {0.f, 0.f}, {0.9f, 0.1f}};
  for (const auto& [va, vb] : pairs) {
    const double a = va, b = vb;
    const double expected = (2 * a * b + kC1) / (a * a + b * b + kC1);
    EXPECT_NEAR(ssim(constant(17, 13, va), constant(17, 13, vb)), expected, 1e-12)
        << va << " vs " << vb;
  }
}

// An 11x11 image has exactly one valid window, so its SSIM is the value at that one pixel: this
// checks the per-pixel value (window weights, alignment, Eq. 13) at several places.
TEST(Ssim, SingleWindowMatchesBruteForceAtSeveralPixels) {
  const ImageF a = uniform_noise(32, 24, 2);
  const ImageF b = add_gaussian_noise(a, 0.1f, 3);
  const int centres[][2] = {{5, 5}, {26, 5}, {5, 18}, {26, 18}, {13, 11}, {20, 9}};
  for (const auto& [cx, cy] : centres) {
    const double expected = brute_force_ssim_at(a, b, cx, cy);
    const ImageF ca = crop(a, cx - kRadius, cy - kRadius, kWindow, kWindow);
    const ImageF cb = crop(b, cx - kRadius, cy - kRadius, kWindow, kWindow);
    EXPECT_NEAR(ssim(ca, cb), expected, 1e-9) << "centre " << cx << "," << cy;
  }
}

// Non-square, so that a width/height mix-up or a mean over the whole image (instead of the
// 13x7 valid centres) shows.
TEST(Ssim, MeanOverValidRegionMatchesBruteForce) {
  const ImageF a = uniform_noise(23, 17, 4);
  const ImageF b = add_gaussian_noise(a, 0.2f, 5);
  const double expected = brute_force_ssim(a, b);
  EXPECT_LT(expected, 0.9);  // far from 1, so the comparison is not trivially met
  EXPECT_NEAR(ssim(a, b), expected, 1e-9);
}

// Exact symmetry holds in exact arithmetic; the tolerance allows for the compiler fusing a
// multiply-add on one operand order and not the other.
TEST(Ssim, IsSymmetric) {
  const ImageF a = waves(48, 40);
  const ImageF b = add_gaussian_noise(a, 0.1f, 6);
  EXPECT_NEAR(ssim(a, b), ssim(b, a), 1e-14);
}

// The same noise field at growing amplitude: each step removes structure, and the score must
// fall at each one.
TEST(Ssim, DecreasesAsNoiseGrows) {
  const ImageF a = waves(64, 64);
  double previous = ssim(a, a);
  for (float noise_sigma : {0.01f, 0.03f, 0.1f, 0.3f}) {
    const double s = ssim(a, add_gaussian_noise(a, noise_sigma, 7));
    EXPECT_LT(s, previous) << "noise sigma " << noise_sigma;
    previous = s;
  }
  EXPECT_LT(previous, 0.5);
}

// Wang et al. 2004 Sec. III-B (Fig. 2's mean-shifted image): adding a constant d leaves every
// local variance and covariance as they were, so the contrast-structure factor is exactly 1 and
// SSIM drops only by the luminance term l = (2 mu (mu + d) + C1) / (mu^2 + (mu + d)^2 + C1),
// averaged over the valid centres. Values are multiples of 1/256 and d = 1/8 so that a + d is
// exact in float and the prediction is exact up to rounding.
TEST(Ssim, MeanShiftLowersOnlyTheLuminanceTerm) {
  constexpr float kShift = 0.125f;
  ImageF a = uniform_noise(30, 26, 8);
  for (float& v : a.pixels) v = std::floor(64.f + 128.f * v) / 256.f;  // in [0.25, 0.75)
  ImageF b = a;
  for (float& v : b.pixels) v += kShift;

  double predicted = 0.0;
  int n = 0;
  for (int cy = kRadius; cy < a.height - kRadius; ++cy)
    for (int cx = kRadius; cx < a.width - kRadius; ++cx) {
      const double mu = local_stats(a, a, cx, cy).mu_a;
      const double shifted = mu + kShift;
      predicted += (2 * mu * shifted + kC1) / (mu * mu + shifted * shifted + kC1);
      ++n;
    }
  predicted /= n;
  EXPECT_LT(predicted, 0.98);  // about 1 - d^2 / (mu^2 + (mu + d)^2) = 0.976 at mu = 0.5
  EXPECT_NEAR(ssim(a, b), predicted, 1e-9);
}

TEST(Ssim, RejectsMismatchedOrTooSmallImages) {
  EXPECT_THROW(ssim(constant(20, 20, 0.5f), constant(20, 21, 0.5f)), std::invalid_argument);
  EXPECT_THROW(ssim(constant(20, 20, 0.5f), constant(21, 20, 0.5f)), std::invalid_argument);
  EXPECT_THROW(ssim(constant(10, 11, 0.5f), constant(10, 11, 0.5f)), std::invalid_argument);
  EXPECT_THROW(ssim(constant(11, 10, 0.5f), constant(11, 10, 0.5f)), std::invalid_argument);
  EXPECT_THROW(ssim(ImageF(), ImageF()), std::invalid_argument);
  EXPECT_NO_THROW(ssim(constant(11, 11, 0.5f), constant(11, 11, 0.5f)));
}

float luma_of(const vec3& linear) { return display_luminance(ImageRGB(1, 1, linear)).pixels[0]; }

// IEC 61966-2-1, written out in double.
double srgb_reference(double x) {
  return x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1.0 / 2.4) - 0.055;
}

TEST(DisplayLuminance, BlackAndWhite) {
  EXPECT_EQ(luma_of(vec3(0.f)), 0.f);
  EXPECT_NEAR(luma_of(vec3(1.f)), 1.0, 1e-6);
}

TEST(DisplayLuminance, ClampsLikeThePngWriter) {
  const float inf = std::numeric_limits<float>::infinity();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(luma_of(vec3(4.f, 2.f, 1e30f)), luma_of(vec3(1.f)));
  EXPECT_EQ(luma_of(vec3(inf)), luma_of(vec3(1.f)));
  EXPECT_EQ(luma_of(vec3(-1.f, -0.5f, -inf)), 0.f);
  EXPECT_EQ(luma_of(vec3(nan)), 0.f);
}

TEST(DisplayLuminance, GreyFollowsTheSrgbCurve) {
  // 1.055 * 0.5^(1/2.4) - 0.055 = 0.7353569830524495.
  EXPECT_NEAR(luma_of(vec3(0.5f)), 1.055 * std::pow(0.5, 1.0 / 2.4) - 0.055, 1e-6);
  EXPECT_NEAR(luma_of(vec3(0.18f)), srgb_reference(0.18f), 1e-6);
  // Either side of the knee: a wrong threshold (e.g. the decoder's 0.04045) puts one of these on
  // the wrong branch, and the branches differ by far more than the tolerance here.
  EXPECT_NEAR(luma_of(vec3(0.001f)), 12.92 * 0.001f, 1e-7);
  EXPECT_NEAR(luma_of(vec3(0.01f)), 1.055 * std::pow(0.01f, 1.0 / 2.4) - 0.055, 1e-6);
}

// At 0.0031308 the two pieces of the curve meet at 0.04045 (to 3e-8), so the value at the knee and
// just above it must agree with that and with each other.
TEST(DisplayLuminance, ContinuousAtTheKnee) {
  const float knee = 0.0031308f;
  const float above = std::nextafter(knee, 1.f);
  EXPECT_NEAR(luma_of(vec3(knee)), 12.92 * knee, 1e-7);
  EXPECT_NEAR(luma_of(vec3(above)), srgb_reference(above), 1e-7);
  EXPECT_NEAR(luma_of(vec3(knee)), luma_of(vec3(above)), 1e-7);
}

// Luma of the encoded channels (Y'), not the encoded luminance: pure red is encoded to 1 and
// weighted 0.2126, whereas encoding its luminance 0.2126 would give about 0.50.
TEST(DisplayLuminance, WeighsTheEncodedChannels) {
  EXPECT_NEAR(luma_of(vec3(1.f, 0.f, 0.f)), 0.2126, 1e-6);
  EXPECT_NEAR(luma_of(vec3(0.f, 1.f, 0.f)), 0.7152, 1e-6);
  EXPECT_NEAR(luma_of(vec3(0.f, 0.f, 1.f)), 0.0722, 1e-6);
  EXPECT_NEAR(luma_of(vec3(0.5f, 0.f, 0.f)), 0.2126 * srgb_reference(0.5), 1e-6);
}

TEST(DisplayLuminance, KeepsSizeAndPixelOrder) {
  ImageRGB img(3, 2, vec3(0.f));
  img.at(2, 1) = vec3(1.f);
  const ImageF luma = display_luminance(img);
  ASSERT_EQ(luma.width, 3);
  ASSERT_EQ(luma.height, 2);
  EXPECT_NEAR(luma.at(2, 1), 1.0, 1e-6);
  EXPECT_EQ(luma.at(1, 1), 0.f);
  EXPECT_EQ(luma.at(2, 0), 0.f);
}

TEST(MeanLuminance, AveragesRec709Luminance) {
  ImageRGB img(2, 2);
  img.pixels = {vec3(1.f, 0.f, 0.f), vec3(0.f, 1.f, 0.f), vec3(0.f, 0.f, 1.f), vec3(1.f)};
  // (0.2126 + 0.7152 + 0.0722 + 1) / 4
  EXPECT_NEAR(mean_luminance(img), 0.5, 1e-7);
  EXPECT_NEAR(mean_luminance(ImageRGB(5, 3, vec3(3.f))), 3.0, 1e-6);  // linear: no clamp
}

// One NaN would make the sum NaN, and counting the three bad pixels in the denominator would
// give 13/16 of the true mean.
TEST(MeanLuminance, LeavesOutAndCountsNonFinitePixels) {
  const float inf = std::numeric_limits<float>::infinity();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  ImageRGB img(4, 4, vec3(0.5f));
  img.at(0, 0) = vec3(nan, 0.5f, 0.5f);
  img.at(3, 1) = vec3(0.5f, inf, 0.5f);
  img.at(2, 3) = vec3(0.5f, 0.5f, -inf);
  EXPECT_EQ(count_non_finite(img), 3u);
  EXPECT_NEAR(mean_luminance(img), 0.5, 1e-7);
  EXPECT_EQ(count_non_finite(ImageRGB(4, 4, vec3(0.5f))), 0u);

  EXPECT_THROW(mean_luminance(ImageRGB(2, 2, vec3(nan))), std::invalid_argument);
  EXPECT_THROW(mean_luminance(ImageRGB()), std::invalid_argument);
}

TEST(MeanLuminanceRatio, ConstantImages) {
  EXPECT_NEAR(mean_luminance_ratio(ImageRGB(8, 6, vec3(0.2f)), ImageRGB(8, 6, vec3(0.4f))), 0.5,
              1e-6);
  EXPECT_NEAR(mean_luminance_ratio(ImageRGB(8, 6, vec3(1.f, 0.f, 0.f)),
                                   ImageRGB(8, 6, vec3(0.f, 1.f, 0.f))),
              0.2126 / 0.7152, 1e-6);
  EXPECT_NEAR(mean_luminance_ratio(ImageRGB(8, 6, vec3(0.3f)), ImageRGB(8, 6, vec3(0.3f))), 1.0,
              1e-12);
}

TEST(MeanLuminanceRatio, RejectsBlackReferenceAndMismatchedSizes) {
  EXPECT_THROW(mean_luminance_ratio(ImageRGB(4, 4, vec3(0.5f)), ImageRGB(4, 4, vec3(0.f))),
               std::invalid_argument);
  EXPECT_THROW(mean_luminance_ratio(ImageRGB(4, 4, vec3(0.5f)), ImageRGB(4, 5, vec3(0.5f))),
               std::invalid_argument);
}

// Pearson's r against values worked out by hand.
TEST(Pearson, MatchesHandComputedValues) {
  ImageF a(4, 1), b(4, 1);
  a.pixels = {1, 2, 3, 4};
  b.pixels = {2, 4, 6, 8};
  EXPECT_NEAR(pearson(a, b), 1.0, 1e-12);
  b.pixels = {8, 6, 4, 2};
  EXPECT_NEAR(pearson(a, b), -1.0, 1e-12);
  // x = 1..4, y = 1, 3, 2, 4: means 2.5; sum dx dy = 4, sum dx^2 = 5, sum dy^2 = 5 -> 0.8.
  b.pixels = {1, 3, 2, 4};
  EXPECT_NEAR(pearson(a, b), 0.8, 1e-12);
  // Invariant under positive affine maps of either side.
  ImageF c = b;
  for (float& v : c.pixels) v = 3.f * v + 7.f;
  EXPECT_NEAR(pearson(a, c), 0.8, 1e-6);
}

TEST(Pearson, ConstantOrNonFiniteIsNaNAndSizesMustMatch) {
  ImageF a(3, 2, 1.f), b(3, 2, 0.f);
  b.pixels = {0, 1, 2, 3, 4, 5};
  EXPECT_TRUE(std::isnan(pearson(a, b)));
  a.pixels = {0, 1, 2, 3, 4, NAN};
  EXPECT_TRUE(std::isnan(pearson(a, b)));
  EXPECT_THROW(pearson(ImageF(3, 2), ImageF(2, 3)), std::invalid_argument);
  EXPECT_THROW(pearson(ImageF(), ImageF()), std::invalid_argument);
}

}  // namespace
}  // namespace sel

namespace sel {
namespace {

// sRGB decode (IEC 61966-2-1), written here rather than taken from image_io.
double decode(double v) { return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4); }

ImageRGB rgb(int w, int h, vec3 v) { return ImageRGB(w, h, v); }

TEST(ErrorMetrics, IdenticalImages) {
  ImageRGB a(16, 12);
  for (size_t i = 0; i < a.pixels.size(); ++i) a.pixels[i] = vec3(0.01f * float(i % 97), 0.3f, 2.f);
  EXPECT_EQ(rmse(a, a), 0.0);
  EXPECT_EQ(relmse(a, a), 0.0);
  EXPECT_EQ(psnr(a, a), std::numeric_limits<double>::infinity());
  EXPECT_EQ(weighted_rmse(a, a, ImageF(16, 12, 1.f)), 0.0);
}

// A constant offset d: RMSE d, relMSE d^2 / (ref^2 + eps) per channel, PSNR of the display
// values' difference.
TEST(ErrorMetrics, ConstantOffset) {
  const ImageRGB ref = rgb(20, 10, vec3(0.2f, 0.5f, 0.0f));
  const ImageRGB a = rgb(20, 10, vec3(0.3f, 0.6f, 0.1f));
  EXPECT_NEAR(rmse(a, ref), 0.1, 1e-6);
  const double expected_rel =
      (0.01 / (0.04 + 0.01) + 0.01 / (0.25 + 0.01) + 0.01 / (0.0 + 0.01)) / 3.0;
  EXPECT_NEAR(relmse(a, ref), expected_rel, 1e-6);
  EXPECT_NEAR(relmse(a, ref, 1.0), (0.01 / 1.04 + 0.01 / 1.25 + 0.01 / 1.0) / 3.0, 1e-6);
  // Display values by hand: encode(v) = 1.055 v^(1/2.4) - 0.055 above 0.0031308.
  const auto enc = [](double v) { return 1.055 * std::pow(v, 1.0 / 2.4) - 0.055; };
  const double d0 = enc(0.3) - enc(0.2), d1 = enc(0.6) - enc(0.5), d2 = enc(0.1) - 0.0;
  EXPECT_NEAR(psnr(a, ref), 10.0 * std::log10(3.0 / (d0 * d0 + d1 * d1 + d2 * d2)), 1e-4);
}

// Gaussian noise of standard deviation sigma added to the display values of a mid grey: PSNR
// 10 log10(1 / sigma^2) within the sampling error of the variance (about sqrt(2 / N)).
TEST(ErrorMetrics, PsnrOfGaussianNoiseOfKnownVariance) {
  const int W = 128, H = 128;
  const double sigma = 0.02;
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0.0, sigma);
  ImageRGB ref(W, H), a(W, H);
  for (size_t i = 0; i < ref.pixels.size(); ++i) {
    ref.pixels[i] = vec3(float(decode(0.5)));
    for (int c = 0; c < 3; ++c) a.pixels[i][c] = float(decode(0.5 + n(rng)));
  }
  const double expected = 10.0 * std::log10(1.0 / (sigma * sigma));  // 33.98 dB
  const double tolerance = 10.0 * std::log10(1.0 + 4.0 * std::sqrt(2.0 / (3.0 * W * H)));
  EXPECT_NEAR(psnr(a, ref), expected, tolerance);
}

// Uniform weights give the plain RMSE of display luma; a 0/1 mask gives it over the masked
// pixels alone, whatever the error elsewhere.
TEST(ErrorMetrics, WeightedRmseWeighsDisplayLuma) {
  const int W = 8, H = 4;
  ImageRGB ref = rgb(W, H, vec3(0.2f)), a = rgb(W, H, vec3(0.2f));
  for (int x = 0; x < W; ++x) a.at(x, 0) = vec3(0.5f);  // row 0 off by a lot
  a.at(3, 2) = vec3(0.25f);                             // one pixel of row 2 off a little
  const auto luma = [](double v) { return 1.055 * std::pow(v, 1.0 / 2.4) - 0.055; };
  const double big = luma(0.5) - luma(0.2), small = luma(0.25) - luma(0.2);
  EXPECT_NEAR(weighted_rmse(a, ref, ImageF(W, H, 3.f)),
              std::sqrt((W * big * big + small * small) / (W * H)), 1e-6);
  ImageF mask(W, H, 0.f);
  for (int x = 0; x < W; ++x) mask.at(x, 2) = 1.f;
  EXPECT_NEAR(weighted_rmse(a, ref, mask), std::sqrt(small * small / W), 1e-6);
}

TEST(ErrorMetrics, RejectsBadInputAndPropagatesNonFinite) {
  const ImageRGB a = rgb(8, 8, vec3(0.5f)), b = rgb(8, 9, vec3(0.5f));
  EXPECT_THROW(rmse(a, b), std::invalid_argument);
  EXPECT_THROW(relmse(a, b), std::invalid_argument);
  EXPECT_THROW(psnr(a, b), std::invalid_argument);
  EXPECT_THROW(relmse(a, a, 0.0), std::invalid_argument);
  EXPECT_THROW(weighted_rmse(a, a, ImageF(8, 9, 1.f)), std::invalid_argument);
  EXPECT_THROW(weighted_rmse(a, a, ImageF(8, 8, 0.f)), std::invalid_argument);
  ImageF negative(8, 8, 1.f);
  negative.at(2, 2) = -1.f;
  EXPECT_THROW(weighted_rmse(a, a, negative), std::invalid_argument);
  ImageRGB nan = a;
  nan.at(1, 1).y = std::nanf("");
  EXPECT_TRUE(std::isnan(rmse(nan, a)));
  EXPECT_TRUE(std::isnan(relmse(a, nan)));
  EXPECT_TRUE(std::isnan(psnr(nan, a)));
  EXPECT_TRUE(std::isnan(weighted_rmse(nan, a, ImageF(8, 8, 1.f))));
  ImageRGB inf = a;
  inf.at(0, 0).x = INFINITY;
  EXPECT_TRUE(std::isnan(rmse(inf, a)));
}

}  // namespace
}  // namespace sel

namespace sel {
namespace {

// image_errors gathers the metrics; SSIM is NaN under 11 pixels on a side and the weighted
// error NaN for weights that sum to 0 (compare reports both rather than failing).
TEST(ErrorMetrics, ImageErrorsGathersEveryMetric) {
  const ImageRGB ref(20, 12, vec3(0.2f, 0.5f, 0.0f)), a(20, 12, vec3(0.3f, 0.6f, 0.1f));
  const ImageErrors e = image_errors(a, ref, ImageF(20, 12, 1.f), 1.0);
  EXPECT_NEAR(e.rmse, 0.1, 1e-6);
  EXPECT_NEAR(e.relmse, (0.01 / 1.04 + 0.01 / 1.25 + 0.01 / 1.0) / 3.0, 1e-6);
  EXPECT_GT(e.psnr, 0.0);
  EXPECT_LT(e.ssim, 1.0);
  EXPECT_GT(e.weighted, 0.0);
  const ImageErrors none = image_errors(a, ref, ImageF(20, 12, 0.f));
  EXPECT_TRUE(std::isnan(none.weighted));
  const ImageRGB small(8, 8, vec3(0.5f));
  EXPECT_TRUE(std::isnan(image_errors(small, small, ImageF(8, 8, 1.f)).ssim));
}

}  // namespace
}  // namespace sel

namespace sel {
namespace {

// A grey render whose display luma is exactly `luma` (grey in, grey out: the Rec. 709 weights
// sum to 1).
vec3 grey_of_luma(double luma) { return vec3(float(decode(luma))); }

// Weights 1 on a quarter of the pixels and 0 elsewhere, the error the same everywhere: an
// allocation needs samples only where the weights are, so a quarter of the uniform render's.
TEST(EqualErrorFraction, BinaryWeightsGiveTheirArea) {
  const int W = 20, H = 10;
  const ImageRGB ref(W, H, vec3(0.f)), uniform(W, H, grey_of_luma(0.1));
  ImageF weights(W, H, 0.f);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < 5; ++x) weights.at(x, y) = 1.f;
  const EqualErrorFraction f = equal_error_fraction(uniform, ref, weights);
  EXPECT_NEAR(f.flat, 0.25, 1e-12);
  EXPECT_NEAR(f.oracle, 0.25, 1e-9);
}

// Flat weights, all of the error in one 4x4 block of 16x16 pixels: an oracle that knew where
// the noise is would need 1/16 of the samples; the weights alone say 1.
TEST(EqualErrorFraction, ErrorInOneBlock) {
  const int W = 16, H = 16;
  const ImageRGB ref(W, H, vec3(0.f));
  ImageRGB uniform = ref;
  for (int y = 4; y < 8; ++y)
    for (int x = 8; x < 12; ++x) uniform.at(x, y) = grey_of_luma(0.2);
  const EqualErrorFraction f = equal_error_fraction(uniform, ref, ImageF(W, H, 2.f), 0);
  EXPECT_NEAR(f.flat, 1.0, 1e-12);
  EXPECT_NEAR(f.oracle, 1.0 / 16.0, 1e-9);
  // A 3x3 window spreads the block's error over a 6x6 ring of lower values: the oracle's
  // estimate rises (the error looks less concentrated), but stays well under 1.
  const double spread = equal_error_fraction(uniform, ref, ImageF(W, H, 2.f), 1).oracle;
  EXPECT_GT(spread, 1.0 / 16.0);
  EXPECT_LT(spread, 36.0 / 256.0 + 1e-9);
}

// The closed form against a direct search: three pixels with their own weights and errors, the
// counts (n1, n2, n3) searched on a grid for the least weighted MSE at one sample per pixel on
// average; that least MSE falls as 1 / M, so the budget that matches the uniform render's is
// known from it, as a fraction of the uniform render's samples.
TEST(EqualErrorFraction, MatchesABruteForceSearch) {
  const double weight[3] = {1.0, 4.0, 0.5}, luma[3] = {0.02, 0.05, 0.2};
  ImageRGB ref(3, 1, vec3(0.f)), uniform(3, 1);
  ImageF weights(3, 1);
  for (int i = 0; i < 3; ++i) {
    uniform.at(i, 0) = grey_of_luma(luma[i]);
    weights.at(i, 0) = float(weight[i]);
  }
  // Squared errors as the metric sees them (display luma of the float render).
  const ImageF ya = display_luminance(uniform);
  double v[3], sum_w = 0, uniform_mse = 0;
  for (int i = 0; i < 3; ++i) {
    v[i] = double(ya.pixels[size_t(i)]) * double(ya.pixels[size_t(i)]);
    sum_w += weight[i];
    uniform_mse += weight[i] * v[i];
  }
  uniform_mse /= sum_w;
  const double u = 16.0;  // any: it cancels
  double best = INFINITY;
  const int steps = 1200;
  for (int a = 1; a < steps; ++a)
    for (int b = 1; a + b < steps; ++b) {
      const double n[3] = {3.0 * a / steps, 3.0 * b / steps, 3.0 * (steps - a - b) / steps};
      double mse = 0;
      for (int i = 0; i < 3; ++i) mse += weight[i] * v[i] * u / n[i];
      best = std::min(best, mse / sum_w);
    }
  const double budget = best / uniform_mse;  // samples per pixel that match, at M = 1 -> best
  const EqualErrorFraction f = equal_error_fraction(uniform, ref, weights, 0);
  EXPECT_NEAR(f.oracle, budget / u, 1e-4);
  const double s = 1.0 + 2.0 + std::sqrt(0.5);
  EXPECT_NEAR(f.flat, s * s / (3.0 * 5.5), 1e-7);
}

// Cauchy-Schwarz: never above 1, and 1 when the weights and errors are the same everywhere.
TEST(EqualErrorFraction, AtMostOneAndOneWhenFlat) {
  const int W = 24, H = 18;
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  ImageRGB ref(W, H), uniform(W, H);
  ImageF weights(W, H);
  for (size_t i = 0; i < ref.pixels.size(); ++i) {
    ref.pixels[i] = vec3(u(rng), u(rng), u(rng));
    uniform.pixels[i] = vec3(u(rng), u(rng), u(rng));
    weights.pixels[i] = u(rng);
  }
  for (int r : {0, 1, 3}) {
    const EqualErrorFraction f = equal_error_fraction(uniform, ref, weights, r);
    EXPECT_GT(f.flat, 0.0);
    EXPECT_LE(f.flat, 1.0 + 1e-12);
    EXPECT_GT(f.oracle, 0.0);
    EXPECT_LE(f.oracle, 1.0 + 1e-12);
  }
  const EqualErrorFraction flat =
      equal_error_fraction(ImageRGB(W, H, vec3(0.3f)), ImageRGB(W, H, vec3(0.1f)), ImageF(W, H, 0.7f));
  EXPECT_NEAR(flat.flat, 1.0, 1e-12);
  EXPECT_NEAR(flat.oracle, 1.0, 1e-9);
}

TEST(EqualErrorFraction, RejectsBadInput) {
  const ImageRGB a(8, 8, vec3(0.5f)), b(8, 9, vec3(0.5f));
  EXPECT_THROW(equal_error_fraction(a, b, ImageF(8, 8, 1.f)), std::invalid_argument);
  EXPECT_THROW(equal_error_fraction(a, a, ImageF(8, 9, 1.f)), std::invalid_argument);
  EXPECT_THROW(equal_error_fraction(a, a, ImageF(8, 8, 0.f)), std::invalid_argument);
  EXPECT_THROW(equal_error_fraction(a, a, ImageF(8, 8, 1.f), -1), std::invalid_argument);
  ImageF nan_weight(8, 8, 1.f);
  nan_weight.at(3, 3) = std::nanf("");
  EXPECT_THROW(equal_error_fraction(a, a, nan_weight), std::invalid_argument);
  // An exact uniform render has nothing to match; a non-finite one cannot be judged.
  EXPECT_TRUE(std::isnan(equal_error_fraction(a, a, ImageF(8, 8, 1.f)).oracle));
  ImageRGB nan = a;
  nan.at(1, 1).y = std::nanf("");
  const EqualErrorFraction f = equal_error_fraction(nan, a, ImageF(8, 8, 1.f));
  EXPECT_TRUE(std::isnan(f.oracle));
  EXPECT_NEAR(f.flat, 1.0, 1e-12);
}

}  // namespace
}  // namespace sel

namespace sel {
namespace {

// The most salient quarter of 4x2 pixels is the two highest weights; at the boundary a tie goes
// to the lower row-major index, so the set does not depend on the sort.
TEST(MostSalientPixels, HighestWeightsTiesToTheLowerIndex) {
  ImageF w(4, 2, 0.f);
  w.pixels = {0.5f, 1.f, 0.2f, 0.5f, 0.f, 0.5f, 0.9f, 0.f};
  EXPECT_EQ(most_salient_pixels(w), (std::vector<size_t>{1, 6}));
  // 3 of 8: 1, 6 and the first of the three 0.5s.
  EXPECT_EQ(most_salient_pixels(w, 3.0 / 8.0), (std::vector<size_t>{0, 1, 6}));
  EXPECT_EQ(most_salient_pixels(w, 5.0 / 8.0), (std::vector<size_t>{0, 1, 3, 5, 6}));
  // Flat weights: the first pixels. The whole image: every pixel, in order.
  EXPECT_EQ(most_salient_pixels(ImageF(4, 2, 1.f)), (std::vector<size_t>{0, 1}));
  EXPECT_EQ(most_salient_pixels(w, 1.0).size(), 8u);
  // ceil(fraction x N), at least one pixel; 0.1 x 30 is 3 (not 4 from its rounding in double).
  EXPECT_EQ(most_salient_pixels(ImageF(10, 3, 1.f), 0.1).size(), 3u);
  EXPECT_EQ(most_salient_pixels(ImageF(10, 3, 1.f), 0.11).size(), 4u);
  EXPECT_EQ(most_salient_pixels(ImageF(4, 2, 1.f), 0.01).size(), 1u);
}

// The error over the most salient quarter, by hand: the two most salient pixels of 4x2 are off
// by 0.1 and 0.3 in display luma, the rest by 0.5, which the quarter ignores.
TEST(SalientRmse, ErrorOverTheMostSalientQuarterByHand) {
  const int W = 4, H = 2;
  ImageF w(W, H, 0.1f);
  w.at(2, 0) = 0.8f;
  w.at(1, 1) = 0.6f;
  const ImageRGB ref(W, H, grey_of_luma(0.2));
  ImageRGB a(W, H, grey_of_luma(0.7));
  a.at(2, 0) = grey_of_luma(0.3);
  a.at(1, 1) = grey_of_luma(0.5);
  EXPECT_NEAR(salient_rmse(a, ref, w), std::sqrt((0.1 * 0.1 + 0.3 * 0.3) / 2.0), 1e-6);
  // Over every pixel it is the plain RMSE of display luma.
  EXPECT_NEAR(salient_rmse(a, ref, w, 1.0),
              std::sqrt((0.1 * 0.1 + 0.3 * 0.3 + 6 * 0.5 * 0.5) / 8.0), 1e-6);
  EXPECT_EQ(salient_rmse(ref, ref, w), 0.0);
  // Only the order of the weights counts, not their size.
  ImageF scaled = w;
  for (float& v : scaled.pixels) v = v * v * 7.f;
  EXPECT_EQ(salient_rmse(a, ref, scaled), salient_rmse(a, ref, w));
}

TEST(SalientRmse, RejectsBadInput) {
  const ImageRGB a(8, 8, vec3(0.5f)), b(8, 9, vec3(0.5f));
  EXPECT_THROW(salient_rmse(a, b, ImageF(8, 8, 1.f)), std::invalid_argument);
  EXPECT_THROW(salient_rmse(a, a, ImageF(8, 9, 1.f)), std::invalid_argument);
  EXPECT_THROW(salient_rmse(a, a, ImageF(8, 8, 0.f)), std::invalid_argument);
  for (double f : {0.0, -0.25, 1.5, double(std::nanf(""))})
    EXPECT_THROW(salient_rmse(a, a, ImageF(8, 8, 1.f), f), std::invalid_argument) << f;
  ImageF negative(8, 8, 1.f);
  negative.at(2, 2) = -1.f;
  EXPECT_THROW(salient_rmse(a, a, negative), std::invalid_argument);
  ImageRGB nan = a;
  nan.at(1, 1).y = std::nanf("");
  EXPECT_TRUE(std::isnan(salient_rmse(nan, a, ImageF(8, 8, 1.f))));
}

}  // namespace
}  // namespace sel
