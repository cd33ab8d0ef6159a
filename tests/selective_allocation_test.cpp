// Samples per pixel from a saliency map: the paper's mapping, the budget mode, the fixed-pixel
// mask, smoothing and the cap on neighbouring jumps; the noise-aware top-up and its variance
// estimate (render --adaptive).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <stdexcept>
#include <vector>

#include "selective/allocation.h"

namespace sel::selective {
namespace {

// A smooth blob plus a deterministic hash texture: values all over [0, 1].
ImageF test_map(int w, int h) {
  ImageF m(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float dx = (x - 0.3f * w) / w, dy = (y - 0.6f * h) / h;
      uint32_t k = uint32_t(x) * 73856093u ^ uint32_t(y) * 19349663u;  // unsigned: no overflow UB
      k = (k ^ (k >> 13)) * 0x5bd1e995u;
      const float noise = float(k >> 8) / float(1 << 24);
      m.at(x, y) = std::clamp(0.7f * std::exp(-8.f * (dx * dx + dy * dy)) + 0.3f * noise, 0.f, 1.f);
    }
  return m;
}

uint64_t total(const ImageU8& n) {
  return std::accumulate(n.pixels.begin(), n.pixels.end(), uint64_t(0));
}

TEST(Allocation, PaperMappingByHand) {
  ImageF m(5, 1);
  m.pixels = {0.f, 1.f, 0.5f, 0.2f, NAN};
  const ImageU8 n = allocate(m, {});
  // 1 + round(S * 15): 1, 16, 1 + 8 (7.5 rounds up), 1 + 3, NaN as 0.
  EXPECT_EQ(n.pixels, (std::vector<uint8_t>{1, 16, 9, 4, 1}));
}

// The square-root curve: the paper's mapping of sqrt(S), and a budget that puts fewer samples
// on the peak and more on the middle than the linear curve at the same total.
TEST(Allocation, SquareRootCurve) {
  ImageF m(5, 1);
  m.pixels = {0.f, 1.f, 0.25f, 0.04f, 0.5f};
  AllocationOptions o;
  o.curve = AllocationOptions::Curve::kSqrt;
  // 1 + round(sqrt(S) * 15): 1, 16, 1 + round(7.5) = 9, 1 + 3, 1 + round(10.61) = 12.
  EXPECT_EQ(allocate(m, o).pixels, (std::vector<uint8_t>{1, 16, 9, 4, 12}));
  const ImageF big = test_map(64, 48);
  AllocationOptions lin;
  lin.mean_spp = 4.f;
  AllocationOptions sq = lin;
  sq.curve = AllocationOptions::Curve::kSqrt;
  const ImageU8 a = allocate(big, lin), b = allocate(big, sq);
  EXPECT_EQ(total(a), total(b));
  const size_t peak = size_t(std::max_element(big.pixels.begin(), big.pixels.end()) - big.pixels.begin());
  EXPECT_LE(b.pixels[peak], a.pixels[peak]);
  const uint8_t most_a = *std::max_element(a.pixels.begin(), a.pixels.end());
  const uint8_t most_b = *std::max_element(b.pixels.begin(), b.pixels.end());
  EXPECT_LE(most_b, most_a);
}

TEST(Allocation, MinAndMaxRespectedAndMonotone) {
  const ImageF m = test_map(64, 48);
  for (const auto& [lo, hi] : {std::pair{1, 16}, std::pair{2, 8}, std::pair{4, 4}, std::pair{1, 255}}) {
    AllocationOptions o;
    o.min_spp = lo;
    o.max_spp = hi;
    const ImageU8 n = allocate(m, o);
    std::vector<size_t> order(m.pixels.size());
    std::iota(order.begin(), order.end(), size_t(0));
    std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return m.pixels[a] < m.pixels[b]; });
    for (size_t k = 0; k < order.size(); ++k) {
      ASSERT_GE(n.pixels[order[k]], lo);
      ASSERT_LE(n.pixels[order[k]], hi);
      if (k > 0) {
        ASSERT_GE(n.pixels[order[k]], n.pixels[order[k - 1]]) << "not monotone";
      }
    }
  }
}

