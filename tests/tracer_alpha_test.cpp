// Alpha masks (glTF alphaMode MASK) in the path tracer, against the geometry worked out by hand:
// a checkerboard of alpha 0 and 1 on a quad must let camera rays through to the wall behind
// exactly on its clear texels, and shadow rays through to the floor exactly under them, for
// static and instanced (animated) objects alike. The expected hit or shadow of each pixel comes
// from a ray-plane intersection and the checker's definition (tracer_test_scenes.h), not from
// Texture or the tracer. Pixels within a small margin of a texel edge are left out: there the
// answer depends on rounding, not on the mask.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "tracer/tracer.h"
#include "tracer_test_scenes.h"

namespace sel {
namespace {

constexpr int kN = 4;  // checker texels a side

// Per pixel, the tracer's primary hit against wall_behind_quad_expected; returns the number of
// pixels compared (those not at an edge).
int expect_primary_hits_follow_mask(const Scene& scene, int frame, bool masked) {
  constexpr int kW = 96, kH = 96;
  Tracer tracer(scene);
  tracer.set_frame(scene.frame_view(frame));
  const std::vector<Tracer::PrimaryHit> hits = tracer.primary_hits(kW, kH);
  const test::CheckerMask mask{kN};
  int compared = 0, wrong = 0, quad = 0, wall = 0;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const Tracer::PrimaryHit& h = hits[size_t(y) * kW + size_t(x)];
      int expected = test::wall_behind_quad_expected(mask, h.dir, 1e-4);
      if (!masked && expected == 0 && std::abs(h.dir.x / h.dir.z) < 0.5f &&
          std::abs(h.dir.y / h.dir.z) < 0.5f)
        expected = 1;  // opaque: the clear texels block too
      if (expected < 0) continue;
      ++compared;
      quad += expected == 1;
      wall += expected == 0;
      if (h.object != expected) {
        if (++wrong <= 5)
          ADD_FAILURE() << "pixel (" << x << ", " << y << "): hit " << h.object << ", expected "
                        << expected;
      }
    }
  EXPECT_EQ(wrong, 0) << "of " << compared;
  EXPECT_GT(quad, 500);  // both outcomes well represented
  EXPECT_GT(wall, 500);
  return compared;
}

TEST(AlphaMask, PrimaryHitsSeeTheWallThroughClearTexels) {
  const Scene scene = test::wall_behind_quad(test::masked_white(0), test::alpha_checker(kN));
  const int n = expect_primary_hits_follow_mask(scene, 0, true);
  EXPECT_GT(n, 96 * 96 * 9 / 10);  // the margin leaves out few pixels
}

TEST(AlphaMask, InstancedObjectsAreMaskedToo) {
  const Scene scene =
      test::wall_behind_quad(test::masked_white(0), test::alpha_checker(kN), /*animated=*/true);
  ASSERT_TRUE(scene.objects[1].animated());
  expect_primary_hits_follow_mask(scene, 0, true);
  expect_primary_hits_follow_mask(scene, 1, true);
}

TEST(AlphaMask, OpaqueIgnoresAlpha) {
  Material m = test::masked_white(0);
  m.alpha_cutoff = -1.f;  // what OPAQUE loads as
  expect_primary_hits_follow_mask(test::wall_behind_quad(m, test::alpha_checker(kN)), 0, false);
}

// The factor's alpha multiplies the texture's: at 0.4 against a cutoff of 0.5 even the opaque
// texels are cut, and without a texture a factor below the cutoff hides the whole material.
TEST(AlphaMask, FactorScalesTheTexturesAlpha) {
  for (const bool textured : {true, false}) {
    Material m = test::masked_white(textured ? 0 : -1);
    m.alpha = 0.4f;
    const Scene scene = test::wall_behind_quad(m, test::alpha_checker(kN));
    Tracer tracer(scene);
    tracer.set_frame(scene.frame_view(0));
    for (const Tracer::PrimaryHit& h : tracer.primary_hits(32, 32))
      EXPECT_EQ(h.object, 0) << (textured ? "textured" : "untextured");
  }
}

// Without uvs the texture's mean alpha (here 1/2) decides for the whole mesh, as its mean
// colour stands in for the colour: cutoff 0.5 keeps it, 0.6 cuts it.
TEST(AlphaMask, WithoutUvsTheMeanAlphaDecides) {
  for (const float cutoff : {0.5f, 0.6f}) {
    Scene scene = test::wall_behind_quad(test::masked_white(0, cutoff), test::alpha_checker(kN));
    scene.objects[1].mesh.uvs.clear();
    Tracer tracer(scene);
    tracer.set_frame(scene.frame_view(0));
    const std::vector<Tracer::PrimaryHit> hits = tracer.primary_hits(32, 32);
    EXPECT_EQ(hits[16 * 32 + 16].object, cutoff <= 0.5f ? 1 : 0) << cutoff;
  }
}

// Direct light only (max_depth 1, black background, nothing else emits): a floor pixel is
// exactly 0 where the square shadows it and bright where the light passes a clear texel or
// misses the square. The floor's lit radiance is kd I cos / (pi d^2) >= 0.5 8 0.5 / (pi 17)
// = 0.037 at the view's corners (d^2 <= 16 + 2 1.2^2), so "lit" is tested as > 0.01.
void expect_shadow_follows_mask(const Scene& scene, int frame) {
  constexpr int kSize = 48;
  Tracer tracer(scene);
  tracer.set_frame(scene.frame_view(frame));
  TraceOptions opt;
  opt.max_depth = 1;
  const ImageRGB img = tracer.render_uniform(kSize, kSize, 16, opt);
  const CameraBasis basis(scene.camera.at(float(frame)), kSize, kSize);
  const test::CheckerMask mask{kN};
  // A pixel's footprint on the floor is 2.4 / 48 = 0.05 wide; its jittered samples stay within it.
  const double margin = 0.04;
  int lit = 0, dark = 0, wrong = 0;
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      const vec3 d = basis.direction(float(x) + 0.5f, float(y) + 0.5f);
      const double t = 1.5 / -d.y;
      const int expected = test::light_through_mask_lit(mask, t * d.x, t * d.z, margin);
      if (expected < 0) continue;
      const float v = img.at(x, y).g;
      const bool ok = expected ? v > 0.01f : v == 0.f;
      (expected ? lit : dark) += 1;
      if (!ok && ++wrong <= 5)
        ADD_FAILURE() << "pixel (" << x << ", " << y << "): " << v << ", expected "
                      << (expected ? "lit" : "dark");
    }
  EXPECT_EQ(wrong, 0);
  EXPECT_GT(lit, 300);
  EXPECT_GT(dark, 100);
  std::printf("frame %d: %d lit and %d shadowed pixels as the mask says\n", frame, lit, dark);
}

