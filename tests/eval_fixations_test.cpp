// The fixation metrics against values worked out by hand on maps of a few pixels, their known
// properties, the CSV reader's messages, and (when ../shared holds OSIE) the centre and humans
// baselines on real fixations.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "eval/fixations.h"

namespace sel {
namespace {

namespace fs = std::filesystem;

ImageD row(std::vector<double> v) {
  ImageD m(int(v.size()), 1);
  m.pixels = std::move(v);
  return m;
}

// ---- metrics against hand-computed values ----------------------------------------------------

// Thresholds at the fixated values 0.8 and 0.4: (fp, tp) = (0, 1/2), (1/3, 1); trapezoids from
// (0,0) to (1,1) give 0 + (1/3)(1/2 + 1)/2 + (2/3)(1) = 11/12 (the Mann-Whitney AUC is 5/6: Judd's
// curve joins its few points with straight lines).
TEST(FixationMetrics, AucJuddByHand) {
  const ImageD m = row({0.1, 0.4, 0.5, 0.8, 0.2});
  EXPECT_NEAR(auc_judd(m, {1, 3}, 7), 11.0 / 12.0, 1e-12);
  // All fixated values above every other pixel: 1; all below: the curve's last segment only.
  EXPECT_NEAR(auc_judd(row({0.1, 0.2, 0.9, 0.8}), {2, 3}, 7), 1.0, 1e-12);
  // Thresholds 0.2 and 0.1: (fp, tp) = (1, 1/2), (1, 1): only the segment from (0,0) to (1, 1/2).
  EXPECT_NEAR(auc_judd(row({0.1, 0.2, 0.9, 0.8}), {0, 1}, 7), 0.25, 1e-12);
  EXPECT_TRUE(std::isnan(auc_judd(m, {}, 7)));
}

// The fast count (a table, then a few steps) against the definition on a larger map: sort, and
// count the pixels at or above each fixated value. Values 1/2000 apart, far above the jitter.
TEST(FixationMetrics, AucJuddMatchesTheDefinition) {
  std::mt19937 rng(8);
  ImageD m(50, 40);
  for (size_t i = 0; i < m.size(); ++i) m.pixels[i] = double(i) / double(m.size());
  std::shuffle(m.pixels.begin(), m.pixels.end(), rng);
  std::vector<uint32_t> fixated;
  for (uint32_t i = 0; i < m.size(); ++i)
    if (rng() % 9 == 0 && m.pixels[i] > 0.3) fixated.push_back(i);
  std::vector<double> all = m.pixels, th;
  for (uint32_t p : fixated) th.push_back(m.pixels[p]);
  std::sort(all.begin(), all.end());
  std::sort(th.rbegin(), th.rend());
  const double n = double(th.size()), total = double(all.size());
  double area = 0, x0 = 0, y0 = 0;
  for (size_t i = 0; i <= th.size(); ++i) {
    double x1 = 1, y1 = 1;
    if (i < th.size()) {
      const double above =
          total - double(std::lower_bound(all.begin(), all.end(), th[i]) - all.begin());
      y1 = double(i + 1) / n;
      x1 = (above - double(i + 1)) / (total - n);
    }
    area += (x1 - x0) * (y1 + y0) / 2;
    x0 = x1;
    y0 = y1;
  }
  EXPECT_NEAR(auc_judd(m, fixated, 1), area, 1e-12);
}

// Scaled map (min-max, + 1e-12) 0, 0.15, 0.35, 0.62, 1; positives 1 and 0.35, negatives 0.15 and
// 0.62 (k = 2: every split takes both). Thresholds 0.9 .. 0 give (fp, tp) = (0, 1/2) to 0.7,
// (1/2, 1/2) to 0.4, (1/2, 1) to 0.2, (1, 1): area 1/4 + 1/2 = 3/4.
TEST(FixationMetrics, ShuffledAucByHand) {
  const ImageD m = row({0.0, 0.15, 0.35, 0.62, 1.0});
  EXPECT_NEAR(shuffled_auc(m, {4, 2}, {1, 3}, 20, 3), 0.75, 1e-12);
  // Negatives that are the positives' own values: the diagonal.
  EXPECT_NEAR(shuffled_auc(m, {4, 2}, {4, 2}, 5, 3), 0.5, 1e-12);
  // Thresholds in steps of 0.1, not at every value: 0.18 and 0.12 fall in one step, so a
  // positive just above a negative does not count.
  EXPECT_NEAR(shuffled_auc(row({0.0, 0.18, 0.12, 1.0}), {1}, {2}, 1, 3), 0.5, 1e-12);
  EXPECT_TRUE(std::isnan(shuffled_auc(m, {4, 2}, {}, 20, 3)));
}

// mean 2.5, std (ddof 1) sqrt(5/3): (3 - 2.5 + 4 - 2.5) / 2 / sqrt(5/3) = 0.7745967.
// With ddof 0 it would be 0.894.
TEST(FixationMetrics, NssByHand) {
  const ImageD m = row({1, 2, 3, 4});
  EXPECT_NEAR(nss(m, {2, 3}), 1.0 / std::sqrt(5.0 / 3.0), 1e-9);
  EXPECT_NEAR(nss(m, {3}), 1.5 / std::sqrt(5.0 / 3.0), 1e-9);
  EXPECT_NEAR(nss(m, {0, 3}), 0.0, 1e-12);
}

// Deviations (-1.5, -0.5, 0.5, 1.5) and (-1.5, 0.5, -0.5, 1.5): 4 / 5.
TEST(FixationMetrics, CcByHand) {
  EXPECT_NEAR(cc(row({1, 2, 3, 4}), row({1, 3, 2, 4})), 0.8, 1e-12);
  EXPECT_NEAR(cc(row({1, 2, 3, 4}), row({8, 6, 4, 2})), -1.0, 1e-12);
  EXPECT_THROW(cc(row({1, 2}), row({1, 2, 3})), std::invalid_argument);
}

// s = (1/4, 1/2, 1/4), g = (3/4, 1/4, 0): 3/4 ln 3 + 1/4 ln(1/2) = 0.6506721. KL of the map from
// the density (the reverse would be large: g is 0 where s is not).
TEST(FixationMetrics, KlByHand) {
  EXPECT_NEAR(kl_divergence(row({1, 2, 1}), row({3, 1, 0})),
              0.75 * std::log(3.0) + 0.25 * std::log(0.5), 1e-12);
  EXPECT_GT(kl_divergence(row({3, 1, 0}), row({1, 2, 1})), 5);
}

// The map (0, 1, 3) scaled to (0, 1/3, 1), then to sum 1: (0, 1/4, 3/4); the density (1, 1, 2)
// to (1/4, 1/4, 1/2): minimum 0 + 1/4 + 1/2.
TEST(FixationMetrics, SimByHand) {
  EXPECT_NEAR(similarity(row({0, 1, 3}), row({1, 1, 2})), 0.75, 1e-9);
  // The min-max scaling: a map offset by a constant gives the same SIM.
  EXPECT_NEAR(similarity(row({5, 6, 8}), row({1, 1, 2})), 0.75, 1e-9);
}

TEST(FixationMetrics, ConcentrationByHand) {
  EXPECT_NEAR(concentration(row({1, 0, 0, 0})), 0.25, 1e-12);
  EXPECT_NEAR(concentration(row({1, 4})), 9.0 / 10.0, 1e-12);
  EXPECT_NEAR(concentration(row({2, 2, 2})), 1.0, 1e-12);
}

// Two pixels, map (0, 1): n = (1, 7) for mean 4. Weights (1, 1): (1/4) / ((1 + 1/7) / 2) = 7/16;
// weights on the second pixel only: (1/4) / (1/7) = 7/4.
TEST(FixationMetrics, GainByHand) {
  EXPECT_NEAR(allocation_gain(row({0, 1}), row({1, 1}), GainMapping::kLinear), 7.0 / 16.0, 1e-9);
  EXPECT_NEAR(allocation_gain(row({0, 1}), row({0, 1}), GainMapping::kLinear), 7.0 / 4.0, 1e-9);
  // (0, 0.25, 1): linear n = (1, 1 + 1.8, 1 + 7.2) (3 + 1.25 k = 12); square root x = (0, 0.5, 1),
  // n = (1, 4, 7) (3 + 1.5 k = 12), weights 1: (1/4) / ((1 + 1/4 + 1/7) / 3) = 7/13.
  EXPECT_NEAR(allocation_gain(row({0, 0.25, 1}), row({1, 1, 1}), GainMapping::kLinear),
              0.25 / ((1 + 1 / 2.8 + 1 / 8.2) / 3), 1e-9);
  EXPECT_NEAR(allocation_gain(row({0, 0.25, 1}), row({1, 1, 1}), GainMapping::kSqrt), 7.0 / 13.0,
              1e-9);
  // One salient pixel of 8 cannot take 25 samples: it gets 16, the budget is not reached, and the
  // weight on it sees 4 times less variance.
  EXPECT_NEAR(allocation_gain(row({0, 0, 0, 0, 0, 0, 0, 1}), row({0, 0, 0, 0, 0, 0, 0, 1}),
                              GainMapping::kLinear),
              4.0, 1e-6);
  // The map's scale does not matter (normalised by its maximum).
  EXPECT_NEAR(allocation_gain(row({0, 40}), row({1, 1}), GainMapping::kLinear), 7.0 / 16.0, 1e-9);
}

// The budget solver gives human_gain.py's k: its 100 halvings of [0, 1e6] over every pixel.
TEST(FixationMetrics, AllocationScaleMatchesPlainBisection) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  for (int trial = 0; trial < 12; ++trial) {
    std::vector<double> x(3000);
    const double power = 1 + trial;  // from flat to a few peaks
    for (double& v : x) v = std::pow(u(rng), power);
    if (trial % 3 == 0)
      for (size_t i = 0; i < x.size(); i += 2) x[i] = 0;  // ties at zero
    if (trial == 11) std::fill(x.begin(), x.end(), 0.5);  // one value
    const double top = *std::max_element(x.begin(), x.end());
    for (double& v : x) v /= top + 1e-12;
    for (double mean : {1.5, 4.0, 9.0}) {
      double a = 0, b = 1e6;
      for (int i = 0; i < 100; ++i) {
        const double k = (a + b) / 2;
        double s = 0;
        for (double v : x) s += std::clamp(1 + k * v, 1.0, 16.0);
        (s / double(x.size()) > mean ? b : a) = k;
      }
      EXPECT_NEAR(allocation_scale(x, mean, 1, 16), a, 1e-9 * a) << trial << " " << mean;
    }
  }
}

// ---- density ---------------------------------------------------------------------------------

TEST(FixationDensity, RoundsHalfToEvenAndClamps) {
  const FixationPixels p = fixation_pixels(
      {{0, 0, 2.5, 0.0, 0}, {0, 1, 3.5, 0.0, 0}, {0, 2, 3.4, 0.4, 0}, {0, 3, 99, 99, 0}}, 6, 2);
  EXPECT_EQ(p.pixels, (std::vector<uint32_t>{2, 3, 4, 11}));
  EXPECT_EQ(p.counts, (std::vector<uint32_t>{1, 1, 1, 1}));
  const FixationPixels q = fixation_pixels({{0, 0, 1, 1, 0}, {1, 0, 1.2, 0.9, 0}}, 4, 4);
  EXPECT_EQ(q.pixels, (std::vector<uint32_t>{5}));
  EXPECT_EQ(q.counts, (std::vector<uint32_t>{2}));
  // Scaled from a 8x8 image to 4x4.
  EXPECT_EQ(fixation_pixels({{0, 0, 6, 2, 0}}, 4, 4, 0.5, 0.5).pixels, (std::vector<uint32_t>{7}));
}

// sigma 1: radius int(3.5 + 0.5) = 4, kernel exp(-i^2 / 2) / Z over -4..4; zero outside the
// image (a point in the corner keeps only the inside of its kernel; nothing is renormalised).
// A fixation outside the picture (x >= width or y >= height) is clamped to the edge, as the
// reference scripts do, and fixations_outside counts it and keeps the first for the warning. One
// that only rounds to the edge (x = width - 0.4) is inside.
TEST(FixationDensity, OutsideFixationsAreCountedAndClampedToTheEdge) {
  const std::vector<Fixation> f = {
      {0, 0, 10, 10, 100}, {1, 0, 5680, 12, 100}, {1, 1, 799.6, 599.4, 100}, {2, 0, 3, 600, 100}};
  const OutsideFixations o = fixations_outside(f, 800, 600);
  EXPECT_EQ(o.count, 2u);
  EXPECT_DOUBLE_EQ(o.first.x, 5680);
  EXPECT_DOUBLE_EQ(o.first.y, 12);
  EXPECT_EQ(o.first.subject, 1);
  EXPECT_EQ(fixations_outside(f, 6000, 601).count, 0u);
  const FixationPixels p = fixation_pixels(f, 800, 600);
  EXPECT_EQ(p.fixations, 4u);
  EXPECT_NE(std::find(p.pixels.begin(), p.pixels.end(), uint32_t(12 * 800 + 799)), p.pixels.end());
  EXPECT_NE(std::find(p.pixels.begin(), p.pixels.end(), uint32_t(599 * 800 + 3)), p.pixels.end());
}

TEST(FixationDensity, GaussianLikeScipyConstantMode) {
  double z = 0;
  for (int i = -4; i <= 4; ++i) z += std::exp(-0.5 * i * i);
  FixationPixels p = fixation_pixels({{0, 0, 0, 0, 0}, {0, 1, 10, 6, 0}, {1, 0, 10, 6, 0}}, 16, 12);
  const ImageD bool_density = fixation_density(p, 1.0, false);
  const ImageD count_density = fixation_density(p, 1.0, true);
  EXPECT_NEAR(bool_density.at(0, 0), 1 / (z * z), 1e-15);
  EXPECT_NEAR(bool_density.at(1, 0), std::exp(-0.5) / (z * z), 1e-15);
  EXPECT_NEAR(bool_density.at(10, 6), 1 / (z * z), 1e-15);
  EXPECT_NEAR(count_density.at(10, 6), 2 / (z * z), 1e-15);
  EXPECT_NEAR(bool_density.at(12, 9), std::exp(-0.5 * (4 + 9)) / (z * z), 1e-15);
  EXPECT_EQ(bool_density.at(15, 6), 0.0);  // 5 px away: beyond the radius
  double corner = 0;
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 5; ++x) corner += bool_density.at(x, y);
  double half = 0;
  for (int i = 0; i <= 4; ++i) half += std::exp(-0.5 * i * i) / z;
  EXPECT_NEAR(corner, half * half, 1e-12);
  // sigma 24: radius int(84.5) = 84.
  const ImageD wide = fixation_density(fixation_pixels({{0, 0, 100, 0, 0}}, 200, 1), 24.0, false);
  EXPECT_GT(wide.at(16, 0), 0.0);  // 84 px from the point
  EXPECT_EQ(wide.at(15, 0), 0.0);  // 85 px
}

