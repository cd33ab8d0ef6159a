// How close a render of a glTF scene comes to Cycles' render of the same file (docs/scenes.md,
// "Your own scenes"), by block_luminance_ratios (eval/image_metrics.h): the median ratio of
// 10x10-block luminance to Cycles' and the share of blocks within 25 %. A measuring tool; the
// ctest cross_cycles_test holds the numbers for the files it knows.
//
//   cycles_blocks_bench RENDER.exr CYCLES.exr [--map]
//
// --map prints the blocks as a grid: '.' within 25 %, '-' darker, '+' brighter, ' ' not counted.
#include <cstdio>
#include <string>
#include <vector>

#include "core/image_io.h"
#include "eval/image_metrics.h"

using namespace sel;

int main(int argc, char** argv) {
  const bool map = argc == 4 && std::string(argv[3]) == "--map";
  if (argc != 3 && !map) {
    std::fprintf(stderr, "usage: %s RENDER.exr CYCLES.exr [--map]\n", argv[0]);
    return 2;
  }
  try {
    const ImageRGB img = read_rgb(argv[1]);
    const std::vector<ImageF> c = read_channels(argv[2], {"R", "G", "B", "A"});
    const int W = c[0].width, H = c[0].height;
    if (img.width != W || img.height != H) {
      std::fprintf(stderr, "%s is %dx%d, %s %dx%d\n", argv[1], img.width, img.height, argv[2], W,
                   H);
      return 2;
    }
    ImageRGB ref(W, H);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) ref.at(x, y) = vec3(c[0].at(x, y), c[1].at(x, y), c[2].at(x, y));
    std::string grid;
    const BlockRatios r = block_luminance_ratios(img, ref, c[3], map ? &grid : nullptr);
    if (map) std::fputs(grid.c_str(), stdout);
    if (r.blocks == 0) {
      std::fprintf(stderr, "no block is covered and lit in %s\n", argv[2]);
      return 1;
    }
    std::printf("%zu blocks, median ratio %.3f, within 25 %%: %.1f %%\n", r.blocks, r.median,
                100.0 * r.within_25);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
