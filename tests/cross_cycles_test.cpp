// glTF files as users have them, against Cycles' renders of the same files (Blender 3.4.1):
// a scene exported by Blender with its defaults, and two Khronos assets taken through Blender
// and relit. Rendered here as the README's comparison says (the file's camera, uniform samples,
// no denoising), each must keep the share of its 10x10 blocks within 25 % of Cycles' luminance,
// and the median ratio, that docs/scenes.md ("Your own scenes") reports, with a little room
// for noise. The files are read in place from ../shared (never copied into the repository);
// without it the tests are skipped.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "core/image_io.h"
#include "core/scene_load.h"
#include "eval/image_metrics.h"
#include "tracer/tracer.h"

namespace sel {
namespace {

namespace fs = std::filesystem;

const fs::path kShared = fs::path(SELECTIVE_SOURCE_DIR) / ".." / "shared";

struct Case {
  const char* glb;     // under ../shared
  const char* cycles;  // Cycles' linear render with alpha (coverage)
  int width, height, spp;
  double median_lo, median_hi, within;  // the bars
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.glb; }

class AgainstCycles : public ::testing::TestWithParam<Case> {};

TEST_P(AgainstCycles, BlocksAreWithinAQuarterOfCycles) {
  const Case& c = GetParam();
  const fs::path glb = kShared / c.glb, ref = kShared / c.cycles;
  if (!fs::exists(glb) || !fs::exists(ref)) GTEST_SKIP() << glb << " or " << ref << " is absent";
  SceneLoadOptions o;
  o.decode_image = decode_image;
  const Scene scene = load_scene(glb.string(), o);
  Tracer tracer(scene);
  tracer.set_frame(scene.frame_view(0));
  TraceOptions to;
  to.seed = 1;
  const ImageRGB img = tracer.render_uniform(c.width, c.height, c.spp, to);
  const std::vector<ImageF> cy = read_channels(ref.string(), {"R", "G", "B", "A"});
  ASSERT_EQ(cy[0].width, c.width);
  ASSERT_EQ(cy[0].height, c.height);
  ImageRGB cycles(c.width, c.height);
  for (int y = 0; y < c.height; ++y)
    for (int x = 0; x < c.width; ++x)
      cycles.at(x, y) = vec3(cy[0].at(x, y), cy[1].at(x, y), cy[2].at(x, y));
  const BlockRatios r = block_luminance_ratios(img, cycles, cy[3]);
  std::printf("%s: %zu blocks, median ratio %.3f, %.1f %% within 25 %%\n", c.glb, r.blocks,
              r.median, 100 * r.within_25);
  ASSERT_GT(r.blocks, 30u);
  EXPECT_GE(r.median, c.median_lo);
  EXPECT_LE(r.median, c.median_hi);
  EXPECT_GE(r.within_25, c.within);
}

// The issue's bars: the Blender scene at 480x320 and 256 spp, a median in 0.9-1.1 and 90 % of
// the blocks within 25 %; the relit assets at 320x240 (128 spp, as Cycles rendered them), a
// median in 0.85-1.15 and 80 %. Measured: 0.949 / 98.7 %, 0.993 / 94.9 %, 0.938 / 91.4 %.
INSTANTIATE_TEST_SUITE_P(
    Files, AgainstCycles,
    ::testing::Values(
        Case{"gltf-blender/blender_scene.glb", "gltf-blender/cycles.exr", 480, 320, 256, 0.9, 1.1,
             0.9},
        Case{"gltf-samples/WaterBottle/WaterBottle_relit.glb",
             "gltf-samples/WaterBottle/WaterBottle_relit.cycles.exr", 320, 240, 128, 0.85, 1.15,
             0.8},
        Case{"gltf-samples/TransmissionRoughnessTest/TransmissionRoughnessTest_relit.glb",
             "gltf-samples/TransmissionRoughnessTest/TransmissionRoughnessTest_relit.cycles.exr",
             320, 240, 128, 0.85, 1.15, 0.8}),
    [](const ::testing::TestParamInfo<Case>& i) {
      const std::string n = fs::path(i.param.glb).stem().string();
      std::string out;
      for (char ch : n) out += std::isalnum(static_cast<unsigned char>(ch)) ? ch : '_';
      return out;
    });

}  // namespace
}  // namespace sel