TEST(Allocation, BudgetReachesItsTarget) {
  const ImageF m = test_map(120, 90);
  const double pixels = double(m.pixels.size());
  for (float mean : {1.f, 1.5f, 3.f, 4.f, 8.f, 12.5f, 16.f}) {
    AllocationOptions o;
    o.mean_spp = mean;
    AllocationStats st;
    const ImageU8 n = allocate(m, o, {}, &st);
    EXPECT_NEAR(double(total(n)), mean * pixels, 0.005 * mean * pixels) << mean;
    EXPECT_EQ(st.total, total(n));
    EXPECT_NEAR(st.mean, double(total(n)) / pixels, 1e-12);
    for (size_t i = 0; i < n.pixels.size(); ++i) {
      ASSERT_GE(n.pixels[i], 1);
      ASSERT_LE(n.pixels[i], 16);
      for (size_t j : {size_t(0), n.pixels.size() / 2})  // still monotone in saliency
        if (m.pixels[i] > m.pixels[j]) {
          ASSERT_GE(n.pixels[i], n.pixels[j]);
        }
    }
  }
}

// A budget the map cannot reach by scaling (a black preview has S = 0 everywhere; a single
// salient pixel saturates at the maximum) is spent evenly on the other free pixels, not lost.
TEST(Allocation, BudgetBeyondTheMapLiftsThePixelsEvenly) {
  ImageF black(20, 10, 0.f);
  AllocationOptions o;
  o.mean_spp = 6.f;
  AllocationStats st;
  ImageU8 n = allocate(black, o, {}, &st);
  EXPECT_NEAR(st.mean, 6.0, 1e-9);
  EXPECT_GT(st.lift, 0.0);
  for (uint8_t c : n.pixels) EXPECT_TRUE(c == 6) << int(c);  // 1 + 5/15 of the range, exactly
  ImageF one = black;
  one.at(3, 3) = 0.01f;
  n = allocate(one, o, {}, &st);
  EXPECT_EQ(n.at(3, 3), 16);
  EXPECT_NEAR(st.mean, 6.0, 0.005 * 6.0);
  int lo = 255, hi = 0;  // the other pixels: all alike, within the integer rounding
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 20; ++x)
      if (x != 3 || y != 3) lo = std::min(lo, int(n.at(x, y))), hi = std::max(hi, int(n.at(x, y)));
  EXPECT_LE(hi - lo, 1);
  EXPECT_GE(lo, 5);
  // A map that reaches the budget by itself is not lifted.
  ImageF ramp(20, 10);
  for (size_t i = 0; i < ramp.pixels.size(); ++i) ramp.pixels[i] = float(i) / 200.f;
  allocate(ramp, o, {}, &st);
  EXPECT_EQ(st.lift, 0.0);
}

TEST(Allocation, FixedPixelsGetTheMinimum) {
  const ImageF m(8, 8, 1.f);
  std::vector<uint8_t> fixed(64, 0);
  for (int i = 0; i < 64; i += 3) fixed[size_t(i)] = 1;
  AllocationStats st;
  const ImageU8 n = allocate(m, {}, fixed, &st);
  for (size_t i = 0; i < 64; ++i) EXPECT_EQ(n.pixels[i], fixed[i] ? 1 : 16) << i;
  EXPECT_EQ(st.fixed, 22u);
  // A budget the free pixels cannot reach gives them the maximum.
  AllocationOptions o;
  o.mean_spp = 16.f;
  const ImageU8 b = allocate(m, o, fixed);
  for (size_t i = 0; i < 64; ++i) EXPECT_EQ(b.pixels[i], fixed[i] ? 1 : 16) << i;
}

TEST(Allocation, JumpCapOnlyRaisesAndBoundsNeighbours) {
  // A bright square on a black map: 1 outside, 16 inside.
  ImageF m(40, 30, 0.f);
  for (int y = 10; y < 20; ++y)
    for (int x = 15; x < 25; ++x) m.at(x, y) = 1.f;
  const ImageU8 plain = allocate(m, {});
  for (int jump : {1, 3, 5}) {
    AllocationOptions o;
    o.max_jump = jump;
    AllocationStats st;
    const ImageU8 n = allocate(m, o, {}, &st);
    EXPECT_GT(st.raised, 0u);
    for (int y = 0; y < 30; ++y)
      for (int x = 0; x < 40; ++x) {
        ASSERT_GE(n.at(x, y), plain.at(x, y));
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int u = x + dx, v = y + dy;
            if (u < 0 || v < 0 || u >= 40 || v >= 30) continue;
            ASSERT_LE(std::abs(int(n.at(x, y)) - int(n.at(u, v))), jump);
          }
      }
    // Exactly the envelope: 2 pixels out from the square's edge (chessboard), 16 - 2 jump.
    EXPECT_EQ(n.at(12, 15), std::max(1, 16 - 3 * jump));
  }
  // With a budget, the cap is part of what is counted.
  AllocationOptions o;
  o.max_jump = 2;
  o.mean_spp = 4.f;
  const ImageU8 b = allocate(m, o);
  EXPECT_NEAR(double(total(b)), 4.0 * 1200, 0.005 * 4.0 * 1200);
}