// ---- properties --------------------------------------------------------------------------------

struct Synthetic {
  std::vector<Fixation> fixations;
  ImageFixations f;
};

// 15 observers with 10 fixations each around a few centres, on a 96x72 image.
Synthetic synthetic_image(int width, int height, unsigned seed, double spread_px = 6) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(10, width - 10), uy(10, height - 10);
  std::normal_distribution<double> n(0, spread_px);
  const double cx[3] = {ux(rng), ux(rng), ux(rng)}, cy[3] = {uy(rng), uy(rng), uy(rng)};
  Synthetic s;
  for (int subject = 0; subject < 15; ++subject)
    for (int i = 0; i < 10; ++i) {
      const int c = int(rng() % 3);
      s.fixations.push_back({subject, i, std::clamp(cx[c] + n(rng), 0.0, width - 1.0),
                             std::clamp(cy[c] + n(rng), 0.0, height - 1.0), 200});
    }
  s.f = image_fixations(s.fixations, width, height, 3.0, {}, seed);
  return s;
}

TEST(FixationMetrics, TheDensityItselfScoresCcOneAndKlZero) {
  const Synthetic s = synthetic_image(96, 72, 1);
  EXPECT_NEAR(cc(s.f.density, s.f.density), 1.0, 1e-12);
  EXPECT_NEAR(kl_divergence(s.f.density, s.f.density), 0.0, 1e-12);
  EXPECT_NEAR(similarity(s.f.density, s.f.density), 1.0, 1e-9);
  // And it beats a blurrier version of itself on every metric.
  const ImageD blurry = fixation_density(s.f.points, 12.0, false);
  EXPECT_LT(cc(blurry, s.f.density), 0.99);
  EXPECT_GT(kl_divergence(blurry, s.f.density), 0.05);
  EXPECT_GT(nss(s.f.density, s.f.points.pixels), nss(blurry, s.f.points.pixels));
  // The oracle gain is above 1, and the square root (closer to the Lagrange optimum for this
  // weighting) does at least as well as the linear mapping here.
  EXPECT_GT(allocation_gain(s.f.count_density, s.f.count_density, GainMapping::kLinear), 1.5);
}

