// SelectivePipeline::rendered_map (render --adaptive's re-map from its first pass): the frame's
// own map with a render's colour in place of the preview's, so the same colour gives the same map
// (the model, depth, motion, ids and time on screen are the frame's), a different colour moves
// it, and asking before any map was computed is refused.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "core/scene_load.h"
#include "selective/pipeline.h"

namespace sel::app {

using namespace sel::selective;  // the method (src/selective)
namespace {

constexpr int kW = 64, kH = 48;

Scene bundled(const char* name) {
  return load_scene(std::string(SELECTIVE_SOURCE_DIR) + "/scenes/" + name);
}

double max_difference(const ImageF& a, const ImageF& b) {
  double d = 0;
  for (size_t i = 0; i < a.size(); ++i)
    d = std::max(d, double(std::fabs(a.pixels[i] - b.pixels[i])));
  return d;
}

TEST(RenderedMap, ThePreviewsColourGivesTheFramesMapWithItsTimeOnScreen) {
  // An animation with habituation: the frame's map counts the seconds each object has been on
  // screen, which the judge (no time on screen) does not, so the two differ and the re-map must
  // be the frame's.
  const Scene scene = bundled("test_room.json");
  saliency::Options model;
  model.fps = scene.fps;
  SelectivePipeline pipeline(scene, kW, kH, model, selective::AllocationOptions{});
  const int f = 30;
  pipeline.start(f);
  SelectiveFrame sf;
  pipeline.frame(f, &sf, nullptr, false);
  const ImageF& frame_map = pipeline.maps().composite;
  const ImageF again = pipeline.rendered_map(pipeline.buffers().colour);
  ASSERT_EQ(again.width, kW);
  ASSERT_EQ(again.height, kH);
  EXPECT_LT(max_difference(again, frame_map), 1e-6);
  EXPECT_GT(max_difference(pipeline.judging_map(pipeline.buffers().colour), frame_map), 1e-3);
}

TEST(RenderedMap, ABrightPatchInTheColourDrawsTheMap) {
  const Scene scene = bundled("cornell.json");
  SelectivePipeline pipeline(scene, kW, kH, saliency::Options{}, selective::AllocationOptions{});
  pipeline.start(0);
  SelectiveFrame sf;
  pipeline.frame(0, &sf, nullptr, false);
  // A saturated red patch in a grey frame, at A or at B: each region is more salient in the map
  // of the colour that has the patch there.
  const int side = 8;
  const std::pair<int, int> a{6, 6}, b{46, 30};
  const auto map_with_patch = [&](std::pair<int, int> at) {
    std::vector<vec3> colour(pipeline.buffers().colour.size(), vec3(0.3f));
    for (int y = at.second; y < at.second + side; ++y)
      for (int x = at.first; x < at.first + side; ++x)
        colour[size_t(y) * kW + x] = vec3(1.f, 0.f, 0.f);
    return pipeline.rendered_map(colour);
  };
  const auto mean_over = [&](const ImageF& map, std::pair<int, int> at) {
    double s = 0;
    for (int y = at.second; y < at.second + side; ++y)
      for (int x = at.first; x < at.first + side; ++x) s += map.at(x, y);
    return s / (side * side);
  };
  const ImageF with_a = map_with_patch(a), with_b = map_with_patch(b);
  EXPECT_GT(mean_over(with_a, a), 1.5 * mean_over(with_b, a));
  EXPECT_GT(mean_over(with_b, b), 1.5 * mean_over(with_a, b));
}

TEST(RenderedMap, IsRefusedBeforeAMapOrForAnotherSize) {
  const Scene scene = bundled("cornell.json");
  SelectivePipeline pipeline(scene, kW, kH, saliency::Options{}, selective::AllocationOptions{});
  const std::vector<vec3> colour(size_t(kW) * kH, vec3(0.5f));
  EXPECT_THROW(pipeline.rendered_map(colour), std::logic_error);
  pipeline.start(0);
  SelectiveFrame sf;
  pipeline.frame(0, &sf, nullptr, false);
  EXPECT_NO_THROW(pipeline.rendered_map(colour));
  EXPECT_THROW(pipeline.rendered_map(std::vector<vec3>(10, vec3(0.5f))), std::logic_error);
}

}  // namespace
}  // namespace sel::app
