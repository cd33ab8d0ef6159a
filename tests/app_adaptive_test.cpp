// render --adaptive's two passes (selective/adaptive.h): the budget is met, the image is the
// mean of every sample (checked against the white furnace's closed form), the second pass
// follows the map, held pixels get the first pass's least, and the result is deterministic.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "selective/adaptive.h"
#include "tracer_test_scenes.h"

namespace sel::app {

using namespace sel::selective;  // the method (src/selective)
namespace {

double mean_of(const ImageU8& n) {
  double s = 0;
  for (uint8_t v : n.pixels) s += v;
  return s / double(n.size());
}

TEST(AdaptiveRender, FurnaceMeanIsTheClosedFormAndTheBudgetIsMet) {
  const float albedo = 0.5f, le = 0.5f;
  const Scene scene = test::furnace_scene(albedo, le);
  Tracer tracer(scene);
  tracer.set_frame(scene.frame_view(0));
  TraceOptions t;
  t.max_depth = 40;
  t.seed = 3;
  const int w = 48, h = 48;
  ImageF map(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) map.at(x, y) = float(x) / float(w - 1);  // a ramp
  AdaptiveOptions o;
  o.mean_spp = 8;
  const AdaptiveResult r = render_adaptive(tracer, map, {}, o, t);
  EXPECT_NEAR(r.allocation.mean, 8.0, 1.0 / (w * h));
  EXPECT_NEAR(mean_of(r.counts), 8.0, 1.0 / (w * h));
  EXPECT_NEAR(r.pilot_mean, 0.7 * 8, 1.0 / (w * h));
  EXPECT_EQ(r.trace.samples, uint64_t(8 * w * h));
  // le (1 - albedo^41) / (1 - albedo) = 1 (to 1e-12). The passes' images must be weighted by
  // their counts: dividing by the first pass's alone would give about 8 / 5.6.
  double sum = 0, sum2 = 0;
  for (const vec3& c : r.image.pixels) {
    sum += c.g;
    sum2 += double(c.g) * c.g;
  }
  const double n = double(r.image.size()), mean = sum / n;
  const double stderr_ = std::sqrt(std::max(0.0, sum2 / n - mean * mean) / n);
  ASSERT_LT(4 * stderr_, 0.02);
  EXPECT_NEAR(mean, 1.0, 0.02);
  for (size_t i = 0; i < r.counts.size(); ++i) ASSERT_LE(r.counts.pixels[i], o.max_spp);
  // Two rounds (one top-up) meet the same budget and the same closed form.
  AdaptiveOptions two = o;
  two.rounds = 2;
  const AdaptiveResult r2 = render_adaptive(tracer, map, {}, two, t);
  EXPECT_EQ(r2.trace.samples, uint64_t(8 * w * h));
  double two_sum = 0;
  for (const vec3& c : r2.image.pixels) two_sum += c.g;
  EXPECT_NEAR(two_sum / n, 1.0, 0.02);
  // The same inputs give the same image.
  const AdaptiveResult again = render_adaptive(tracer, map, {}, o, t);
  EXPECT_EQ(again.counts.pixels, r.counts.pixels);
  for (size_t i = 0; i < r.image.size(); ++i) ASSERT_EQ(again.image.pixels[i], r.image.pixels[i]);
}

// The rounds are consecutive parts of each pixel's one sample sequence: the image equals one
// render of the final counts (to float rounding: the rounds' means are weighted by their counts
// in double, one render sums all samples at once), on a room with shadows, gloss and a lamp,
// where a top-up dropped or written to other pixels would show.
TEST(AdaptiveRender, TheImageIsOneRenderOfTheFinalCounts) {
  const Scene scene = test::stress_room(1.f, vec3(0.f));
  Tracer tracer(scene);
  tracer.set_frame(scene.frame_view(0));
  TraceOptions t;
  t.seed = 5;
  const int w = 40, h = 30;
  ImageF map(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) map.at(x, y) = float((x * 7 + y * 3) % 11) / 10.f;
  AdaptiveOptions o;
  o.mean_spp = 6;
  const AdaptiveResult r = render_adaptive(tracer, map, {}, o, t);
  const ImageRGB once = tracer.render(r.counts, t);
  double worst = 0;
  int lit = 0;
  for (size_t i = 0; i < once.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      const double a = r.image.pixels[i][c], b = once.pixels[i][c];
      worst = std::max(worst, std::abs(a - b) / std::max(1e-3, std::abs(b)));
      lit += b > 1e-3;
    }
  EXPECT_GT(lit, int(once.size()));  // over a third of the values are lit, not black
  EXPECT_LT(worst, 1e-5) << "the adaptive image is not the render of its counts";
}

// The white furnace of albedo and emission 0.5, set to its frame.
class Furnace : public ::testing::Test {
 protected:
  Furnace() { tracer.set_frame(scene.frame_view(0)); }
  const Scene scene = test::furnace_scene(0.5f, 0.5f);
  Tracer tracer{scene};
};

TEST_F(Furnace, SecondPassFollowsTheMapAndHeldPixelsStayAtTheLeast) {
  TraceOptions t;
  t.seed = 9;
  const int w = 40, h = 20;
  ImageF map(w, h, 0.f);
  for (int y = 0; y < h; ++y)
    for (int x = w / 2; x < w; ++x) map.at(x, y) = 1.f;  // right half salient
  std::vector<uint8_t> fixed(size_t(w * h), 0);
  fixed[size_t(w - 1)] = 1;  // one held pixel, top right
  AdaptiveOptions o;
  o.mean_spp = 4;
  const AdaptiveResult r = render_adaptive(tracer, map, fixed, o, t);
  EXPECT_NEAR(r.allocation.mean, 4.0, 1.0 / (w * h));
  // The left half (weight 0) keeps its one first-pass sample; the right half has the rest.
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w / 2; ++x) ASSERT_EQ(r.counts.at(x, y), 1) << x << "," << y;
  EXPECT_EQ(r.counts.at(w - 1, 0), 1);
  double right = 0;
  for (int y = 0; y < h; ++y)
    for (int x = w / 2; x < w; ++x) right += r.counts.at(x, y);
  EXPECT_NEAR(right / (w / 2 * h), 7.0, 0.01);
}

TEST_F(Furnace, TopUpsFollowTheReMapOfTheSamplesSoFar) {
  TraceOptions t;
  t.seed = 5;
  const int w = 40, h = 20;
  ImageF right(w, h, 0.f), left(w, h, 0.f);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) (x < w / 2 ? left : right).at(x, y) = 1.f;
  AdaptiveOptions o;
  o.mean_spp = 4;
  int calls = 0;
  double colour_mean = 0;
  const RemapFn remap = [&](const ImageRGB& colour) {
    ++calls;
    EXPECT_EQ(colour.width, w);
    EXPECT_EQ(colour.height, h);
    double s = 0;
    for (const vec3& c : colour.pixels) s += c.g;
    colour_mean = s / double(colour.size());
    return left;
  };
  // The first pass follows the map given (the right half); the re-map says the left half, so
  // every top-up goes there: the right keeps its first-pass counts.
  const AdaptiveResult r = render_adaptive(tracer, right, {}, o, t, {}, remap);
  EXPECT_EQ(calls, o.rounds - 1);
  // The colour handed over is the mean of the samples so far (the furnace's 1), not a half's sum.
  EXPECT_NEAR(colour_mean, 1.0, 0.05);
  EXPECT_EQ(r.weights.pixels, left.pixels);
  EXPECT_NEAR(r.allocation.mean, 4.0, 1.0 / (w * h));
  AdaptiveOptions pilot_only = o;
  const AdaptiveResult no_remap = render_adaptive(tracer, right, {}, pilot_only, t);
  double left_sum = 0, left_before = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w / 2; ++x) {
      left_sum += r.counts.at(x, y);
      left_before += no_remap.counts.at(x, y);
    }
  EXPECT_EQ(left_before, double(w / 2 * h));  // without the re-map the left keeps 1 each
  // 30 % of the budget (1.2 spp of the image, 2.4 of the half) on top of the left's 1.
  EXPECT_NEAR(left_sum / (w / 2 * h), 1.0 + 0.3 * 4 * 2, 0.01);
  // A re-map of the wrong size is refused.
  const RemapFn wrong = [](const ImageRGB&) { return ImageF(3, 3, 1.f); };
  EXPECT_THROW(render_adaptive(tracer, right, {}, o, t, {}, wrong), std::invalid_argument);
}