TEST(FixationMetrics, AConstantMapIsChance) {
  Synthetic s = synthetic_image(64, 64, 2);
  const ImageD flat(64, 64, 0.5);
  // AUC-Judd ranks by the jitter alone: 0.5 within sampling error. With n = |fixated| ~ 120 of
  // N = 4096 the standard error is about sqrt(1 / (12 n)) = 0.026; the band is 4 of them.
  const size_t n = s.f.points.pixels.size();
  const double se = std::sqrt(1.0 / (12.0 * double(n)));
  ASSERT_LT(4 * se, 0.11);
  EXPECT_NEAR(auc_judd(flat, s.f.points.pixels, 9), 0.5, 4 * se);
  // sAUC of a constant map has one threshold (0): exactly the diagonal.
  s.f.negatives = {1, 100, 2000, 4000};
  EXPECT_DOUBLE_EQ(shuffled_auc(flat, s.f.points.pixels, s.f.negatives, 20, 9), 0.5);
  EXPECT_DOUBLE_EQ(nss(flat, s.f.points.pixels), 0.0);
  EXPECT_NEAR(allocation_gain(flat, s.f.count_density, GainMapping::kLinear), 1.0, 1e-9);
  EXPECT_NEAR(allocation_gain(flat, s.f.count_density, GainMapping::kSqrt), 1.0, 1e-9);
  EXPECT_NEAR(concentration(flat), 1.0, 1e-12);
}

