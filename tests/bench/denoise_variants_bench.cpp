// The measuring tool behind docs/denoise.md's table of variants: denoises frames written by
// `render --no-denoise --aovs` with a grid of the denoiser's options and prints each variant's
// error against a converged reference (relMSE, SSIM of display luma, PSNR, and the RMSE weighted
// by a map when one is given). Not a ctest and not Google Benchmark: the errors are
// deterministic, and the times are the denoiser's own.
//
//   denoise_variants_bench NOISY_AOVS.exr REFERENCE.exr [MAP.exr] [VARIANT...]
//
// A VARIANT is key=value,... over passes, sl (sigma_luminance), sn (sigma_normal), sz
// (sigma_depth), sal (saliency_strength), out (outlier_ratio); with none, a built-in grid.
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "core/image_io.h"
#include "denoise/denoise.h"
#include "eval/image_metrics.h"

using namespace sel;

namespace {

denoise::Options parse_variant(const std::string& text) {
  denoise::Options o;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const size_t eq = item.find('=');
    if (eq == std::string::npos) continue;
    const std::string k = item.substr(0, eq);
    const float v = std::stof(item.substr(eq + 1));
    if (k == "passes") o.passes = int(v);
    if (k == "sl") o.sigma_luminance = v;
    if (k == "sn") o.sigma_normal = v;
    if (k == "sz") o.sigma_depth = v;
    if (k == "sal") o.saliency_strength = v;
    if (k == "out") o.outlier_ratio = v;
  }
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s NOISY_AOVS.exr REFERENCE.exr [MAP.exr] [VARIANT...]\n",
                 argv[0]);
    return 2;
  }
  try {
    const std::vector<ImageF> ch =
        read_channels(argv[1], {"R", "G", "B", "albedo.R", "albedo.G", "albedo.B", "normal.X",
                                "normal.Y", "normal.Z", "depth.Z", "emitted.R", "emitted.G",
                                "emitted.B", "variance.Y", "samples.Y"});
    const int W = ch[0].width, H = ch[0].height;
    const size_t n = size_t(W) * size_t(H);
    ImageRGB colour(W, H), albedo(W, H), normal(W, H), emitted(W, H);
    ImageF depth = ch[9], m2(W, H);
    ImageU8 counts(W, H);
    for (size_t i = 0; i < n; ++i) {
      colour.pixels[i] = {ch[0].pixels[i], ch[1].pixels[i], ch[2].pixels[i]};
      albedo.pixels[i] = {ch[3].pixels[i], ch[4].pixels[i], ch[5].pixels[i]};
      normal.pixels[i] = {ch[6].pixels[i], ch[7].pixels[i], ch[8].pixels[i]};
      emitted.pixels[i] = {ch[10].pixels[i], ch[11].pixels[i], ch[12].pixels[i]};
      const int k = int(ch[14].pixels[i]);
      counts.pixels[i] = uint8_t(k);
      // Back from the variance of the mean to the mean square: m2 = var (k - 1) + l^2.
      const float l = luminance(colour.pixels[i] - emitted.pixels[i]);
      m2.pixels[i] = ch[13].pixels[i] * float(k > 1 ? k - 1 : 0) + l * l;
    }
    const ImageRGB ref = read_rgb(argv[2]);
    int first_variant = 3;
    ImageF map;
    if (argc > 3 && std::string(argv[3]).find('=') == std::string::npos) {
      map = read_grey(argv[3]);
      first_variant = 4;
    }
    std::vector<std::string> variants;
    for (int i = first_variant; i < argc; ++i) variants.push_back(argv[i]);
    if (variants.empty())
      variants = {"passes=5", "passes=4", "passes=6", "sl=2",  "sl=8",
                  "sn=16",    "sn=256",   "sz=4",     "out=4", "out=64"};
    const auto report = [&](const std::string& name, const ImageRGB& img, double s) {
      std::printf("%-28s relmse %.5f  ssim %.4f  psnr %6.2f", name.c_str(), relmse(img, ref),
                  ssim(display_luminance(img), display_luminance(ref)), psnr(img, ref));
      if (!map.empty()) std::printf("  weighted %.5f", weighted_rmse(img, ref, map));
      std::printf("  %.3f s\n", s);
    };
    report("raw", colour, 0.0);
    for (const std::string& v : variants) {
      denoise::Input in{&colour,  &albedo, &normal, &depth,
                        &emitted, &m2,     &counts, map.empty() ? nullptr : &map};
      denoise::Stats st;
      const ImageRGB out = denoise::denoise(in, parse_variant(v), &st);
      report(v, out, st.seconds);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