TEST(AlphaMask, ShadowsHaveHolesUnderClearTexels) {
  expect_shadow_follows_mask(test::light_through_mask(test::alpha_checker(kN)), 0);
}

TEST(AlphaMask, InstancedShadowsHaveHolesToo) {
  const Scene scene = test::light_through_mask(test::alpha_checker(kN), /*animated=*/true);
  expect_shadow_follows_mask(scene, 1);
}

// A masked emitter lights only through its opaque texels: the floor under a checker-masked
// panel must be what it is under the same panel with the checker as its emission texture
// (white where opaque, black where clear), another code path of the tracer. Direct light only
// and the same seed: both draw the same points on the panel, which emit 1 or 0 in both, so the
// images agree to rounding; light sampling that ignored the mask would double the light.
TEST(AlphaMask, MaskedEmittersLightOnlyThroughOpaqueTexels) {
  const auto scene = [](bool masked) {
    Scene s;
    s.textures.push_back(test::alpha_checker(kN));
    Texture& t = s.textures[0];
    if (!masked)
      for (size_t i = 0; i < t.rgba.size(); i += 4) {
        const uint8_t a = t.rgba[i + 3];
        t.rgba[i] = t.rgba[i + 1] = t.rgba[i + 2] = a;
        t.rgba[i + 3] = 255;
      }
    const uint32_t grey = test::add_material(s, test::plastic(vec3(0.5f)));
    Material lamp = test::light(vec3(2.f));
    if (masked) {
      lamp.colour_texture = 0;
      lamp.alpha_cutoff = 0.5f;
    } else {
      lamp.emission_texture = 0;
    }
    const uint32_t l = test::add_material(s, lamp);
    Mesh floor, panel;
    test::add_quad(floor, {-3, 0, -3}, {-3, 0, 3}, {3, 0, 3}, {3, 0, -3}, grey);  // +y
    test::add_quad(panel, {-0.5f, 1, -0.5f}, {0.5f, 1, -0.5f}, {0.5f, 1, 0.5f}, {-0.5f, 1, 0.5f},
                   l);  // faces down
    panel.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    s.objects.push_back(test::make_object("floor", std::move(floor)));
    s.objects.push_back(test::make_object("panel", std::move(panel)));
    const float fov = 2.f * std::atan(1.f / 0.5f) * 180.f / kPi;
    s.camera.keys = {{0.f, Camera{vec3(0.f, 0.5f, 0.f), vec3(0.f), vec3(0.f, 0.f, 1.f), fov}}};
    return s;
  };
  const Scene masked = scene(true), textured = scene(false);
  TraceOptions opt;
  opt.max_depth = 1;
  Tracer tm(masked), tt(textured);
  const ImageRGB a = tm.render_uniform(32, 32, 16, opt), b = tt.render_uniform(32, 32, 16, opt);
  double sum_a = 0, sum_b = 0, worst = 0;
  for (size_t i = 0; i < a.pixels.size(); ++i) {
    sum_a += a.pixels[i].g;
    sum_b += b.pixels[i].g;
    worst = std::max(worst, double(std::abs(a.pixels[i].g - b.pixels[i].g)));
  }
  EXPECT_GT(sum_b, 0.0);
  EXPECT_NEAR(sum_a, sum_b, 1e-4 * sum_b);
  EXPECT_LT(worst, 1e-4 * sum_b / double(a.pixels.size()) * 10);
}

}  // namespace
}  // namespace sel

