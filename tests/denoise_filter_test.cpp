// The tracer's feature buffers and the denoiser (src/denoise): features against the scene's
// known albedo, normal and distance (direct and through a mirror), their determinism, and the
// denoiser's promises: energy kept on a furnace and a flat-lit plane, texture edges kept, a
// firefly held in its 3x3 neighbourhood, nothing non-finite out, bad input refused.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "denoise/denoise.h"
#include "eval/image_metrics.h"
#include "tracer/tracer.h"
#include "tracer_test_scenes.h"

namespace sel {
namespace {

struct Render {
  ImageRGB colour;
  PixelFeatures features;
  ImageU8 counts;
};

Render render(const Scene& scene, int w, int h, int spp, uint32_t seed = 1, int threads = 0) {
  Tracer tracer(scene);
  TraceOptions o;
  o.seed = seed;
  o.threads = threads;
  Render r;
  r.counts = ImageU8(w, h, uint8_t(spp));
  r.colour = tracer.render(r.counts, o, nullptr, {}, &r.features);
  return r;
}

ImageRGB denoised(const Render& r, const denoise::Options& o = {}, denoise::Stats* st = nullptr) {
  denoise::Input in{&r.colour,           &r.features.albedo,  &r.features.normal, &r.features.depth,
                    &r.features.emitted, &r.features.luma_m2, &r.counts};
  return denoise::denoise(in, o, st);
}

double mean_luminance_of(const ImageRGB& img) {
  double s = 0;
  for (const vec3& c : img.pixels) s += luminance(c);
  return s / double(img.size());
}

TEST(Features, DeterministicWhateverTheThreadsAndTheColourUnchanged) {
  const Scene scene = test::stress_room(1.f, vec3(0.f));
  const Render a = render(scene, 40, 30, 4, 7, 1);
  const Render b = render(scene, 40, 30, 4, 7, 2);
  EXPECT_EQ(a.features.albedo.pixels, b.features.albedo.pixels);
  EXPECT_EQ(a.features.normal.pixels, b.features.normal.pixels);
  EXPECT_EQ(a.features.depth.pixels, b.features.depth.pixels);
  EXPECT_EQ(a.features.luma_m2.pixels, b.features.luma_m2.pixels);
  // Asking for features changes no sample.
  Tracer tracer(scene);
  TraceOptions o;
  o.seed = 7;
  EXPECT_EQ(tracer.render(a.counts, o).pixels, a.colour.pixels);
  // And the buffers hold something: the room is not all background.
  double depth = 0;
  for (float d : a.features.depth.pixels) depth += d;
  EXPECT_GT(depth, 0.0);
}

TEST(Features, ADiffuseFloorSeenDirectly) {
  const test::PlaneUnderLight p = test::plane_under_light(1.f);
  Tracer tracer(p.scene);
  const int w = 32, h = 32;
  const std::vector<Tracer::PrimaryHit> hits = tracer.primary_hits(w, h);
  const Render r = render(p.scene, w, h, 8);
  int checked = 0;
  for (int y = 1; y < h - 1; ++y)
    for (int x = 1; x < w - 1; ++x) {
      const Tracer::PrimaryHit& hit = hits[size_t(y) * w + x];
      if (hit.object != 0) continue;  // the floor
      const vec3 a = r.features.albedo.at(x, y), n = r.features.normal.at(x, y);
      EXPECT_FLOAT_EQ(a.g, p.albedo);
      EXPECT_NEAR(n.y, 1.f, 1e-5f);
      // The mean over the pixel's jittered rays against its centre's distance.
      EXPECT_NEAR(r.features.depth.at(x, y), hit.t, 0.03f * hit.t);
      ++checked;
    }
  EXPECT_GT(checked, 400);
}

TEST(Features, TheSurfaceSeenInAMirror) {
  // Camera at the origin looking along +z at a mirror (reflectance 0.8) at z = 1; behind the
  // camera a diffuse wall (0.5) at z = -2 facing +z. Every pixel sees the wall in the mirror:
  // albedo 0.8 x 0.5, the wall's normal, and a path of 1 + 3.
  Scene s;
  Material mirror;
  mirror.type = MaterialType::Mirror;
  mirror.colour = vec3(0.8f);
  const uint32_t mm = test::add_material(s, mirror);
  const uint32_t wm = test::add_material(s, test::plastic(vec3(0.5f)));
  Mesh m, wall;
  test::add_quad(m, {4, -4, 1}, {-4, -4, 1}, {-4, 4, 1}, {4, 4, 1}, mm);         // faces -z
  test::add_quad(wall, {-9, -9, -2}, {9, -9, -2}, {9, 9, -2}, {-9, 9, -2}, wm);  // faces +z
  s.objects.push_back(test::make_object("mirror", std::move(m)));
  s.objects.push_back(test::make_object("wall", std::move(wall)));
  s.background = vec3(1.f);
  s.camera.keys = {{0.f, Camera{vec3(0.f), vec3(0.f, 0.f, 1.f), vec3(0.f, 1.f, 0.f), 20.f}}};
  const Render r = render(s, 16, 16, 4);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x) {
      EXPECT_NEAR(r.features.albedo.at(x, y).r, 0.4f, 1e-5f);
      EXPECT_NEAR(r.features.normal.at(x, y).z, 1.f, 1e-5f);
      const float centre =
          1.f /
          std::cos(std::atan(std::tan(glm::radians(10.f)) * std::hypot(x - 7.5f, y - 7.5f) / 8.f));
      EXPECT_NEAR(r.features.depth.at(x, y), 4.f * centre, 0.02f);
    }
}

TEST(Features, AnEscapingRayRecordsTheBackgroundAsEmittedLightAndNoSurface) {
  Scene s;
  s.background = vec3(0.3f);
  Mesh tiny;
  test::add_quad(tiny, {-0.01f, -0.01f, 50}, {0.01f, -0.01f, 50}, {0.01f, 0.01f, 50},
                 {-0.01f, 0.01f, 50}, test::add_material(s, test::plastic(vec3(0.5f))));
  s.objects.push_back(test::make_object("speck", std::move(tiny)));
  s.camera.keys = {{0.f, Camera{vec3(0.f), vec3(0.f, 0.f, 1.f), vec3(0.f, 1.f, 0.f), 60.f}}};
  const Render r = render(s, 8, 8, 2);
  EXPECT_EQ(r.features.albedo.at(0, 0), vec3(0.f));
  EXPECT_EQ(r.features.normal.at(0, 0), vec3(0.f));
  EXPECT_EQ(r.features.depth.at(0, 0), 0.f);
  // The background's light is emitted, not scattered: none of it is noise.
  EXPECT_EQ(r.features.emitted.at(0, 0), vec3(0.3f));
  EXPECT_EQ(r.features.luma_m2.at(0, 0), 0.f);
}

TEST(Features, MergeIsTheCountWeightedMean) {
  PixelFeatures a, b;
  for (PixelFeatures* f : {&a, &b}) {
    f->albedo.resize(1, 1);
    f->normal.resize(1, 1);
    f->depth.resize(1, 1);
    f->emitted.resize(1, 1);
    f->luma_m2.resize(1, 1);
  }
  a.depth.pixels[0] = 2.f;
  a.albedo.pixels[0] = vec3(0.2f);
  b.depth.pixels[0] = 6.f;
  b.albedo.pixels[0] = vec3(0.6f);
  PixelFeatures acc;
  merge_features(&acc, ImageU8(1, 1, 0), a, ImageU8(1, 1, 1));
  merge_features(&acc, ImageU8(1, 1, 1), b, ImageU8(1, 1, 3));
  EXPECT_FLOAT_EQ(acc.depth.pixels[0], (2.f + 3 * 6.f) / 4.f);
  EXPECT_FLOAT_EQ(acc.albedo.pixels[0].g, (0.2f + 3 * 0.6f) / 4.f);
  EXPECT_THROW(merge_features(&acc, ImageU8(2, 1, 1), b, ImageU8(1, 1, 1)), std::invalid_argument);
}

TEST(Denoise, KeepsTheEnergyOfAFurnace) {
  const Render r = render(test::furnace_scene(0.7f, 0.5f), 64, 48, 4, 3);
  const double in = mean_luminance_of(r.colour), out = mean_luminance_of(denoised(r));
  EXPECT_NEAR(out, in, 0.005 * in);
}

TEST(Denoise, KeepsTheEnergyOfAFlatLitPlane) {
  const test::PlaneUnderLight p = test::plane_under_light(1.f);
  const Render r = render(p.scene, 64, 64, 4, 5);
  const double in = mean_luminance_of(r.colour), out = mean_luminance_of(denoised(r));
  EXPECT_NEAR(out, in, 0.005 * in);
}

TEST(Denoise, RemovesNoiseFromARoomAndLeavesItsLampAlone) {
  // Shadows, a glossy sphere and indirect light at 4 spp, against 1024.
  const int W = 128, H = 96;
  const Scene scene = test::stress_room(1.f, vec3(0.f));
  const Render r = render(scene, W, H, 4, 5);
  Tracer tracer(scene);
  const ImageRGB ref = tracer.render_uniform(W, H, 1024, TraceOptions{});
  const ImageRGB d = denoised(r);
  // The error of the scattered light (the lamp seen directly is no Monte Carlo estimate: its
  // edge pixels' antialiasing error, the same in both, would dominate).
  // Pixels within 2 of one that saw the lamp are left out: 4 jittered rays miss parts of the
  // lamp that 1024 find, an error that no filter of scattered light can mend.
  const auto near_lamp = [&](int x, int y) {
    for (int dy = -2; dy <= 2; ++dy)
      for (int dx = -2; dx <= 2; ++dx) {
        const int xx = std::clamp(x + dx, 0, W - 1), yy = std::clamp(y + dy, 0, H - 1);
        if (r.features.emitted.at(xx, yy) != vec3(0.f)) return true;
      }
    return false;
  };
  double raw2 = 0, out2 = 0;
  int lamp = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const vec3 e = r.features.emitted.at(x, y);
      // The lamp's own pixels keep their emitted light as it is.
      if (e != vec3(0.f)) EXPECT_GE(d.at(x, y).g, e.g * (1.f - 1e-6f));
      lamp += e != vec3(0.f) && r.colour.at(x, y) == e;
      if (near_lamp(x, y)) continue;
      raw2 += std::pow(double(r.colour.at(x, y).g - ref.at(x, y).g), 2);
      out2 += std::pow(double(d.at(x, y).g - ref.at(x, y).g), 2);
    }
  EXPECT_GT(lamp, 10);
  // Measured 0.66 (0.57 with the normals' exponent at 64, which loses 20 % more relMSE in the
  // tables room): most of what is left is light leaking into the contact shadows under the box
  // and the sphere, whose 4-sample pixels are black beside noisy lit ones (docs/denoise.md,
  // "What it cannot do").
  EXPECT_LT(std::sqrt(out2), 0.7 * std::sqrt(raw2));
  EXPECT_NEAR(mean_luminance_of(d), mean_luminance_of(r.colour), 0.01 * mean_luminance_of(ref));
}