// Fixations drawn around the centre in every image: the centre prior predicts them (AUC-Judd
// well above 0.5) but no better than other images' fixations do (sAUC about 0.5): the point of
// the shuffled AUC. Sparse enough that few points share a pixel: negatives are distinct pixels
// (the MIT code's 0/1 map), and merging the many coincident points at the centre of ten images
// would make the negatives less central than the positives (measured: 0.55 at 160x120).
TEST(FixationMetrics, CentrePriorIsChanceUnderShuffledAuc) {
  const int w = 640, h = 480;
  std::mt19937 rng(11);
  std::normal_distribution<double> nx(w / 2.0, w / 8.0), ny(h / 2.0, h / 8.0);
  std::vector<std::vector<Fixation>> images(24);
  for (auto& img : images)
    for (int i = 0; i < 150; ++i)
      img.push_back({i % 15, i / 15, std::clamp(nx(rng), 0.0, w - 1.0),
                     std::clamp(ny(rng), 0.0, h - 1.0), 200});
  const ImageD centre = centre_prior(w, h);
  double sum_sauc = 0, sum_judd = 0;
  size_t positives = 0;
  for (size_t i = 0; i < images.size(); ++i) {
    std::vector<SizedFixations> others;
    for (size_t j : pick_others(images.size(), i, 10, i)) others.push_back({&images[j], w, h});
    const FixationPixels p = fixation_pixels(images[i], w, h);
    positives += p.pixels.size();
    sum_sauc += shuffled_auc(centre, p.pixels, negative_pixels(others, w, h), 20, i);
    sum_judd += auc_judd(centre, p.pixels, i);
  }
  const double sauc = sum_sauc / double(images.size());
  // Standard error of an AUC between two samples of ~n each from one distribution:
  // sqrt(1 / (6 n)) per image, over the mean of 12 images.
  const double se = std::sqrt(1.0 / (6.0 * double(positives) / double(images.size()))) /
                    std::sqrt(double(images.size()));
  ASSERT_LT(4 * se, 0.03);
  EXPECT_NEAR(sauc, 0.5, 4 * se);
  EXPECT_GT(sum_judd / double(images.size()), 0.75);
}