// ---- BLEND: coverage (stochastic transparency)
// ---------------------------------------------------

namespace sel {
namespace {

// A quad that only emits white (radiance 1), with coverage `alpha`, filling the view in front of
// a red sky: each camera ray sees the quad with probability alpha, so green is alpha.
Scene blended_quad(float alpha, bool animated) {
  Scene s;
  Material lamp = test::light(vec3(1.f));
  lamp.alpha = alpha;
  lamp.alpha_blend = true;
  lamp.alpha_cutoff = 0.5f;  // what gltf_load sets for the preview; the tracer ignores it
  const uint32_t m = test::add_material(s, lamp);
  Mesh q;
  test::add_quad(q, {4, -4, 1}, {-4, -4, 1}, {-4, 4, 1}, {4, 4, 1}, m);  // faces -z
  s.objects.push_back(test::make_object("veil", std::move(q)));
  if (animated) {
    s.objects[0].track.keys.push_back({1.f, Transform{}});
    s.frame_count = 2;
  }
  s.background = vec3(1.f, 0.f, 0.f);
  s.camera.keys = {{0.f, Camera{vec3(0.f), vec3(0.f, 0.f, 1.f), vec3(0.f, 1.f, 0.f), 40.f}}};
  return s;
}

TEST(AlphaBlend, ThirtyPercentCoverageShowsThirtyPercentOfTheSurface) {
  for (const bool animated : {false, true}) {
    const Scene s = blended_quad(0.3f, animated);
    Tracer tracer(s);
    tracer.set_frame(s.frame_view(0));
    TraceOptions o;
    o.seed = 4;
    const int w = 32, h = 32, spp = 16;
    const ImageRGB img = tracer.render_uniform(w, h, spp, o);
    double g = 0, r = 0;
    for (const vec3& c : img.pixels) g += c.g, r += c.r;
    const double n = double(w * h * spp);
    g /= double(img.size());
    r /= double(img.size());
    // Each sample's green is 1 with probability 0.3: the mean's standard error is
    // sqrt(0.21 / n) = 0.0036; 4 of them.
    const double se = std::sqrt(0.3 * 0.7 / n);
    ASSERT_LT(4 * se, 0.02);
    EXPECT_NEAR(g, 0.3, 4 * se) << (animated ? "instanced" : "static");
    EXPECT_NEAR(r, 1.0, 1e-6);  // red behind, white in front: red is 1 either way
    // The same seed gives the same image (the coin is a hash of the ray).
    EXPECT_EQ(tracer.render_uniform(w, h, spp, o).pixels, img.pixels);
  }
}

TEST(AlphaBlend, AHalfCoveredLampLightsAsAHalfBrightOne) {
  // Next-event estimation weighs the lamp by its coverage, BSDF-sampled rays meet it with
  // that probability: the floor under a half-covered lamp equals the floor under a lamp of half
  // the radiance, both ways of sampling.
  test::PlaneUnderLight blended = test::plane_under_light(1.f);
  test::PlaneUnderLight half = test::plane_under_light(1.f);
  for (Material& m : blended.scene.materials)
    if (m.type == MaterialType::Light) {
      m.alpha = 0.5f;
      m.alpha_blend = true;
      m.alpha_cutoff = 0.5f;
      m.two_sided = true;
    }
  for (Material& m : half.scene.materials)
    if (m.type == MaterialType::Light) {
      m.emission *= 0.5f;
      m.two_sided = true;
    }
  for (const LightSampling ls : {LightSampling::kNeeMis, LightSampling::kBsdfOnly}) {
    TraceOptions o;
    o.light_sampling = ls;
    o.seed = 11;
    Tracer a(blended.scene), b(half.scene);
    // BSDF sampling finds the small lamp rarely: it takes more samples for the same power.
    const int spp = ls == LightSampling::kNeeMis ? 256 : 4096;
    const ImageRGB ia = a.render_uniform(16, 16, spp, o), ib = b.render_uniform(16, 16, spp, o);
    // Pixel by pixel, the difference: the falloff cancels, its spread is the two renders' noise.
    double md = 0, m2d = 0, mb = 0;
    for (size_t i = 0; i < ia.size(); ++i) {
      const double d = double(ia.pixels[i].g) - double(ib.pixels[i].g);
      md += d;
      m2d += d * d;
      mb += ib.pixels[i].g;
    }
    const double n = double(ia.size());
    md /= n, mb /= n;
    const double se = std::sqrt(std::max(0.0, m2d / n - md * md) / n);
    const char* which = ls == LightSampling::kNeeMis ? "NEE" : "BSDF";
    ASSERT_LT(4 * se, 0.05 * mb) << "too few samples for a 5 % test: " << which;
    EXPECT_LT(std::abs(md), 4 * se) << which;
  }
}

}  // namespace
}  // namespace sel