TEST(Allocation, SmoothingSoftensSteps) {
  ImageF m(40, 10, 0.f);
  for (int y = 0; y < 10; ++y)
    for (int x = 20; x < 40; ++x) m.at(x, y) = 1.f;
  AllocationOptions o;
  o.smooth = 3.f;
  const ImageU8 n = allocate(m, o);
  int worst = 0;
  for (int x = 1; x < 40; ++x) worst = std::max(worst, std::abs(int(n.at(x, 5)) - int(n.at(x - 1, 5))));
  EXPECT_LE(worst, 3);  // without smoothing the step is 15
  EXPECT_EQ(n.at(0, 5), 1);
  EXPECT_EQ(n.at(39, 5), 16);
  // A constant map stays constant.
  const ImageU8 c = allocate(ImageF(20, 20, 0.4f), o);
  for (uint8_t v : c.pixels) EXPECT_EQ(v, 1 + 6);  // 1 + round(0.4 * 15)
}

TEST(Allocation, StretchGivesThePeakTheMaximum) {
  ImageF m(3, 1);
  m.pixels = {0.5f, 0.25f, 0.f};
  AllocationOptions o;
  o.stretch = true;
  EXPECT_EQ(allocate(m, o).pixels, (std::vector<uint8_t>{16, 9, 1}));  // 1 + round(0.5 * 15)
  // A map of noise (peak under 0.05) is not stretched.
  m.pixels = {0.04f, 0.02f, 0.f};
  EXPECT_EQ(allocate(m, o).pixels, (std::vector<uint8_t>{2, 1, 1}));  // 1 + round(0.6), ...
}

TEST(Allocation, BadOptionsAreRejected) {
  const ImageF m(4, 4, 0.5f);
  auto bad = [&](AllocationOptions o) { EXPECT_THROW(allocate(m, o), std::invalid_argument); };
  AllocationOptions o;
  o.min_spp = 0;
  bad(o);
  o = {};
  o.max_spp = 256;
  bad(o);
  o = {};
  o.min_spp = 8;
  o.max_spp = 4;
  bad(o);
  o = {};
  o.mean_spp = 40.f;  // above max 16
  bad(o);
  o = {};
  o.mean_spp = 0.5f;  // below min 1
  bad(o);
  o = {};
  o.smooth = -1.f;
  bad(o);
  o = {};
  o.max_jump = -2;
  bad(o);
  EXPECT_THROW(allocate(m, {}, std::vector<uint8_t>(3, 0)), std::invalid_argument);
}

// --- the noise-aware top-up: pooled_sample_variance and allocate_top_up ---

// Two independent half estimates of a pixel whose samples have variance s2, with na and nb
// samples: Gaussian noise of variance s2 / na and s2 / nb around the same value.
TEST(PooledVariance, RecoversTheSampleVarianceFromUnequalHalves) {
  const int w = 64, h = 64;
  ImageF a(w, h), b(w, h);
  ImageU8 na(w, h, 3), nb(w, h, 1);
  std::mt19937 rng(7);
  const float s2 = 0.04f;
  std::normal_distribution<float> ga(0.f, std::sqrt(s2 / 3.f)), gb(0.f, std::sqrt(s2 / 1.f));
  for (size_t i = 0; i < a.size(); ++i) {
    a.pixels[i] = 0.5f + ga(rng);
    b.pixels[i] = 0.5f + gb(rng);
  }
  PoolStats st;
  const ImageF v = pooled_sample_variance(a, b, na, nb, 3.f, &st);
  // Each pair's e / s2 is chi-square with one degree of freedom: D = E[t^2] = 3, with a
  // standard error of sqrt(96 / 4096) = 0.15, so the local scale gets (almost) no trust.
  EXPECT_NEAR(st.dispersion, 3.0, 0.5);
  EXPECT_LT(st.trust, 0.25);
  // The wide scale pools about 4 pi 24^2 pairs (clipped by the image): the image mean is
  // within a few percent; a formula with (na + nb) or na nb in the wrong place is off by 1.3x.
  double mean = 0;
  for (float x : v.pixels) mean += x;
  mean /= double(v.size());
  EXPECT_NEAR(mean, s2, 0.06 * s2);
  EXPECT_NEAR(v.at(32, 32), s2, 0.25 * s2);
}

