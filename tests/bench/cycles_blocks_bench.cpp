// How close a render of a glTF scene comes to Cycles' render of the same file (docs/scenes.md,
// "Your own scenes"): 10x10-pixel blocks that the geometry covers fully in Cycles' alpha and
// whose Cycles luminance is at least 0.02; per block the ratio of its mean luminance to Cycles';
// the median ratio and the share of blocks within 25 %. A measuring tool, not a ctest (the
// Cycles renders are not in the repository).
//
//   cycles_blocks_bench RENDER.exr CYCLES.exr [--map]
//
// --map prints the blocks as a grid: '.' within 25 %, '-' darker, '+' brighter, ' ' not counted.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "core/image_io.h"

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
    constexpr int kBlock = 10;
    std::vector<double> ratios;
    std::string grid;
    for (int by = 0; by + kBlock <= H; by += kBlock, grid += '\n')
      for (int bx = 0; bx + kBlock <= W; bx += kBlock) {
        double mine = 0, theirs = 0;
        bool covered = true;
        for (int y = by; y < by + kBlock; ++y)
          for (int x = bx; x < bx + kBlock; ++x) {
            covered = covered && c[3].at(x, y) >= 0.999f;
            mine += luminance(img.at(x, y));
            theirs += luminance(vec3(c[0].at(x, y), c[1].at(x, y), c[2].at(x, y)));
          }
        mine /= kBlock * kBlock;
        theirs /= kBlock * kBlock;
        const bool counted = covered && theirs >= 0.02;
        if (counted) ratios.push_back(mine / theirs);
        const double r = mine / theirs;
        grid += !counted ? ' ' : r < 0.75 ? '-' : r > 1.25 ? '+' : '.';
      }
    if (map) std::fputs(grid.c_str(), stdout);
    if (ratios.empty()) {
      std::fprintf(stderr, "no block is covered and lit in %s\n", argv[2]);
      return 1;
    }
    std::vector<double> sorted = ratios;
    std::sort(sorted.begin(), sorted.end());
    const double median = sorted[sorted.size() / 2];
    size_t within = 0;
    for (double r : ratios) within += std::abs(r - 1.0) <= 0.25;
    std::printf("%zu blocks, median ratio %.3f, within 25 %%: %.1f %%\n", ratios.size(), median,
                100.0 * double(within) / double(ratios.size()));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