// The rest-of-observers density by subtraction equals one made from the other observers' points.
TEST(FixationMetrics, HumansBaselineMatchesLeaveOneOutFromScratch) {
  Synthetic s = synthetic_image(96, 72, 4, 3);
  const MapScores h = score_humans(s.fixations, s.f);
  double sum = 0;
  int n = 0;
  for (int subject = 0; subject < 15; ++subject) {
    std::vector<Fixation> rest, own;
    for (const Fixation& x : s.fixations) (x.subject == subject ? own : rest).push_back(x);
    const ImageD d = fixation_density(fixation_pixels(rest, 96, 72), 3.0, false);
    sum += nss(d, fixation_pixels(own, 96, 72).pixels);
    ++n;
  }
  EXPECT_NEAR(h.nss, sum / n, 1e-9 * std::abs(h.nss));
  EXPECT_NEAR(h.gain_linear,
              allocation_gain(s.f.count_density, s.f.count_density, GainMapping::kLinear), 1e-12);
  EXPECT_TRUE(std::isnan(h.cc));
}

TEST(FixationMetrics, MeansAreArithmeticAndGainsGeometric) {
  MapScores a, b;
  a.nss = 1;
  b.nss = 2;
  a.gain_linear = 1;
  b.gain_linear = 4;
  a.cc = NAN;
  b.cc = 0.5;
  const MeanScores m = mean_scores({a, b});
  EXPECT_DOUBLE_EQ(m.mean.nss, 1.5);
  EXPECT_DOUBLE_EQ(m.mean.gain_linear, 2.0);
  EXPECT_DOUBLE_EQ(m.mean.cc, 0.5);  // NaN left out
  EXPECT_EQ(m.images, 2);
}