// A floor with an 8x8 checker of colour texture (white and dark grey, nearest texels) under
// flat light: a wide square lamp above it and a grey sky. Each sample's light varies (the lamp
// by next-event estimation, the sky by the bounce), so 4 spp is grainy, while the checker's
// edges are sharp.
Scene checker_floor() {
  Scene s;
  Texture t;
  t.name = "checker";
  t.width = t.height = 8;
  t.nearest = true;
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) {
      const uint8_t v = (x + y) % 2 ? 255 : 60;
      t.rgba.insert(t.rgba.end(), {v, v, v, 255});
    }
  s.textures.push_back(t);
  Material floor = test::plastic(vec3(0.9f));
  floor.colour_texture = 0;
  const uint32_t fm = test::add_material(s, floor);
  const uint32_t lm = test::add_material(s, test::light(vec3(1.5f)));
  Mesh fl;
  test::add_quad(fl, {-1, 0, -1}, {-1, 0, 1}, {1, 0, 1}, {1, 0, -1}, fm);  // faces +y
  fl.uvs = {{0, 0}, {0, 1}, {1, 1}, {1, 0}};
  Mesh lamp;  // faces -y, down to the floor
  test::add_quad(lamp, {-1.5f, 2.f, -1.5f}, {1.5f, 2.f, -1.5f}, {1.5f, 2.f, 1.5f},
                 {-1.5f, 2.f, 1.5f}, lm);
  s.objects.push_back(test::make_object("floor", std::move(fl)));
  s.objects.push_back(test::make_object("lamp", std::move(lamp)));
  s.background = vec3(0.5f);
  s.camera.keys = {
      {0.f, Camera{vec3(0.f, 1.5f, -0.2f), vec3(0.f, 0.f, 0.f), vec3(0.f, 0.f, 1.f), 60.f}}};
  return s;
}

