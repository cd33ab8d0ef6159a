// Texture sampling against glTF's definitions: wrap modes (repeat, clamp to edge, mirrored
// repeat) on texel indices and on uv, bilinear filtering in linear light (a texel centre gives
// the texel, the midpoint of two texels the mean of their linear values, not of their sRGB
// codes), nearest filtering, and uv that is not a number. The sRGB decoding reference is the
// transfer function of IEC 61966-2-1 written out here.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/texture.h"

namespace sel {
namespace {

double srgb_to_linear(int code) {
  const double c = code / 255.0;
  return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}

// A w x h texture whose texel (x, y) has red code r[y * w + x] (green and blue 0).
Texture red_texture(int w, int h, std::vector<uint8_t> r, TextureWrap wrap = TextureWrap::kRepeat,
                    bool nearest = false) {
  Texture t;
  t.width = w;
  t.height = h;
  t.wrap_u = t.wrap_v = wrap;
  t.nearest = nearest;
  for (uint8_t v : r) t.rgba.insert(t.rgba.end(), {v, 0, 0, 255});
  return t;
}

TEST(TextureWrap, TexelIndicesFollowGltf) {
  // n = 4. Repeat: i mod 4. Clamp: to [0, 3]. Mirrored repeat: period 8, 0 1 2 3 3 2 1 0.
  const int n = 4;
  const int i[] = {-9, -8, -5, -4, -1, 0, 3, 4, 5, 7, 8, 11, 12};
  const int repeat[] = {3, 0, 3, 0, 3, 0, 3, 0, 1, 3, 0, 3, 0};
  const int clamp[] = {0, 0, 0, 0, 0, 0, 3, 3, 3, 3, 3, 3, 3};
  const int mirror[] = {0, 0, 3, 3, 0, 0, 3, 3, 2, 0, 0, 3, 3};
  for (size_t k = 0; k < std::size(i); ++k) {
    EXPECT_EQ(wrap_texel(i[k], n, TextureWrap::kRepeat), repeat[k]) << i[k];
    EXPECT_EQ(wrap_texel(i[k], n, TextureWrap::kClamp), clamp[k]) << i[k];
    EXPECT_EQ(wrap_texel(i[k], n, TextureWrap::kMirror), mirror[k]) << i[k];
  }
}

TEST(TextureWrap, NearestSamplesWrapUvIncludingNegative) {
  const uint8_t c[4] = {10, 80, 160, 240};
  // u -> texel floor(4 u) before wrapping: -0.1 -> -1, -0.3 -> -2, 1.1 -> 4, 1.6 -> 6, 2.3 -> 9.
  const float u[] = {-0.1f, -0.3f, 1.1f, 1.6f, 2.3f};
  const int repeat[] = {3, 2, 0, 2, 1};
  const int clamp[] = {0, 0, 3, 3, 3};
  const int mirror[] = {0, 1, 3, 1, 1};
  const struct {
    TextureWrap mode;
    const int* want;
  } modes[] = {
      {TextureWrap::kRepeat, repeat}, {TextureWrap::kClamp, clamp}, {TextureWrap::kMirror, mirror}};
  for (const auto& m : modes) {
    const Texture t = red_texture(4, 1, {c[0], c[1], c[2], c[3]}, m.mode, true);
    for (size_t k = 0; k < std::size(u); ++k)
      EXPECT_FLOAT_EQ(t.sample({u[k], 0.5f}).r, float(srgb_to_linear(c[m.want[k]])))
          << "u " << u[k] << " mode " << int(m.mode);
  }
}

TEST(TextureWrap, VWrapsByItsOwnMode) {
  Texture t = red_texture(1, 4, {10, 80, 160, 240}, TextureWrap::kRepeat, true);
  t.wrap_v = TextureWrap::kClamp;
  EXPECT_FLOAT_EQ(t.sample({-3.3f, -0.1f}).r, float(srgb_to_linear(10)));  // u repeats
  EXPECT_FLOAT_EQ(t.sample({0.5f, 1.7f}).r, float(srgb_to_linear(240)));   // v clamps
  t.wrap_v = TextureWrap::kMirror;
  EXPECT_FLOAT_EQ(t.sample({0.5f, -0.3f}).r, float(srgb_to_linear(80)));  // row -2 -> 1
}

TEST(TextureBilinear, TexelCentresReturnTheTexel) {
  const std::vector<uint8_t> c = {0, 37, 99, 128, 200, 255};
  const Texture t = red_texture(3, 2, c);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 3; ++x) {
      const vec3 v = t.sample({(x + 0.5f) / 3.f, (y + 0.5f) / 2.f});
      EXPECT_NEAR(v.r, srgb_to_linear(c[size_t(y * 3 + x)]), 1e-6) << x << ", " << y;
      EXPECT_EQ(v.g, 0.f);
      EXPECT_EQ(v.b, 0.f);
    }
}

TEST(TextureBilinear, MidpointIsTheMeanOfLinearValuesNotOfCodes) {
  // Black and white: the linear mean is 0.5; the mean code 127.5 would decode to about 0.21.
  const Texture t = red_texture(2, 1, {0, 255}, TextureWrap::kClamp);
  const float mid = t.sample({0.5f, 0.5f}).r;
  EXPECT_NEAR(mid, 0.5, 1e-6);
  EXPECT_GT(std::abs(mid - srgb_to_linear(128)), 0.2);
  // A quarter of the way from texel 0's centre to texel 1's: weights 3/4 and 1/4.
  const Texture g = red_texture(2, 1, {60, 180}, TextureWrap::kClamp);
  EXPECT_NEAR(g.sample({0.375f, 0.5f}).r, 0.75 * srgb_to_linear(60) + 0.25 * srgb_to_linear(180),
              1e-6);
  // The centre of four texels: their mean.
  const Texture q = red_texture(2, 2, {10, 90, 170, 250}, TextureWrap::kClamp);
  const double mean4 =
      (srgb_to_linear(10) + srgb_to_linear(90) + srgb_to_linear(170) + srgb_to_linear(250)) / 4;
  EXPECT_NEAR(q.sample({0.5f, 0.5f}).r, mean4, 1e-6);
}

TEST(TextureBilinear, EdgesBlendByWrapMode) {
  // uv (0, 0.5) is half a texel left of texel 0's centre: repeat blends in the last texel, clamp
  // holds texel 0, mirror blends texel 0 with its own mirror image (texel 0 again).
  const uint8_t a = 40, b = 220;
  const double la = srgb_to_linear(a), lb = srgb_to_linear(b);
  EXPECT_NEAR(red_texture(2, 1, {a, b}, TextureWrap::kRepeat).sample({0.f, 0.5f}).r,
              0.5 * (la + lb), 1e-6);
  EXPECT_NEAR(red_texture(2, 1, {a, b}, TextureWrap::kClamp).sample({0.f, 0.5f}).r, la, 1e-6);
  EXPECT_NEAR(red_texture(2, 1, {a, b}, TextureWrap::kMirror).sample({0.f, 0.5f}).r, la, 1e-6);
  // Negative uv under repeat: -0.25 is the midpoint of texels 1 and 0 again (period 1).
  EXPECT_NEAR(red_texture(2, 1, {a, b}, TextureWrap::kRepeat).sample({-0.5f, 0.5f}).r,
              0.5 * (la + lb), 1e-6);
  EXPECT_NEAR(red_texture(2, 1, {a, b}, TextureWrap::kRepeat).sample({-0.25f, 0.5f}).r, lb, 1e-6);
}

TEST(TextureNearest, TakesTheTexelUnderUv) {
  const Texture t = red_texture(2, 2, {10, 90, 170, 250}, TextureWrap::kRepeat, true);
  EXPECT_FLOAT_EQ(t.sample({0.01f, 0.01f}).r, float(srgb_to_linear(10)));
  EXPECT_FLOAT_EQ(t.sample({0.49f, 0.01f}).r, float(srgb_to_linear(10)));
  EXPECT_FLOAT_EQ(t.sample({0.51f, 0.01f}).r, float(srgb_to_linear(90)));
  EXPECT_FLOAT_EQ(t.sample({0.2f, 0.7f}).r, float(srgb_to_linear(170)));
  EXPECT_FLOAT_EQ(t.sample({0.99f, 0.99f}).r, float(srgb_to_linear(250)));
}

TEST(TextureSample, NonFiniteUvGivesTexelZeroAndHugeUvStaysInRange) {
  const float inf = std::numeric_limits<float>::infinity();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (bool nearest : {false, true})
    for (TextureWrap mode : {TextureWrap::kRepeat, TextureWrap::kClamp, TextureWrap::kMirror}) {
      const Texture t = red_texture(2, 2, {10, 90, 170, 250}, mode, nearest);
      for (vec2 uv :
           {vec2(nan, 0.5f), vec2(0.5f, nan), vec2(inf, 0.f), vec2(-inf, -inf), vec2(nan, nan)})
        EXPECT_FLOAT_EQ(t.sample(uv).r, float(srgb_to_linear(10)));
      for (vec2 uv : {vec2(1e30f, -1e30f), vec2(-3e38f, 2e20f), vec2(1e7f + 0.3f, 0.1f)}) {
        const float r = t.sample(uv).r;
        EXPECT_TRUE(std::isfinite(r));
        EXPECT_GE(r, float(srgb_to_linear(10)) - 1e-6f);
        EXPECT_LE(r, float(srgb_to_linear(250)) + 1e-6f);
      }
    }
  EXPECT_EQ(Texture{}.sample({0.5f, 0.5f}), vec3(0.f));  // empty: black, no read
}

TEST(TextureSample, MeanIsTheMeanOfLinearTexels) {
  const Texture t = red_texture(2, 2, {10, 90, 170, 250});
  const double mean4 =
      (srgb_to_linear(10) + srgb_to_linear(90) + srgb_to_linear(170) + srgb_to_linear(250)) / 4;
  EXPECT_NEAR(t.mean().r, mean4, 1e-6);
  EXPECT_EQ(t.mean().g, 0.f);
}

// Alpha is stored linear (glTF: the alpha channel is not sRGB-coded), so its bilinear midpoint
// is the mean of the codes / 255, not of their sRGB decodings; nearest takes the texel's; an
// empty texture cuts nothing (1).
TEST(TextureAlpha, LinearBilinearAndNearestAlpha) {
  Texture t = red_texture(2, 1, {0, 0}, TextureWrap::kClamp);
  t.rgba[3] = 0;
  t.rgba[7] = 204;
  const float a0 = 0.f, a1 = 204.f / 255.f;
  EXPECT_NEAR(t.sample_alpha({0.25f, 0.5f}), a0, 1e-6);  // texel centres
  EXPECT_NEAR(t.sample_alpha({0.75f, 0.5f}), a1, 1e-6);
  EXPECT_NEAR(t.sample_alpha({0.5f, 0.5f}), 0.5f * (a0 + a1), 1e-6);  // linear midpoint
  EXPECT_NEAR(t.sample_alpha({0.375f, 0.5f}), 0.75f * a0 + 0.25f * a1, 1e-6);
  EXPECT_NEAR(t.mean_alpha(), 0.5f * (a0 + a1), 1e-6);
  t.nearest = true;
  EXPECT_FLOAT_EQ(t.sample_alpha({0.49f, 0.5f}), a0);
  EXPECT_FLOAT_EQ(t.sample_alpha({0.51f, 0.5f}), a1);
  t.wrap_u = TextureWrap::kRepeat;
  EXPECT_FLOAT_EQ(t.sample_alpha({1.25f, 0.5f}), a0);  // wraps like the colour
  EXPECT_FLOAT_EQ(t.sample_alpha({-0.25f, 0.5f}), a1);
  EXPECT_EQ(Texture{}.sample_alpha({0.5f, 0.5f}), 1.f);
  EXPECT_EQ(Texture{}.mean_alpha(), 1.f);
}

}  // namespace
}  // namespace sel
