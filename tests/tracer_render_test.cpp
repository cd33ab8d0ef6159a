// The path tracer against closed-form answers (white furnace, a diffuse plane under a square
// light), against itself with a different estimator (NEE+MIS vs BSDF sampling only), and for
// determinism. Tolerances come from the estimator's variance: each test checks its sample size
// makes the stated tolerance at least a 4-sigma bound before comparing.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "tracer/sampler.h"
#include "tracer/tracer.h"
#include "tracer_test_scenes.h"

namespace sel {
namespace {

struct MeanAndError {
  double mean = 0;
  double stderr_ = 0;  // standard error of the mean, from the spread of independent pixels
};

// Mean of one channel over a region; pixels are independent estimates, so the spread of the
// pixel values gives the standard error of their mean.
MeanAndError region_mean(const ImageRGB& img, int channel, int x0, int y0, int x1, int y1) {
  double s = 0, s2 = 0;
  int n = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      const double v = img.at(x, y)[channel];
      s += v;
      s2 += v * v;
      ++n;
    }
  MeanAndError r;
  r.mean = s / n;
  r.stderr_ = std::sqrt(std::max(0.0, s2 / n - r.mean * r.mean) / (n - 1));
  return r;
}

MeanAndError image_mean(const ImageRGB& img, int channel = 0) {
  return region_mean(img, channel, 0, 0, img.width, img.height);
}

void expect_furnace(float albedo, int max_depth) {
  const float le = 0.5f;
  Scene scene = test::furnace_scene(albedo, le);
  Tracer tracer(scene);
  TraceOptions opt;
  opt.max_depth = max_depth;
  opt.seed = 17;
  TraceStats stats;
  const ImageRGB img = tracer.render_uniform(64, 64, 128, opt, &stats);
  const double expected = le * (1 - std::pow(albedo, max_depth + 1)) / (1 - albedo);
  const MeanAndError m = image_mean(img);
  // The sample is big enough that 1 % is more than 4 standard errors...
  ASSERT_LT(4 * m.stderr_, 0.01 * expected) << "too few samples for a 1 % test";
  // ...and the estimate lands within 1 % of the closed form.
  EXPECT_NEAR(m.mean, expected, 0.01 * expected) << "albedo " << albedo;
  EXPECT_EQ(stats.nonfinite_samples, 0u);
}

TEST(WhiteFurnace, Albedo05) { expect_furnace(0.5f, 40); }
TEST(WhiteFurnace, Albedo09) { expect_furnace(0.9f, 160); }

TEST(WhiteFurnace, TruncatedSumAtMaxDepth) {
  // Depth 3 without Russian roulette: exactly Le (1 + a + a^2 + a^3), with little noise.
  Scene scene = test::furnace_scene(0.9f, 0.5f);
  Tracer tracer(scene);
  TraceOptions opt;
  opt.max_depth = 3;
  opt.russian_roulette = false;
  const ImageRGB img = tracer.render_uniform(32, 32, 16, opt);
  const double expected = 0.5 * (1 + 0.9 + 0.81 + 0.729);
  const MeanAndError m = image_mean(img);
  ASSERT_LT(4 * m.stderr_, 0.005 * expected);
  EXPECT_NEAR(m.mean, expected, 0.005 * expected);
}

// ---- A diffuse floor under a tilted square light, region by region ------------------------------
// A light parallel to the floor has the same cosine at the light and at the receiver for every
// pair of points, so a next-event estimator that used one cosine for the other, or one of them
// twice, would still match the closed form in the image mean. Tilted, the two cosines differ
// across the floor, and in different ways in different parts of the image, so the image is
// compared region by region with the irradiance of a polygon seen from each point.

// Irradiance at p (normal n) from a Lambertian polygon of radiance L, by Lambert's formula:
// E = (L / 2) sum_i Theta_i (n . Gamma_i), Theta_i the angle the edge V_i V_i+1 subtends at p and
// Gamma_i the unit normal of the plane through p and that edge (Lambert 1760; Arvo 1995, eq. 1).
// Vertices counter-clockwise seen from the emitting side, where the sum is positive; from
// behind it is negative, and a one-sided emitter gives nothing there. Valid while the whole
// polygon is above p's horizon, which the scene below keeps.
double polygon_irradiance(const glm::dvec3* v, int count, const glm::dvec3& p, const glm::dvec3& n,
                          double radiance) {
  double sum = 0;
  for (int i = 0; i < count; ++i) {
    const glm::dvec3 a = glm::normalize(v[i] - p), b = glm::normalize(v[(i + 1) % count] - p);
    const glm::dvec3 g = glm::cross(b, a);
    const double theta = std::atan2(glm::length(g), glm::dot(a, b));  // acos loses digits
    sum += theta * glm::dot(n, g) / glm::length(g);
  }
  return std::max(0.0, 0.5 * radiance * sum);
}

struct TiltedLight {
  Scene scene;
  double albedo = 0.6, radiance = 5;
  glm::dvec3 corners[4];  // at scale 1, counter-clockwise from the emitting side
};

// The floor y = 0 (albedo 0.6) seen straight down from height 0.8 over |x|, |z| <= 1, lit by a
// square of half-size 0.3 centred at (0.15, 1, 0.1) whose normal leans 40 degrees from straight
// down, towards -z and +x (azimuth 30 degrees off the z axis), so neither image axis is a
// symmetry. The light's plane crosses the floor in one corner of the view (x = -1, z > 0.8),
// where the floor sees its back and gets nothing; the light is wholly above every floor point's
// horizon and above the camera, which sees no part of it. Everything times `scale`.
TiltedLight tilted_light(float scale) {
  TiltedLight t;
  const double tilt = 40 * M_PI / 180, az = 30 * M_PI / 180, half = 0.3;
  const glm::dvec3 c(0.15, 1.0, 0.1);
  const glm::dvec3 nl(std::sin(tilt) * std::sin(az), -std::cos(tilt),
                      -std::sin(tilt) * std::cos(az));
  const glm::dvec3 u = half * glm::normalize(glm::cross(glm::dvec3(0, 1, 0), nl));
  const glm::dvec3 v = glm::cross(nl, u);  // u x v = |u|^2 nl: (b - a) x (c - a) along nl
  t.corners[0] = c - u - v, t.corners[1] = c + u - v, t.corners[2] = c + u + v,
  t.corners[3] = c - u + v;
  Scene& s = t.scene;
  s.name = "tilted light";
  Material floor;
  floor.name = "floor";
  floor.colour = vec3(float(t.albedo));
  const uint32_t fm = test::add_material(s, floor);
  const uint32_t lm = test::add_material(s, test::light(vec3(float(t.radiance))));
  const float f = 4.f * scale;
  Mesh plane, light;
  test::add_quad(plane, {-f, 0, -f}, {-f, 0, f}, {f, 0, f}, {f, 0, -f}, fm);  // normal +y
  const auto at = [&](int i) { return vec3(t.corners[i] * double(scale)); };
  test::add_quad(light, at(0), at(1), at(2), at(3), lm);
  s.objects.push_back(test::make_object("floor", std::move(plane)));
  s.objects.push_back(test::make_object("light", std::move(light)));
  const float fov = float(2 * std::atan(1.0 / 0.8) * 180 / M_PI);
  s.camera.keys.push_back(
      {0.f, Camera{vec3(0.f, 0.8f, 0.f) * scale, vec3(0.f), vec3(0.f, 0.f, 1.f), fov}});
  return t;
}

// Radiance leaving floor point (x, 0, z) at scale 1: rho / pi times the irradiance.
double tilted_floor_radiance(const TiltedLight& t, double x, double z) {
  return t.albedo / M_PI * polygon_irradiance(t.corners, 4, {x, 0, z}, {0, 1, 0}, t.radiance);
}

// Lambert's formula is the test's own: on a light parallel to the floor it must give the
// rectangle form factor of tracer_test_scenes.h (a different closed form), at every point.
TEST(AnalyticDirectLight, PolygonFormulaMatchesTheRectangleFormFactor) {
  const test::PlaneUnderLight p = test::plane_under_light(1.f);
  const double a = p.light_half, h = p.light_height;
  const glm::dvec3 corners[4] = {{-a, h, -a}, {a, h, -a}, {a, h, a}, {-a, h, a}};
  for (double x : {-1.5, -0.3, 0.0, 0.05, 0.7})
    for (double z : {-0.9, -0.1, 0.0, 0.2, 2.0}) {
      const double expected = test::floor_radiance(p, x, z);
      const double got =
          p.albedo / M_PI * polygon_irradiance(corners, 4, {x, 0, z}, {0, 1, 0}, p.radiance);
      // 1e-7: floor_radiance multiplies albedo and radiance in float.
      EXPECT_NEAR(got, expected, 1e-7 * expected) << x << ", " << z;
    }
  // From behind a one-sided emitter: nothing.
  EXPECT_EQ(polygon_irradiance(corners, 4, {0, 2 * h, 0}, {0, -1, 0}, 1.0), 0.0);
}

constexpr int kGrid = 4;  // regions per image side
// Points per pixel side for the closed form's footprint average: 8 x 8 is within 2e-5 of
// 16 x 16 in every region.
constexpr int kSub = 8;

void expect_tilted_light_matches_analytic(float scale) {
  const TiltedLight t = tilted_light(scale);
  Tracer tracer(t.scene);
  TraceOptions opt;
  opt.seed = 3;
  const int w = 48, h = 48, spp = 64;
  const ImageRGB img = tracer.render_uniform(w, h, spp, opt);
  opt.seed = 4;
  const ImageRGB img2 = tracer.render_uniform(w, h, spp, opt);
  // Each pixel's expected value: the closed form averaged over its footprint where the camera
  // ray meets the floor, at scale 1 (the answer does not depend on the scale).
  const CameraBasis cam(tilted_light(1.f).scene.camera.at(0), w, h);
  const int rw = w / kGrid, rh = h / kGrid;
  for (int ry = 0; ry < kGrid; ++ry)
    for (int rx = 0; rx < kGrid; ++rx) {
      double expected = 0, s = 0, d2 = 0;
      for (int y = ry * rh; y < (ry + 1) * rh; ++y)
        for (int x = rx * rw; x < (rx + 1) * rw; ++x) {
          for (int j = 0; j < kSub; ++j)
            for (int i = 0; i < kSub; ++i) {
              const vec3 d = cam.direction(x + (i + 0.5f) / kSub, y + (j + 0.5f) / kSub);
              const double k = -double(cam.eye.y) / d.y;
              expected += tilted_floor_radiance(t, cam.eye.x + k * d.x, cam.eye.z + k * d.z);
            }
          const double a = img.at(x, y).x, b = img2.at(x, y).x;
          s += 0.5 * (a + b);
          d2 += (a - b) * (a - b);
        }
      const double n = double(rw * rh);
      expected /= n * kSub * kSub;
      // Two independent renders: the region's mean has standard error std(a - b) / (2 sqrt(n)).
      const double mean = s / n, se = std::sqrt(d2 / n) / (2 * std::sqrt(n));
      // 4 standard errors and the footprint average's error; small enough to see a region 2 %
      // off, or agreeing would say nothing.
      const double tol = 4 * se + 1e-4 * expected;
      ASSERT_LT(tol, 0.02 * expected)
          << "region " << rx << ", " << ry << ": too few samples for a 2 % test";
      EXPECT_NEAR(mean, expected, tol)
          << "scene scale " << scale << ", region " << rx << ", " << ry << " (expected " << expected
          << ", relative error " << (mean - expected) / expected << ")";
    }
}

TEST(AnalyticDirectLight, DiffusePlaneUnderTiltedLightPerRegion) {
  expect_tilted_light_matches_analytic(1.f);
}

// Self-intersection shows as darkening (shadow rays hitting their own surface): the same
// scene at very different scales must give the same answer.
TEST(AnalyticDirectLight, NoAcneAtSmallScale) { expect_tilted_light_matches_analytic(1e-3f); }
TEST(AnalyticDirectLight, NoAcneAtLargeScale) { expect_tilted_light_matches_analytic(1e4f); }

// A room with a large ceiling light and glossy objects: every estimator must agree.
Scene glossy_room() {
  Scene s;
  Material wall;
  wall.name = "wall";
  wall.colour = vec3(0.7f, 0.6f, 0.5f);
  Material glossy;
  glossy.name = "glossy";
  glossy.colour = vec3(0.3f, 0.5f, 0.7f);
  glossy.specularity = 0.4f;
  glossy.roughness = 0.25f;
  Material metal;
  metal.name = "metal";
  metal.type = MaterialType::Metal;
  metal.colour = vec3(0.9f, 0.8f, 0.5f);
  metal.specularity = 0.9f;
  metal.roughness = 0.15f;
  Material lamp;
  lamp.name = "lamp";
  lamp.type = MaterialType::Light;
  lamp.emission = vec3(2.f);
  const uint32_t w = test::add_material(s, wall), g = test::add_material(s, glossy),
                 mt = test::add_material(s, metal), l = test::add_material(s, lamp);
  s.objects.push_back(test::make_object("room", test::inward_box(vec3(-1), vec3(1), w)));
  Mesh light;
  test::add_quad(light, {-0.7f, 0.99f, -0.7f}, {0.7f, 0.99f, -0.7f}, {0.7f, 0.99f, 0.7f},
                 {-0.7f, 0.99f, 0.7f}, l);
  s.objects.push_back(test::make_object("light", std::move(light)));
  Mesh blocks = test::inward_box(vec3(-0.6f, -1.f, -0.2f), vec3(-0.1f, -0.3f, 0.3f), g);
  for (glm::uvec3& t : blocks.triangles) std::swap(t.y, t.z);  // outward
  Mesh b2 = test::inward_box(vec3(0.2f, -1.f, -0.4f), vec3(0.7f, -0.6f, 0.1f), mt);
  s.objects.push_back(test::make_object("glossy", std::move(blocks)));
  s.objects.push_back(test::make_object("metal", std::move(b2)));
  s.camera.keys.push_back(
      {0.f, Camera{vec3(0.f, 0.f, -0.95f), vec3(0.f, -0.2f, 0.f), vec3(0.f, 1.f, 0.f), 75.f}});
  return s;
}

// Above 255 spp render_uniform traces passes (the counts are 8 bits). 1024 spp of the furnace:
// the closed form within 4 standard errors, a quarter of the per-pixel variance of 256 spp
// (pixels are independent estimates of one value, so their spread is the estimator's), and the
// same image again and with another number of threads.
TEST(UniformPasses, Spp1024IsTheFurnaceValueWithAQuarterOfTheVariance) {
  const float albedo = 0.5f, le = 0.5f;
  Scene scene = test::furnace_scene(albedo, le);
  Tracer tracer(scene);
  TraceOptions opt;
  opt.max_depth = 40;
  opt.seed = 5;
  const int w = 32, h = 32;
  TraceStats stats;
  const ImageRGB img = tracer.render_uniform(w, h, 1024, opt, &stats);
  EXPECT_EQ(stats.samples, uint64_t(w) * h * 1024);
  EXPECT_EQ(stats.camera_rays, uint64_t(w) * h * 1024);
  const double expected = le * (1 - std::pow(albedo, opt.max_depth + 1)) / (1 - albedo);
  const MeanAndError m = image_mean(img);
  ASSERT_LT(4 * m.stderr_, 0.005 * expected) << "too few samples for a 0.5 % test";
  EXPECT_NEAR(m.mean, expected, 4 * m.stderr_);

  const ImageRGB img256 = tracer.render_uniform(w, h, 256, opt);
  const MeanAndError m256 = image_mean(img256);
  // Variance of the pixel values = stderr^2 * (P); the ratio's own spread with P = 1024 pixels
  // is about 6 % (two sample variances, sqrt(2 / P) each), so 0.25 +- 0.05 is over 3 sigma.
  const double ratio = (m.stderr_ * m.stderr_) / (m256.stderr_ * m256.stderr_);
  EXPECT_NEAR(ratio, 0.25, 0.05) << "variance at 1024 spp over variance at 256 spp";

  const ImageRGB again = tracer.render_uniform(w, h, 1024, opt);
  TraceOptions one = opt;
  one.threads = 1;
  const ImageRGB single = tracer.render_uniform(w, h, 1024, one);
  EXPECT_EQ(std::memcmp(img.pixels.data(), again.pixels.data(), img.size() * sizeof(vec3)), 0);
  EXPECT_EQ(std::memcmp(img.pixels.data(), single.pixels.data(), img.size() * sizeof(vec3)), 0);
}

// The passes are the documented composition: 300 spp = two passes of 150 (pass 0 the plain
// render of 150, pass 1 its own stream), weighted by their counts.
TEST(UniformPasses, ArePassesOfTheSameSeedsWeightedByTheirCounts) {
  Scene scene = glossy_room();
  Tracer tracer(scene);
  tracer.set_frame(scene.frame_view(0));
  TraceOptions opt;
  opt.seed = 9;
  const int w = 12, h = 10;
  const ImageRGB all = tracer.render_uniform(w, h, 300, opt);
  const ImageRGB p0 = tracer.render_uniform(w, h, 150, opt);
  TraceOptions second = opt;
  second.pass = 1;
  const ImageRGB p1 = tracer.render_uniform(w, h, 150, second);
  size_t differ = 0, same_as_first = 0;
  for (size_t i = 0; i < all.size(); ++i) {
    const vec3 v =
        vec3((150.0 * glm::dvec3(p0.pixels[i]) + 150.0 * glm::dvec3(p1.pixels[i])) / 300.0);
    differ += v != all.pixels[i];
    same_as_first += p0.pixels[i] == p1.pixels[i];
  }
  EXPECT_EQ(differ, 0u);
  EXPECT_LT(same_as_first, all.size() / 10) << "pass 1 must draw other numbers than pass 0";
}

TEST(Estimators, NeeMisAgreesWithBsdfSamplingOnly) {
  Scene scene = glossy_room();
  Tracer tracer(scene);
  TraceOptions a;
  a.seed = 1;
  a.max_depth = 4;
  TraceOptions b = a;
  b.seed = 2;
  b.light_sampling = LightSampling::kBsdfOnly;
  const ImageRGB ia = tracer.render_uniform(48, 48, 64, a);
  const ImageRGB ib = tracer.render_uniform(48, 48, 64, b);
  for (int c = 0; c < 3; ++c) {
    const MeanAndError ma = image_mean(ia, c), mb = image_mean(ib, c);
    const test::PairedDifference d = test::paired_difference(ia, ib, c);
    const double mean_d = d.mean, se_d = d.se;
    // Its power first: at 3 standard errors it must see a bias of 2 % of the mean (it sees
    // 1.5 to 1.7 %), or agreeing within noise would say nothing.
    ASSERT_LT(3 * se_d, 0.02 * ma.mean) << "channel " << c << ": too noisy to test";
    EXPECT_LT(std::abs(mean_d), 3 * se_d)
        << "channel " << c << ": " << ma.mean << " vs " << mb.mean;
    EXPECT_GT(ma.mean, 0.01);
  }
}

TEST(Determinism, SameImageWithOneAndTwoThreads) {
  Scene scene = glossy_room();
  Tracer tracer(scene);
  TraceOptions one;
  one.seed = 9;
  one.threads = 1;
  TraceOptions two = one;
  two.threads = 2;
  const ImageRGB a = tracer.render_uniform(40, 30, 4, one);
  const ImageRGB b = tracer.render_uniform(40, 30, 4, two);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.pixels.data(), b.pixels.data(), a.size() * sizeof(vec3)), 0);
  TraceOptions other = one;
  other.seed = 10;
  const ImageRGB c = tracer.render_uniform(40, 30, 4, other);
  EXPECT_NE(std::memcmp(a.pixels.data(), c.pixels.data(), a.size() * sizeof(vec3)), 0)
      << "a different seed must give different noise";
}

