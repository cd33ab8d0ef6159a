// Temporal stability of a rendered sequence against its references (docs/denoise.md,
// "Temporal stability"): the flicker of frames d_t against references r_t is the RMSE of
// (d_t - d_{t-1}) - (r_t - r_{t-1}) over every pixel and every consecutive pair, the change
// between frames that the converged animation does not have. Printed in linear RGB and in
// display luma (what the PNG shows). A measuring tool, not a ctest.
//
//   flicker_bench REFERENCE_PATTERN SEQUENCE_PATTERN... --frames A-B
//
// Patterns name a file per frame with a run of # for the frame number (as render's --out).
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "core/image_io.h"
#include "eval/image_metrics.h"

using namespace sel;

namespace {

std::string frame_path(const std::string& pattern, int frame) {
  const size_t a = pattern.find('#');
  if (a == std::string::npos) return pattern;
  size_t b = a;
  while (b < pattern.size() && pattern[b] == '#') ++b;
  std::string n = std::to_string(frame);
  while (n.size() < b - a) n = "0" + n;
  return pattern.substr(0, a) + n + pattern.substr(b);
}

struct Flicker {
  double linear = 0, luma = 0;
};

Flicker flicker(const std::string& ref, const std::string& seq, int first, int last) {
  double s_lin = 0, s_luma = 0;
  size_t n_lin = 0, n_luma = 0;
  ImageRGB r0 = read_rgb(frame_path(ref, first)), d0 = read_rgb(frame_path(seq, first));
  ImageF ry0 = display_luminance(r0), dy0 = display_luminance(d0);
  for (int f = first + 1; f <= last; ++f) {
    const ImageRGB r1 = read_rgb(frame_path(ref, f)), d1 = read_rgb(frame_path(seq, f));
    const ImageF ry1 = display_luminance(r1), dy1 = display_luminance(d1);
    for (size_t i = 0; i < r1.size(); ++i) {
      const vec3 e = (d1.pixels[i] - d0.pixels[i]) - (r1.pixels[i] - r0.pixels[i]);
      s_lin += double(glm::dot(e, e));
      n_lin += 3;
      const double ey =
          double(dy1.pixels[i] - dy0.pixels[i]) - double(ry1.pixels[i] - ry0.pixels[i]);
      s_luma += ey * ey;
      ++n_luma;
    }
    r0 = r1, d0 = d1, ry0 = ry1, dy0 = dy1;
  }
  return {std::sqrt(s_lin / double(n_lin)), std::sqrt(s_luma / double(n_luma))};
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> patterns;
  int first = -1, last = -1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--frames" && i + 1 < argc) {
      std::sscanf(argv[++i], "%d-%d", &first, &last);
    } else {
      patterns.push_back(a);
    }
  }
  if (patterns.size() < 2 || first < 0 || last <= first) {
    std::fprintf(stderr, "usage: %s REFERENCE_PATTERN SEQUENCE_PATTERN... --frames A-B\n", argv[0]);
    return 2;
  }
  try {
    for (size_t k = 1; k < patterns.size(); ++k) {
      const Flicker f = flicker(patterns[0], patterns[k], first, last);
      std::printf("%-60s flicker linear RGB %.6f  display luma %.6f\n", patterns[k].c_str(),
                  f.linear, f.luma);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
