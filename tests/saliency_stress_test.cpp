// Saliency and allocation under extreme inputs (issue 8): black, constant, single-pixel and
// 1x4096 previews, HDR values up to 1e30, NaN and infinity in colour, depth and motion. The map
// and every channel must be finite and in [0, 1], and the allocation within its bounds, in the
// paper's mapping and in the budget mode, with smoothing and the jump cap.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "saliency/saliency.h"
#include "selective/allocation.h"

namespace sel::saliency {
namespace {

using namespace sel::selective;  // the allocation (src/selective)

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

struct Case {
  std::string name;
  int w, h;
  std::function<vec3(int, int, std::mt19937&)> colour;
  bool model = false;  // depth, motion, ids and screen times too, with extremes of their own
};

void expect_unit(const ImageF& m, const std::string& what) {
  for (size_t i = 0; i < m.pixels.size(); ++i) {
    const float v = m.pixels[i];
    ASSERT_TRUE(std::isfinite(v) && v >= 0.f && v <= 1.f) << what << " pixel " << i << ": " << v;
  }
}

void expect_allocation_in_bounds(const ImageF& map, const std::string& what) {
  for (const AllocationOptions& o : {
           AllocationOptions{},                                  // the paper's mapping
           AllocationOptions{2, 32, 0.f, 0.f, 0, true},          // stretched
           AllocationOptions{1, 16, 4.f, 0.f, 0, false},         // budget
           AllocationOptions{1, 16, 0.f, 1.5f, 3, false},        // smoothed, jump cap
           AllocationOptions{4, 4, 0.f, 0.f, 0, false},          // min = max
       }) {
    AllocationStats st;
    const ImageU8 n = allocate(map, o, {}, &st);
    ASSERT_EQ(n.width, map.width);
    ASSERT_EQ(n.height, map.height);
    uint64_t total = 0;
    for (uint8_t c : n.pixels) {
      ASSERT_GE(int(c), o.min_spp) << what;
      ASSERT_LE(int(c), o.max_spp) << what;
      total += c;
    }
    EXPECT_EQ(total, st.total) << what;
    EXPECT_TRUE(std::isfinite(st.mean)) << what;
    if (o.mean_spp > 0)  // the budget is reachable here, so it is met within a pixel's step
      EXPECT_NEAR(st.mean, o.mean_spp, 0.005 * o.mean_spp + 1.0 / double(n.size())) << what;
  }
}

void run_case(const Case& c) {
  SCOPED_TRACE(c.name);
  std::mt19937 rng(7);
  const size_t n = size_t(c.w) * size_t(c.h);
  std::vector<vec3> rgb(n);
  for (int y = 0; y < c.h; ++y)
    for (int x = 0; x < c.w; ++x) rgb[size_t(y) * c.w + x] = c.colour(x, y, rng);
  std::vector<float> depth;
  std::vector<vec2> motion;
  std::vector<uint32_t> ids;
  // Seconds on screen (finite by contract: compute() rejects infinity).
  std::vector<float> screen_time = {0.f, 1e30f, 3600.f};
  if (c.model) {
    depth.resize(n);
    motion.resize(n);
    ids.resize(n);
    const float depths[] = {kInf, 1e-30f, 1e30f, kNaN, 1.f, -kInf, 0.f};
    const vec2 motions[] = {{0, 0}, {1e30f, 0}, {kNaN, 1}, {kInf, -kInf}, {1e-30f, 1e-30f}};
    for (size_t i = 0; i < n; ++i) {
      depth[i] = depths[rng() % 7];
      motion[i] = motions[rng() % 5];
      ids[i] = uint32_t(rng() % 4);  // 0 background, 1..3 objects
    }
  }
  Input in;
  in.width = c.w;
  in.height = c.h;
  in.rgb = rgb;
  in.depth = depth;
  in.motion = motion;
  in.object_id = ids;
  in.screen_time = c.model ? std::span<const float>(screen_time) : std::span<const float>();
  in.still = !c.model;
  // The classic model, with and without Itti's N(.), and the attention model (the default).
  for (int variant : {0, 1, 2}) {
    Options o = variant < 2 ? Options::classic() : Options{};
    o.fps = 24.f;
    if (variant == 1) o.normalization = Normalization::kItti;
    Engine e;
    Maps maps;
    Stats st;
    ASSERT_NO_THROW(e.compute(in, o, &maps, &st));
    ASSERT_EQ(maps.composite.width, c.w);
    ASSERT_EQ(maps.composite.height, c.h);
    expect_unit(maps.composite, "composite");
    for (int ch = 0; ch < kChannelCount; ++ch)
      if (!maps.channel[size_t(ch)].empty())
        expect_unit(maps.channel[size_t(ch)], std::string(kChannelNames[size_t(ch)]));
    expect_allocation_in_bounds(maps.composite, "allocation");
  }
}

const Case kCases[] = {
    {"black", 64, 48, [](int, int, std::mt19937&) { return vec3(0.f); }},
    {"constant", 64, 48, [](int, int, std::mt19937&) { return vec3(0.5f); }},
    {"constant 1e30", 64, 48, [](int, int, std::mt19937&) { return vec3(1e30f); }},
    {"single pixel", 1, 1, [](int, int, std::mt19937&) { return vec3(1e30f, 0.f, kNaN); }},
    {"1x4096", 1, 4096, [](int, int y, std::mt19937&) { return vec3(float(y % 7) * 0.1f); }},
    {"4096x1", 4096, 1, [](int x, int, std::mt19937&) { return vec3(float(x % 5), 0.f, 1e30f); }},
    {"HDR 1e-30 to 1e30", 96, 64,
     [](int, int, std::mt19937& r) {
       std::uniform_real_distribution<float> e(-30.f, 30.f);
       return vec3(std::pow(10.f, e(r)), std::pow(10.f, e(r)), std::pow(10.f, e(r)));
     }},
    {"all NaN", 32, 32, [](int, int, std::mt19937&) { return vec3(kNaN); }},
    {"all +inf", 32, 32, [](int, int, std::mt19937&) { return vec3(kInf); }},
    {"NaN, infinities and 1e30 mixed", 80, 60,
     [](int x, int y, std::mt19937&) {
       const float v[] = {kNaN, kInf, -kInf, 1e30f, -1e30f, 0.f, 0.3f};
       return vec3(v[(x + y) % 7], v[(x * 3 + y) % 7], v[(x + 5 * y) % 7]);
     }},
    {"model buffers at their extremes", 64, 48,
     [](int x, int y, std::mt19937&) { return vec3(float((x ^ y) & 1), 0.2f, 0.7f); }, true},
    {"everything extreme", 48, 40,
     [](int x, int, std::mt19937&) { return x % 2 ? vec3(kNaN) : vec3(1e30f); }, true},
};

TEST(SaliencyStress, ExtremePreviewsGiveMapsInTheUnitRangeAndBoundedAllocations) {
  for (const Case& c : kCases) run_case(c);
}

// A map from elsewhere (--map FILE) may hold anything: NaN, infinities, negative values and
// values above 1 still give counts within the bounds (NaN and negatives as 0, above 1 as 1).
TEST(SaliencyStress, AllocationOfAnArbitraryMapStaysInBounds) {
  ImageF m(6, 4);
  const float v[] = {kNaN, kInf, -kInf, -1.f, 2.f, 1e30f, 0.5f, 0.f};
  for (size_t i = 0; i < m.pixels.size(); ++i) m.pixels[i] = v[i % 8];
  expect_allocation_in_bounds(m, "arbitrary map");
  const ImageU8 n = allocate(m, AllocationOptions{});
  EXPECT_EQ(n.pixels[0], 1);   // NaN
  EXPECT_EQ(n.pixels[1], 16);  // +inf
  EXPECT_EQ(n.pixels[2], 1);   // -inf
  EXPECT_EQ(n.pixels[3], 1);   // -1
  EXPECT_EQ(n.pixels[4], 16);  // 2
  EXPECT_EQ(n.pixels[6], 9);   // 1 + round(0.5 * 15) = 9 (7.5 rounds to 8)
}

}  // namespace
}  // namespace sel::saliency