TEST(PooledVariance, ASmoothFieldIsTheWideEstimateAndGapsTakeIt) {
  // A row of 200: pairs with s2 = 0.01 on the left (x < 100) and 0.09 on the right, except for
  // a gap without pairs at 140..159. Halves of one sample differing by d give d^2 / 2. Each
  // pair equals its neighbourhood (D about 1, under the 3 of pure noise): no local trust.
  const int w = 200, h = 1;
  ImageF a(w, h, 0.f), b(w, h, 0.f);
  ImageU8 na(w, h, 1), nb(w, h, 1);
  for (int x = 0; x < w; ++x) a.at(x, 0) = std::sqrt(2.f * (x < 100 ? 0.01f : 0.09f));
  for (int x = 140; x < 160; ++x) nb.at(x, 0) = 0;
  a.at(60, 0) = NAN;  // a NaN half is no pair, not a NaN estimate
  PoolStats st;
  const ImageF v = pooled_sample_variance(a, b, na, nb, 1.f, &st);
  EXPECT_LT(st.dispersion, 3.0);
  EXPECT_EQ(st.trust, 0.0);
  for (float x : v.pixels) EXPECT_TRUE(std::isfinite(x));
  // Farther than the wide kernel's reach (3 x 8 px) from the edge: the value itself.
  EXPECT_NEAR(v.at(30, 0), 0.01f, 1e-5f);
  EXPECT_NEAR(v.at(60, 0), 0.01f, 1e-5f);
  EXPECT_NEAR(v.at(125, 0), 0.09f, 1e-5f);
  // Inside the gap only the right side's pairs are within reach.
  EXPECT_NEAR(v.at(150, 0), 0.09f, 1e-4f);
  // At the edge the two sides mix, monotonically.
  for (int x = 90; x < 110; ++x) EXPECT_LE(v.at(x, 0), v.at(x + 1, 0) + 1e-6f) << x;
  EXPECT_GT(v.at(100, 0), 0.02f);
  EXPECT_LT(v.at(99, 0), 0.08f);
  // No pair anywhere: nothing to say, zeros.
  const ImageF none = pooled_sample_variance(a, b, na, ImageU8(w, h, 0), 1.f, &st);
  for (float x : none.pixels) EXPECT_EQ(x, 0.f);
  EXPECT_EQ(st.trust, 0.0);
  EXPECT_THROW(pooled_sample_variance(a, b, na, ImageU8(w, 2), 1.f), std::invalid_argument);
  EXPECT_THROW(pooled_sample_variance(a, b, na, nb, 0.f), std::invalid_argument);
}

TEST(PooledVariance, PairsMoreDispersedThanNoiseEarnTheLocalScale) {
  // A comb: every k-th pixel's pair says k m, the others 0, so the wide estimate (sigma 8,
  // far wider than the period) is m everywhere and e / wide is k on a fraction 1/k of the
  // pairs: D = k. With k = 4, trust = 1.5 (4 - 3) / (4 - 1) = 0.5; with k = 10 it is 1.17,
  // clamped to 1.
  const int w = 400, h = 1;
  const float m = 0.01f;
  for (const int k : {4, 10}) {
    ImageF a(w, h, 0.f), b(w, h, 0.f);
    const ImageU8 na(w, h, 1), nb(w, h, 1);
    for (int x = 0; x < w; x += k) a.at(x, 0) = std::sqrt(2.f * float(k) * m);
    PoolStats st;
    const ImageF v = pooled_sample_variance(a, b, na, nb, 1.f, &st);
    const double expected_trust = std::min(1.0, 1.5 * (k - 3.0) / (k - 1.0));
    EXPECT_NEAR(st.dispersion, double(k), 0.04 * k) << k;  // the borders and the 3-sigma cut
    EXPECT_NEAR(st.trust, expected_trust, 0.01) << k;
    // At a tooth in the middle: wide m, local k m / sum of the sigma-1 taps (2.5066 within
    // radius 3; the next tooth is 4 px away, weight e^-8).
    const int x = 200;
    const double local = k * m / 2.5066, expected = m + expected_trust * (local - m);
    EXPECT_NEAR(v.at(x, 0), expected, 0.03 * expected) << k;
    EXPECT_GT(v.at(x, 0), 1.2f * v.at(x + 2, 0)) << k;
  }
}

double weighted_mse(const ImageF& w, const ImageF& v, const ImageU8& n) {
  double e = 0;
  for (size_t i = 0; i < w.size(); ++i) e += double(w.pixels[i]) * v.pixels[i] / n.pixels[i];
  return e;
}

