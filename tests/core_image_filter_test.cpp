// core/image_filter.h: area resampling against means worked out by hand.
#include <gtest/gtest.h>

#include "core/image_filter.h"

namespace sel {
namespace {

TEST(AreaResample, KeepsAConstantAndTheMean) {
  ImageRGB in(9, 6, vec3(0.25f, 0.5f, 2.f));
  const ImageRGB out = area_resample(in, 6, 4);  // the 1.5x reduction of the 2AFC stimuli
  for (const vec3& v : out.pixels) EXPECT_LT(glm::length(v - vec3(0.25f, 0.5f, 2.f)), 1e-6f);
}

TEST(AreaResample, ThreeToTwoWeighsThePartialPixelsByTheirArea) {
  // One row 0, 1, 2 (red) to two pixels of 1.5 input pixels each: the first is
  // (1 x 0 + 0.5 x 1) / 1.5 = 1/3, the second (0.5 x 1 + 1 x 2) / 1.5 = 5/3.
  ImageRGB in(3, 1);
  for (int x = 0; x < 3; ++x) in.at(x, 0) = vec3(float(x), 0.f, 0.f);
  const ImageRGB out = area_resample(in, 2, 1);
  EXPECT_NEAR(out.at(0, 0).x, 1.0 / 3.0, 1e-6);
  EXPECT_NEAR(out.at(1, 0).x, 5.0 / 3.0, 1e-6);
  // The mean of the image is kept.
  EXPECT_NEAR(0.5 * (out.at(0, 0).x + out.at(1, 0).x), 1.0, 1e-6);
}

}  // namespace
}  // namespace sel