TEST_F(Furnace, TopUpsFollowTheNoiseTheDenoiserWouldLeave) {
  // A flat map and flat noise; the shape says the denoiser removes all of the left half's
  // noise and none of the right's, so the top-ups all go right.
  TraceOptions t;
  t.seed = 7;
  const int w = 40, h = 20;
  const ImageF flat(w, h, 1.f);
  ImageF right_only(w, h, 0.f);
  for (int y = 0; y < h; ++y)
    for (int x = w / 2; x < w; ++x) right_only.at(x, y) = 1.f;
  AdaptiveOptions o;
  o.mean_spp = 4;
  int calls = 0;
  const NoiseShapeFn shape = [&](const ImageRGB& colour, const PixelFeatures& f,
                                 const ImageU8& counts) {
    ++calls;
    EXPECT_EQ(colour.width, w);
    // The features cover the samples so far: the furnace's walls are all albedo 0.5.
    EXPECT_EQ(f.albedo.width, w);
    EXPECT_NEAR(f.albedo.at(3, 3).g, 0.5f, 1e-6f);
    for (uint8_t n : counts.pixels) EXPECT_GE(n, 1);
    return right_only;
  };
  PixelFeatures features;
  const AdaptiveResult r = render_adaptive(tracer, flat, {}, o, t, {}, {}, &features, shape);
  EXPECT_EQ(calls, o.rounds - 1);
  EXPECT_NEAR(r.allocation.mean, 4.0, 1.0 / (w * h));
  double left = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w / 2; ++x) left += r.counts.at(x, y);
  // The pilot's 70 % by the flat map, 2.8 spp per pixel, and nothing more on the left.
  EXPECT_NEAR(left / (w / 2 * h), 0.7 * 4, 0.05);
  // The features of the whole render are merged by counts: the furnace's albedo everywhere.
  for (const vec3& a : features.albedo.pixels) ASSERT_NEAR(a.g, 0.5f, 1e-6f);
  // Without features the shape is not asked.
  calls = 0;
  render_adaptive(tracer, flat, {}, o, t, {}, {}, nullptr, shape);
  EXPECT_EQ(calls, 0);
}

TEST(AdaptiveRender, ImpossibleOptionsAreRefused) {
  AdaptiveOptions o;
  o.mean_spp = 100;  // above max_spp 64
  EXPECT_THROW(validate(o), std::invalid_argument);
  o = {};
  o.max_spp = 1;
  EXPECT_THROW(validate(o), std::invalid_argument);
  o = {};
  o.pilot_share = 0;
  EXPECT_THROW(validate(o), std::invalid_argument);
  o = {};
  o.rounds = 1;  // a first pass alone would not spend the budget
  EXPECT_THROW(validate(o), std::invalid_argument);
  o = {};
  o.mean_spp = std::nan("");
  EXPECT_THROW(validate(o), std::invalid_argument);
  EXPECT_NO_THROW(validate(AdaptiveOptions{}));
}

}  // namespace
}  // namespace sel::app