TEST(Denoise, KeepsTextureEdges) {
  const Scene s = checker_floor();
  const Render r = render(s, 96, 96, 4, 9);
  Tracer tracer(s);
  const ImageRGB ref = tracer.render_uniform(96, 96, 2048, TraceOptions{});
  const ImageF ref_y = display_luminance(ref);
  const double raw = ssim(display_luminance(r.colour), ref_y);
  const double out = ssim(display_luminance(denoised(r)), ref_y);
  EXPECT_LT(raw, 0.95) << "the test needs a noisy input";
  EXPECT_GE(out, 0.98) << "raw " << raw;
}

// Synthetic buffers of a flat grey wall: every pixel 4 samples of lighting 0.5 with noise,
// albedo 1, normal +z, depth 1.
Render flat_noise(int w, int h, uint32_t seed) {
  Render r;
  r.colour = ImageRGB(w, h);
  r.counts = ImageU8(w, h, 4);
  r.features.albedo = ImageRGB(w, h, vec3(1.f));
  r.features.normal = ImageRGB(w, h, vec3(0.f, 0.f, 1.f));
  r.features.depth = ImageF(w, h, 1.f);
  r.features.emitted = ImageRGB(w, h);
  r.features.luma_m2 = ImageF(w, h);
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.5f, 0.1f);
  for (size_t i = 0; i < r.colour.size(); ++i) {
    float s = 0, s2 = 0;
    for (int k = 0; k < 4; ++k) {
      const float v = noise(rng);
      s += v;
      s2 += v * v;
    }
    r.colour.pixels[i] = vec3(s / 4);
    r.features.luma_m2.pixels[i] = s2 / 4;
  }
  return r;
}