TEST(SampleCounts, PerPixelCountsAreHonoured) {
  const test::PlaneUnderLight p = test::plane_under_light(1.f);
  Tracer tracer(p.scene);
  ImageU8 counts(32, 32);
  uint64_t total = 0;
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x) {
      counts.at(x, y) = uint8_t(x < 4 ? 0 : 1 + (x + y) % 16);
      total += counts.at(x, y);
    }
  TraceStats stats;
  const ImageRGB img = tracer.render(counts, TraceOptions{}, &stats);
  EXPECT_EQ(stats.samples, total);
  EXPECT_EQ(stats.camera_rays, total);
  for (int y = 0; y < 32; ++y) {
    EXPECT_EQ(img.at(0, y), vec3(0.f)) << "zero samples leave the pixel black";
    EXPECT_GT(img.at(10, y).x, 0.f);
  }
}

// TraceOptions::first_sample continues each pixel's sequence: renders of n1 samples and then n2
// more starting at n1, weighted by their counts, are one render of n1 + n2 (the same samples,
// summed in another order). Independent streams (pass 1) are not.
TEST(SampleCounts, ContinuedRendersAreOneRenderOfTheTotal) {
  const test::PlaneUnderLight p = test::plane_under_light(1.f);
  Tracer tracer(p.scene);
  const int w = 24, h = 24;
  ImageU8 first(w, h), more(w, h), all(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      first.at(x, y) = uint8_t(1 + (x * 7 + y) % 5);
      more.at(x, y) = uint8_t((x + 3 * y) % 9);
      all.at(x, y) = uint8_t(first.at(x, y) + more.at(x, y));
    }
  TraceOptions o;
  o.seed = 11;
  const ImageRGB a = tracer.render(first, o);
  TraceOptions c = o;
  c.first_sample = &first;
  const ImageRGB b = tracer.render(more, c);
  const ImageRGB whole = tracer.render(all, o);
  TraceOptions independent = o;
  independent.pass = 1;
  const ImageRGB other = tracer.render(more, independent);
  double differs = 0;
  for (size_t i = 0; i < whole.size(); ++i) {
    const float n1 = first.pixels[i], n2 = more.pixels[i];
    const vec3 joined = (n1 * a.pixels[i] + n2 * b.pixels[i]) / (n1 + n2);
    for (int k = 0; k < 3; ++k)
      ASSERT_NEAR(joined[k], whole.pixels[i][k], 1e-5f * (1.f + whole.pixels[i][k])) << i;
    const vec3 mixed = (n1 * a.pixels[i] + n2 * other.pixels[i]) / (n1 + n2);
    differs += std::abs(mixed.x - whole.pixels[i].x);
  }
  EXPECT_GT(differs, 1e-3) << "pass 1 should be a stream of its own";
  // Past the sampler's 256 points, or a first-sample image of another size: refused.
  ImageU8 late(w, h, 200), many(w, h, 100);
  c.first_sample = &late;
  EXPECT_THROW(tracer.render(many, c), std::invalid_argument);
  ImageU8 small(2, 2);
  c.first_sample = &small;
  EXPECT_THROW(tracer.render(more, c), std::invalid_argument);
}