TEST(FixationMetrics, DeterministicForASeed) {
  const Synthetic s = synthetic_image(96, 72, 6);
  const ImageD d = fixation_density(s.f.points, 9.0, false);
  EXPECT_EQ(auc_judd(d, s.f.points.pixels, 3), auc_judd(d, s.f.points.pixels, 3));
  // The seed must matter where it is used: on a map of four levels, almost all ties, the
  // jitter that breaks them changes the score for some other seed (a seed ignored would not).
  ImageD steps = d;
  double top = 0;
  for (double v : steps.pixels) top = std::max(top, v);
  for (double& v : steps.pixels) v = std::floor(4.0 * v / top) / 4.0;
  const double at3 = auc_judd(steps, s.f.points.pixels, 3);
  EXPECT_EQ(auc_judd(steps, s.f.points.pixels, 3), at3);
  bool seed_matters = false;
  for (uint64_t seed = 4; seed < 24 && !seed_matters; ++seed)
    seed_matters = auc_judd(steps, s.f.points.pixels, seed) != at3;
  EXPECT_TRUE(seed_matters) << "auc_judd gives " << at3 << " whatever the seed";
  EXPECT_EQ(pick_others(50, 3, 10, 8), pick_others(50, 3, 10, 8));
  bool picks_differ = false;
  for (uint64_t seed = 9; seed < 29 && !picks_differ; ++seed)
    picks_differ = pick_others(50, 3, 10, seed) != pick_others(50, 3, 10, 8);
  EXPECT_TRUE(picks_differ) << "pick_others ignores its seed";
  const std::vector<size_t> others = pick_others(5, 2, 10, 8);
  EXPECT_EQ(others.size(), 4u);
  EXPECT_EQ(std::count(others.begin(), others.end(), size_t(2)), 0);
}

// ---- CSV ---------------------------------------------------------------------------------------

TEST(FixationCsv, ReadsGroupsAndSkipsFirst) {
  const std::string text =
      "\xEF\xBB\xBFimage,subject,index,x,y,duration_ms\r\n"
      "a,0,0,1.5,2,100\r\n"
      "b, 1 ,0, 3 ,4,50\n"
      "\n"
      "a,0,1,5,6.25,120\n";
  const FixationSet all = parse_fixations(text, "f.csv");
  ASSERT_EQ(all.size(), 2u);
  ASSERT_EQ(all.at("a").size(), 2u);
  EXPECT_EQ(all.at("a")[1].index, 1);
  EXPECT_DOUBLE_EQ(all.at("a")[1].y, 6.25);
  EXPECT_EQ(all.at("b")[0].subject, 1);
  EXPECT_DOUBLE_EQ(all.at("b")[0].duration_ms, 50);
  const FixationSet later = parse_fixations(text, "f.csv", {.skip_first = true});
  ASSERT_EQ(later.size(), 1u);
  EXPECT_EQ(later.at("a").size(), 1u);
}