TEST(Denoise, AFireflyStaysInItsThreeByThreeNeighbourhood) {
  const int w = 48, h = 48, fx = 20, fy = 25;
  const Render clean = flat_noise(w, h, 11);
  Render fire = clean;
  // One of the pixel's four samples was 4e4: its mean is 1e4 and its samples disagree.
  fire.colour.at(fx, fy) = vec3(1e4f);
  fire.features.luma_m2.at(fx, fy) = 4e4f * 4e4f / 4.f;
  const ImageRGB a = denoised(clean), b = denoised(fire);
  float worst = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (std::abs(x - fx) <= 1 && std::abs(y - fy) <= 1) continue;
      worst = std::max(worst, std::abs(a.at(x, y).g - b.at(x, y).g));
    }
  EXPECT_LT(worst, 1e-3f) << "the firefly spread beyond its 3x3 neighbourhood";
  // It is itself pulled towards its neighbours, not kept at 1e4.
  EXPECT_LT(b.at(fx, fy).g, 100.f);
}

TEST(Denoise, NothingNonFiniteComesOut) {
  Render r = flat_noise(32, 32, 5);
  const float inf = std::numeric_limits<float>::infinity(),
              nan = std::numeric_limits<float>::quiet_NaN();
  r.colour.at(3, 3) = vec3(nan);
  r.colour.at(4, 3) = vec3(inf, 0.f, -inf);
  r.features.albedo.at(5, 5) = vec3(nan);
  r.features.normal.at(6, 6) = vec3(inf);
  r.features.depth.at(7, 7) = nan;
  r.features.luma_m2.at(8, 8) = inf;
  r.colour.at(9, 9) = vec3(3e38f);
  r.features.luma_m2.at(9, 9) = inf;
  r.counts.at(10, 10) = 0;
  denoise::Stats st;
  const ImageRGB d = denoised(r, {}, &st);
  for (const vec3& c : d.pixels)
    ASSERT_TRUE(std::isfinite(c.r) && std::isfinite(c.g) && std::isfinite(c.b));
  EXPECT_EQ(st.nonfinite_in, 2u);
  // The pixels around the bad ones are still filtered values near 0.5.
  EXPECT_NEAR(d.at(3, 4).g, 0.5f, 0.05f);
}

