// Every bundled scene loads, builds and renders without a NaN or infinite pixel (small size),
// at its first and last frame.
#include <gtest/gtest.h>

#include <filesystem>

#include "core/scene_load.h"
#include "tracer/tracer.h"

namespace sel {
namespace {

class BundledScene : public ::testing::TestWithParam<std::string> {};

TEST_P(BundledScene, RendersFinitePixels) {
  const std::string path = std::string(SELECTIVE_SOURCE_DIR) + "/scenes/" + GetParam() + ".json";
  std::vector<std::string> warnings;
  const Scene scene = load_scene(path, {}, &warnings);
  EXPECT_TRUE(warnings.empty()) << warnings.front();
  Tracer tracer(scene);
  for (int frame : {0, scene.frame_count - 1}) {
    tracer.set_frame(scene.frame_view(frame));
    TraceOptions opt;
    opt.max_depth = 8;
    TraceStats stats;
    const ImageRGB img = tracer.render_uniform(48, 36, 4, opt, &stats);
    EXPECT_EQ(stats.nonfinite_samples, 0u) << "frame " << frame;
    double sum = 0;
    for (const vec3& p : img.pixels) {
      ASSERT_TRUE(is_finite(p)) << "frame " << frame;
      ASSERT_GE(std::min({p.x, p.y, p.z}), 0.f);
      sum += luminance(p);
    }
    // A lit scene: the mean is neither black nor blown out.
    const double mean = sum / double(img.size());
    EXPECT_GT(mean, 0.01) << "frame " << frame;
    EXPECT_LT(mean, 10.0) << "frame " << frame;
  }
}

INSTANTIATE_TEST_SUITE_P(Scenes, BundledScene,
                         ::testing::Values("cornell", "test_room", "corridor", "tables",
                                           "kitchen"));

// The set above is every scene in scenes/: a new scene must be added here.
TEST(BundledScene, ListCoversTheFolder) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(SELECTIVE_SOURCE_DIR "/scenes"))
    n += e.path().extension() == ".json";
  EXPECT_EQ(n, 5);
}

}  // namespace
}  // namespace sel