// The header names the columns; their order is the file's, and other columns are ignored (as
// analyze reads its answers).
TEST(FixationCsv, ColumnsInAnyOrderOthersIgnored) {
  const FixationSet plain = parse_fixations(
      "image,subject,index,x,y,duration_ms\na,0,0,1.5,2,100\na,1,1,3,4,50\n", "f.csv");
  const FixationSet shuffled = parse_fixations(
      "duration_ms, y ,trial,x,subject,index,image\n100,2,7,1.5,0,0,a\n50,4,8,3,1,1,a\n", "g.csv");
  ASSERT_EQ(shuffled.size(), 1u);
  ASSERT_EQ(shuffled.at("a").size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    const Fixation &p = plain.at("a")[i], &q = shuffled.at("a")[i];
    EXPECT_EQ(q.subject, p.subject);
    EXPECT_EQ(q.index, p.index);
    EXPECT_DOUBLE_EQ(q.x, p.x);
    EXPECT_DOUBLE_EQ(q.y, p.y);
    EXPECT_DOUBLE_EQ(q.duration_ms, p.duration_ms);
  }
  const auto message = [](const std::string& text) {
    try {
      parse_fixations(text, "f.csv");
    } catch (const FixationError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message("image,subject,index,x,y,x,duration_ms\n"),
            "f.csv:1: the header names column x twice");
  EXPECT_EQ(message("y,image,subject,index,duration_ms,note\n"),
            "f.csv:1: expected the header \"image,subject,index,x,y,duration_ms\" (columns in any "
            "order), got \"y,image,subject,index,duration_ms,note\" (no x)");
  EXPECT_EQ(message("x,y,image,subject,index,duration_ms,note\n1,2,a,0,0,5\n"),
            "f.csv:2: expected 7 columns (as the header), got 6");
}

struct BadCsv {
  const char* label;
  std::string text;
  const char* expected;  // the whole message must start with it
};

TEST(FixationCsv, MalformedFilesNameFileAndLine) {
  const std::string h = "image,subject,index,x,y,duration_ms\n";
  const std::vector<BadCsv> cases = {
      {"empty", "", "f.csv:1: empty file"},
      {"no_header", "a,0,0,1,2,3\n", "f.csv:1: expected the header"},
      {"header_typo", "image,subject,index,x,y,duration\n", "f.csv:1: expected the header"},
      {"blank_then_no_header", "\n\n1,2\n", "f.csv:3: expected the header"},
      {"few_columns", h + "a,0,0,1,2,3\na,0,1,2\n", "f.csv:3: expected 6 columns"},
      {"many_columns", h + "a,0,0,1,2,3,4\n", "f.csv:2: expected 6 columns"},
      {"text_x", h + "a,0,0,abc,2,3\n", "f.csv:2: x: expected a number, got \"abc\""},
      {"trailing_x", h + "a,0,0,1.5e,2,3\n", "f.csv:2: x: expected a number"},
      {"empty_y", h + "a,0,0,1,,3\n", "f.csv:2: y: expected a number, got \"\""},
      {"nan", h + "a,0,0,nan,2,3\n", "f.csv:2: x: expected a finite number"},
      {"inf", h + "a,0,0,1,inf,3\n", "f.csv:2: y: expected a finite number"},
      {"huge", h + "a,0,0,1e400,2,3\n", "f.csv:2: x: expected a finite number"},
      {"negative_x", h + "a,0,0,-1,2,3\n", "f.csv:2: x is negative"},
      {"negative_y", h + "a,0,0,1,-0.5,3\n", "f.csv:2: y is negative"},
      {"far", h + "a,0,0,1,2e7,3\n", "f.csv:2: y is too large"},
      {"fraction_subject", h + "a,0.5,0,1,2,3\n", "f.csv:2: subject: expected a whole number"},
      {"negative_index", h + "a,0,-1,1,2,3\n", "f.csv:2: index is negative"},
      {"big_index", h + "a,0,99999999999,1,2,3\n", "f.csv:2: index: expected a whole number"},
      {"empty_image", h + ",0,0,1,2,3\n", "f.csv:2: image: empty name"},
      {"slash", h + "../a,0,0,1,2,3\n", "f.csv:2: image: \"../a\" is not a file stem"},
      {"nul", h + std::string("a\0b,0,0,1,2,3\n", 14), "f.csv:2: image: \"a?b\" is not a"},
      {"long_line", h + std::string(5000, 'a') + "\n", "f.csv:2: line longer than 4096"},
      {"negative_duration", h + "a,0,0,1,2,-3\n", "f.csv:2: duration_ms is negative"},
  };
  for (const BadCsv& c : cases) {
    try {
      parse_fixations(c.text, "f.csv");
      ADD_FAILURE() << c.label << ": accepted";
    } catch (const FixationError& e) {
      EXPECT_EQ(std::string(e.what()).rfind(c.expected, 0), 0u)
          << c.label << ": \"" << e.what() << "\" does not start with \"" << c.expected << "\"";
    }
  }
}

// Any bytes: an error or a result, never a crash (a cheap local fuzz).
TEST(FixationCsv, RandomBytesNeverCrash) {
  std::mt19937 rng(3);
  const std::string alphabet = "image,subject,index,x,y,duration_ms\n\r0123456789.-+eEnaif \t\"";
  for (int trial = 0; trial < 3000; ++trial) {
    std::string text = trial % 2 ? "image,subject,index,x,y,duration_ms\n" : "";
    const int len = int(rng() % 200);
    for (int i = 0; i < len; ++i)
      text += trial % 5 == 0 ? char(rng() % 256) : alphabet[rng() % alphabet.size()];
    try {
      parse_fixations(text, "r.csv");
    } catch (const FixationError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("r.csv:", 0), 0u) << e.what();
    }
  }
}