TEST(Sampler, PixelPatternsAreStratifiedForEveryCount) {
  for (uint32_t seed : {1u, 77u, 12345u}) {
    for (uint32_t n = 1; n <= 16; ++n) {
      // With 2^k <= n points, every elementary interval of a (0,k,2)-net holds 1 or 2 points.
      int k = 0;
      while ((2u << k) <= n) ++k;
      const uint32_t strata = 1u << k;
      for (int xbits = 0; xbits <= k; ++xbits) {
        const uint32_t nx = 1u << xbits, ny = strata / nx;
        std::vector<int> cell(strata, 0);
        for (uint32_t i = 0; i < n; ++i) {
          const vec2 p = sobol_2d(i, seed);
          ASSERT_GE(p.x, 0.f);
          ASSERT_LT(p.x, 1.f);
          ++cell[std::min(ny - 1, uint32_t(p.y * ny)) * nx + std::min(nx - 1, uint32_t(p.x * nx))];
        }
        for (int c : cell) {
          EXPECT_GE(c, 1) << "n=" << n << " grid " << nx << "x" << ny;
          EXPECT_LE(c, 2) << "n=" << n << " grid " << nx << "x" << ny;
        }
      }
    }
  }
}

// The integrator draws its numbers 16 samples at a time; they must be the points the
// stratification test above checks, and the hashed uniforms must be the documented formula.
TEST(Sampler, LanesMatchTheScalarSequence) {
  for (uint32_t seed : {3u, 991u, 0xdeadbeefu}) {
    for (uint32_t base : {0u, 16u, 240u}) {
      uint32_t index[16], index_rev[16];
      for (uint32_t k = 0; k < 16; ++k) {
        index[k] = base + k;
        index_rev[k] = reverse_bits(index[k] & 255);
      }
      float x[16], y[16], u[16];
      sobol_2d_lanes(index_rev, seed, 16, x, y);
      unstratified_lanes(index, seed, 16, u);
      for (int k = 0; k < 16; ++k) {
        const vec2 p = sobol_2d(index[k], seed);
        EXPECT_EQ(x[k], p.x) << "sample " << index[k];
        EXPECT_EQ(y[k], p.y) << "sample " << index[k];
        EXPECT_EQ(u[k], u32_to_unit_float(hash_u32(seed ^ (index[k] * 0x9e3779b9U))));
        EXPECT_GE(u[k], 0.f);
        EXPECT_LT(u[k], 1.f);
      }
    }
  }
}