TEST(TopUp, SamplesGoWhereSqrtOfWeightTimesVarianceSays) {
  // Two halves, equal weights, variance 4x on the right: Lagrange's n ~ sqrt(w v) gives the
  // right twice the samples of the left.
  const int w = 20, h = 10;
  ImageF weights(w, h, 0.5f), variance(w, h, 0.01f);
  for (int y = 0; y < h; ++y)
    for (int x = w / 2; x < w; ++x) variance.at(x, y) = 0.04f;
  const ImageU8 already(w, h, 1);
  AllocationStats st;
  const ImageU8 extra = allocate_top_up(weights, variance, already, {}, 5 * w * h, 64, &st);
  EXPECT_EQ(st.total, uint64_t(5 * w * h));
  EXPECT_EQ(total(extra), uint64_t(5 * w * h));
  // Totals 1 + extra: 4 on the left, 8 on the right (mean 6).
  EXPECT_EQ(extra.at(0, 0) + 1, 4);
  EXPECT_EQ(extra.at(w - 1, h - 1) + 1, 8);
}

TEST(TopUp, NearTheIntegerOptimumOfABruteForceSearch) {
  // Four pixels, already 1, 2, 1, 3; every way of adding 6 samples (at most 10 each) tried.
  ImageF weights(4, 1), variance(4, 1);
  weights.pixels = {1.f, 0.2f, 0.6f, 0.9f};
  variance.pixels = {0.3f, 1.5f, 0.05f, 2.f};
  ImageU8 already(4, 1);
  already.pixels = {1, 2, 1, 3};
  double best = 1e30;
  for (int a = 0; a <= 6; ++a)
    for (int b = 0; a + b <= 6; ++b)
      for (int c = 0; a + b + c <= 6; ++c) {
        ImageU8 n(4, 1);
        n.pixels = {uint8_t(1 + a), uint8_t(2 + b), uint8_t(1 + c), uint8_t(3 + 6 - a - b - c)};
        best = std::min(best, weighted_mse(weights, variance, n));
      }
  const ImageU8 extra = allocate_top_up(weights, variance, already, {}, 6, 10);
  ImageU8 n(4, 1);
  for (size_t i = 0; i < 4; ++i) n.pixels[i] = uint8_t(already.pixels[i] + extra.pixels[i]);
  EXPECT_EQ(total(extra), 6u);
  EXPECT_LE(weighted_mse(weights, variance, n), 1.05 * best);
  // Never below what a pixel already has: the top-up only adds.
  for (int i = 0; i < 4; ++i) EXPECT_GE(n.pixels[size_t(i)], already.pixels[size_t(i)]);
}

TEST(TopUp, HeldPixelsCapsAndTheEvenLift) {
  const int w = 6, h = 1;
  ImageF weights(w, h, 1.f), variance(w, h, 0.f);
  variance.pixels = {0.1f, 0.1f, 0.f, 0.f, 0.1f, NAN};
  ImageU8 already(w, h, 2);
  already.at(4, 0) = 8;                   // at the cap
  std::vector<uint8_t> fixed(w, 0);
  fixed[1] = 1;                           // held: background or an emitter
  // Pixel 0 can take 6 more; the other 8 lift pixels 2, 3 and 5 (no variance, or NaN) evenly.
  AllocationStats st;
  ImageU8 extra = allocate_top_up(weights, variance, already, fixed, 14, 8, &st);
  EXPECT_EQ(extra.pixels, (std::vector<uint8_t>{6, 0, 3, 3, 0, 2}) );  // ties by index
  EXPECT_EQ(st.total, 14u);
  // More than every free pixel can take: each at the cap, the rest not spent.
  extra = allocate_top_up(weights, variance, already, fixed, 1000, 8, &st);
  EXPECT_EQ(extra.pixels, (std::vector<uint8_t>{6, 0, 6, 6, 0, 6}));
  EXPECT_EQ(st.total, 24u);
  // Nothing to spend.
  extra = allocate_top_up(weights, variance, already, fixed, 0, 8, &st);
  EXPECT_EQ(st.total, 0u);
  EXPECT_THROW(allocate_top_up(weights, variance, already, fixed, 4, 0), std::invalid_argument);
  EXPECT_THROW(allocate_top_up(weights, ImageF(2, 2), already, fixed, 4, 8), std::invalid_argument);
}

}  // namespace
}  // namespace sel::selective