TEST(FixationCsv, MissingFileNamesIt) {
  try {
    read_fixations("/nonexistent/fix.csv");
    ADD_FAILURE();
  } catch (const FixationError& e) {
    EXPECT_EQ(std::string(e.what()), "/nonexistent/fix.csv:1: cannot be read");
  }
}

// ---- real fixations (OSIE, only when ../shared holds it) -----------------------------------

fs::path osie_dir() {
  return fs::path(SELECTIVE_SOURCE_DIR) / ".." / "shared" / "fixations" / "osie";
}

// The centre prior and the humans on 40 OSIE images of the held-out split, against the data
// set's README (AUC-Judd about 0.74, NSS about 0.8, CC about 0.3; one observer from the other 14,
// NSS about 3.7; f of the density about 0.29) and fixation_eval.py on 1351-1500 (AUC-Judd 0.744,
// sAUC 0.503, NSS 0.882, CC 0.314, KL 1.349, SIM 0.362). sAUC negatives from 10 of the other 39.
TEST(FixationOsie, CentreAndHumansBaselines) {
  const fs::path csv_path = osie_dir() / "fixations.csv";
  if (!fs::exists(csv_path))
    GTEST_SKIP() << "needs the OSIE fixations (Xu et al. 2014, 500 images of the NUS VIP lab's "
                    "data set) at "
                 << csv_path.string() << ": CI puts shared/ beside the clone";
  const FixationSet fixations = read_fixations(csv_path.string());
  ASSERT_EQ(fixations.size(), 500u);
  const int w = 800, h = 600;  // every OSIE image (README)
  const ImageD centre = centre_prior(w, h);
  std::vector<std::string> stems;
  for (int stem = 1351; stem < 1391; ++stem) stems.push_back(std::to_string(stem));
  std::vector<MapScores> centre_scores, human_scores;
  for (size_t i = 0; i < stems.size(); ++i) {
    const std::vector<Fixation>& list = fixations.at(stems[i]);
    const uint64_t seed = seed_from_name(stems[i]);
    std::vector<SizedFixations> others;
    for (size_t o : pick_others(stems.size(), i, 10, seed))
      others.push_back({&fixations.at(stems[o]), w, h});
    const ImageFixations f = image_fixations(list, w, h, 24.0, negative_pixels(others, w, h), seed);
    centre_scores.push_back(score_map(centre, f));
    human_scores.push_back(score_humans(list, f));
  }
  const MapScores c = mean_scores(centre_scores).mean;
  std::printf(
      "OSIE 1351-1390, centre: AUC-Judd %.4f sAUC %.4f NSS %.4f CC %.4f KL %.4f SIM %.4f f %.4f "
      "gain %.4f %.4f\n",
      c.auc_judd, c.sauc, c.nss, c.cc, c.kl, c.sim, c.f_map, c.gain_linear, c.gain_sqrt);
  const MapScores hu = mean_scores(human_scores).mean;
  EXPECT_NEAR(c.auc_judd, 0.74, 0.05);
  EXPECT_NEAR(c.nss, 0.85, 0.25);
  EXPECT_NEAR(c.cc, 0.3, 0.12);
  EXPECT_NEAR(c.sauc, 0.5, 0.08);
  EXPECT_NEAR(hu.nss, 3.7, 0.8);
  EXPECT_GT(hu.gain_linear, c.gain_linear);
  // The README's 29 %: f of the human density.
  EXPECT_NEAR(hu.f_map, 0.29, 0.08);
}

}  // namespace
}  // namespace sel
