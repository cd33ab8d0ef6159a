// core/colour.h: the sRGB curve against IEC 61966-2-1's values, and the false colours the
// commands draw maps with (viridis' ends, hsv's primaries, distinct object colours).
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <tuple>

#include "core/colour.h"

namespace sel {
namespace {

TEST(Colour, SrgbCurveHasTheStandardsKneeAndInverts) {
  EXPECT_FLOAT_EQ(srgb_encode(0.0031308f), 12.92f * 0.0031308f);  // the linear segment's end
  EXPECT_NEAR(srgb_encode(0.5f), 0.735357f, 1e-6f);  // 1.055 0.5^(1/2.4) - 0.055
  EXPECT_NEAR(srgb_decode(0.5f), 0.214041f, 1e-6f);  // ((0.5 + 0.055) / 1.055)^2.4
  for (float v : {0.f, 0.001f, 0.04f, 0.2f, 0.7f, 1.f})
    EXPECT_NEAR(srgb_decode(srgb_encode(v)), v, 1e-6f);
}

TEST(Colour, ViridisRunsFromPurpleToYellowAndClamps) {
  const vec3 lo = viridis(0.f), hi = viridis(1.f);
  EXPECT_NEAR(lo.x, srgb_decode(0.267f), 1e-6f);
  EXPECT_NEAR(lo.z, srgb_decode(0.329f), 1e-6f);
  EXPECT_NEAR(hi.x, srgb_decode(0.993f), 1e-6f);
  EXPECT_NEAR(hi.y, srgb_decode(0.906f), 1e-6f);
  EXPECT_EQ(viridis(-3.f), lo);
  EXPECT_EQ(viridis(7.f), hi);
  EXPECT_EQ(viridis(NAN), lo);
}

TEST(Colour, HsvPrimariesAndGreys) {
  const auto near = [](vec3 a, vec3 b) { return glm::length(a - b) < 1e-5f; };
  EXPECT_TRUE(near(hsv(0.f, 1.f, 1.f), vec3(1, 0, 0)));
  EXPECT_TRUE(near(hsv(1.f / 3.f, 1.f, 1.f), vec3(0, 1, 0)));
  EXPECT_TRUE(near(hsv(2.f / 3.f, 1.f, 1.f), vec3(0, 0, 1)));
  EXPECT_TRUE(near(hsv(0.3f, 0.f, 0.5f), vec3(0.5f)));
}

TEST(Colour, ObjectColoursAreDistinctAndTheBackgroundBlack) {
  EXPECT_EQ(id_colour(0), vec3(0.f));
  std::set<std::tuple<float, float, float>> seen;
  for (uint32_t id = 1; id <= 200; ++id) {
    const vec3 c = id_colour(id);
    EXPECT_GE(std::min({c.x, c.y, c.z}), 0.25f);  // never as dark as the background
    seen.insert({c.x, c.y, c.z});
  }
  EXPECT_EQ(seen.size(), 200u);
}

}  // namespace
}  // namespace sel