TEST(Denoise, ReportsTheShareOfNoiseItLeaves) {
  Render r = flat_noise(32, 32, 8);
  // One pixel faces another way: no neighbour is like it, so it keeps all its noise.
  r.features.normal.at(10, 10) = vec3(1.f, 0.f, 0.f);
  denoise::Options o;
  o.report_remaining = true;
  denoise::Stats st;
  denoised(r, o, &st);
  ASSERT_EQ(st.remaining.width, 32);
  EXPECT_FLOAT_EQ(st.remaining.at(10, 10), 1.f);
  // A flat wall is averaged over many pixels: little of a pixel's noise is left.
  EXPECT_LT(st.remaining.at(20, 20), 0.05f);
  EXPECT_GT(st.remaining.at(20, 20), 0.f);
  // Not asked for, not filled.
  denoise::Stats plain;
  denoised(r, {}, &plain);
  EXPECT_TRUE(plain.remaining.empty());
}

TEST(Denoise, TinyImagesComeThroughWhole) {
  for (const auto& [w, h] : {std::pair{1, 1}, {3, 1}, {1, 5}, {2, 2}}) {
    const Render r = flat_noise(w, h, 3);
    const ImageRGB d = denoised(r);
    ASSERT_EQ(d.width, w);
    ASSERT_EQ(d.height, h);
    for (const vec3& c : d.pixels) EXPECT_NEAR(c.g, 0.5f, 0.2f) << w << "x" << h;
  }
}

TEST(Denoise, RefusesMissingBuffersMismatchedSizesAndBadOptions) {
  Render r = flat_noise(8, 8, 1);
  denoise::Input in{&r.colour,           &r.features.albedo,  &r.features.normal, &r.features.depth,
                    &r.features.emitted, &r.features.luma_m2, &r.counts};
  denoise::Input missing = in;
  missing.normal = nullptr;
  EXPECT_THROW(denoise::denoise(missing), std::invalid_argument);
  const ImageF small(4, 4);
  denoise::Input wrong = in;
  wrong.depth = &small;
  EXPECT_THROW(denoise::denoise(wrong), std::invalid_argument);
  denoise::Options o;
  o.passes = 0;
  EXPECT_THROW(denoise::denoise(in, o), std::invalid_argument);
  o = {};
  o.sigma_luminance = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(denoise::denoise(in, o), std::invalid_argument);
  EXPECT_NO_THROW(denoise::denoise(in));
}

}  // namespace
}  // namespace sel