// Lanes of different pixels (trace_tile packs samples across pixels): each lane with its own
// seed gives what the one-seed version gives for that seed.
TEST(Sampler, SeededLanesMatchOneSeedPerCall) {
  uint32_t index[16], index_rev[16], seeds[16];
  for (uint32_t k = 0; k < 16; ++k) {
    index[k] = (k * 7) % 5;  // a few samples of each of several pixels
    index_rev[k] = reverse_bits(index[k] & 255);
    seeds[k] = hash_u32(k / 3 + 11);
  }
  float x[16], y[16], u[16];
  sobol_2d_lanes_seeded(index_rev, seeds, 16, x, y);
  unstratified_lanes_seeded(index, seeds, 16, u);
  for (int k = 0; k < 16; ++k) {
    float x1[16], y1[16], u1[16];
    sobol_2d_lanes(index_rev, seeds[k], 16, x1, y1);
    unstratified_lanes(index, seeds[k], 16, u1);
    EXPECT_EQ(x[k], x1[k]) << k;
    EXPECT_EQ(y[k], y1[k]) << k;
    EXPECT_EQ(u[k], u1[k]) << k;
  }
}

// The fast reversal (GFNI where the CPU has it) against the definition, bit by bit.
TEST(Sampler, ReverseBitsMatchesTheDefinition) {
  uint32_t x = 0x12345678U;
  for (int i = 0; i < 100000; ++i) {
    x = hash_u32(x + uint32_t(i));
    uint32_t expected = 0;
    for (int b = 0; b < 32; ++b) expected |= ((x >> b) & 1U) << (31 - b);
    ASSERT_EQ(reverse_bits(x), expected) << std::hex << x;
    ASSERT_EQ(reverse_bits_portable(x), expected) << std::hex << x;
  }
  EXPECT_EQ(reverse_bits(1U), 0x80000000U);
}

}  // namespace
}  // namespace sel
