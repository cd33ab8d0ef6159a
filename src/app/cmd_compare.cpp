// selective compare IMAGE REFERENCE [--map FILE] [--epsilon E] [--json FILE]
//
// Every error metric of IMAGE against REFERENCE, one per line on stdout (and as JSON with
// --json): RMSE and relMSE of linear RGB, PSNR of the display-encoded channels, SSIM of display
// luma, the saliency-weighted RMSE of display luma, and the ratio of mean luminance. The
// weights are --map's (a saliency map, e.g. `selective saliency`'s composite EXR), or else the
// reference's own image-space saliency (R-G, B-Y, luminance, edges with the default options):
// a render is judged by where people look in the reference, not by the map that guided it.
#include <cmath>
#include <cstdio>
#include <string>

#include "app/commands.h"
#include "app/stats_json.h"
#include "core/image_io.h"
#include "eval/image_metrics.h"
#include "saliency/saliency.h"

namespace sel::app {

namespace {

constexpr OptionSpec kOptions[] = {
    {"--map", "FILE", "weights for the weighted RMSE: a saliency map (first channel) of the "
                      "images' size (default: the reference's image-space saliency)"},
    {"--epsilon", "E", "relMSE's epsilon in (a - ref)^2 / (ref^2 + E) (default 0.01)"},
    {"--json", "FILE", "also write the metrics to FILE as JSON"},
    kForceOption,
};

const std::string kHelp =
    "usage: selective compare IMAGE REFERENCE [options]\n\n"
    "Error metrics of IMAGE against REFERENCE (EXR or HDR: linear; PNG or JPEG: sRGB), both\n"
    "the same size: RMSE and relMSE (linear RGB), PSNR (display-encoded RGB, peak 1), SSIM\n"
    "(Wang et al. 2004 on display luma), saliency-weighted RMSE (display luma) and the ratio\n"
    "of mean luminance.\n\noptions:\n";

std::string size_text(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

}  // namespace

int cmd_compare(std::span<const std::string> argv) {
  const ParsedArgs args = parse_args(argv, kOptions);
  if (args.help) {
    std::printf("%s%s", kHelp.c_str(), format_options(kOptions).c_str());
    return kExitOk;
  }
  if (args.positionals.size() != 2)
    throw UsageError("expected IMAGE and REFERENCE, got " +
                     std::to_string(args.positionals.size()) + " file names");
  double epsilon = 0.01;
  if (auto e = args.get("--epsilon")) epsilon = parse_number_open("--epsilon", *e, 0.0, 1e30);
  std::string json_path;
  if (auto j = args.get("--json")) {
    if (j->empty()) throw UsageError("--json: expected a file, got \"\"");
    json_path = *j;
    check_output_file("--json", json_path);
    claim_outputs({json_path}, args.has("--force"));
  }
  const std::string& image_path = args.positionals[0];
  const std::string& reference_path = args.positionals[1];
  const ImageRGB image = read_input_rgb(image_path);
  const ImageRGB reference = read_input_rgb(reference_path);
  if (image.width != reference.width || image.height != reference.height)
    throw UsageError(image_path + " is " + size_text(image.width, image.height) + " but " +
                     reference_path + " is " + size_text(reference.width, reference.height));

  ImageF weights;
  std::string weights_source;
  if (auto m = args.get("--map")) {
    weights = read_input_grey(*m);
    if (weights.width != image.width || weights.height != image.height)
      throw UsageError("--map: " + *m + " is " + size_text(weights.width, weights.height) +
                       ", the images " + size_text(image.width, image.height));
    for (float w : weights.pixels)
      if (!std::isfinite(w) || w < 0.f)
        throw UsageError("--map: " + *m + " holds a negative or non-finite weight");
    weights_source = *m;
  } else {
    saliency::Input in;
    in.width = reference.width;
    in.height = reference.height;
    in.rgb = reference.pixels;
    in.still = true;
    saliency::Engine engine;
    saliency::Maps maps;
    engine.compute(in, saliency::Options{}, &maps);
    weights = std::move(maps.composite);
    weights_source = "the reference's image-space saliency";
  }
  double weight_sum = 0;
  for (float w : weights.pixels) weight_sum += double(w);

  const size_t bad_image = count_non_finite(image), bad_reference = count_non_finite(reference);
  if (bad_image || bad_reference)
    std::fprintf(stderr,
                 "warning: non-finite pixels (%zu in %s, %zu in %s): every metric but the mean "
                 "luminance ratio is NaN\n",
                 bad_image, image_path.c_str(), bad_reference, reference_path.c_str());
  const ImageErrors e = image_errors(image, reference, weights, epsilon);
  const double e_rmse = e.rmse, e_relmse = e.relmse, e_psnr = e.psnr, e_ssim = e.ssim,
               e_weighted = e.weighted;
  const bool ssim_fits = image.width >= 11 && image.height >= 11;
  double ratio = std::nan("");
  try {
    ratio = mean_luminance_ratio(image, reference);
  } catch (const std::invalid_argument&) {
    // A black (or wholly non-finite) reference has no ratio; NaN says so.
  }

  std::printf("image      %s\nreference  %s (%dx%d)\n", image_path.c_str(),
              reference_path.c_str(), reference.width, reference.height);
  std::printf("rmse       %.6g   (linear RGB)\n", e_rmse);
  std::printf("relmse     %.6g   (linear RGB, epsilon %g)\n", e_relmse, epsilon);
  std::printf("psnr       %.4f dB   (display-encoded RGB, peak 1)\n", e_psnr);
  if (ssim_fits)
    std::printf("ssim       %.6f   (display luma, 11x11 Gaussian window, sigma 1.5)\n", e_ssim);
  else
    std::printf("ssim       nan   (the images are under 11 pixels on a side)\n");
  std::printf("weighted   %.6g   (RMSE of display luma weighted by %s%s)\n", e_weighted,
              weights_source.c_str(), weight_sum > 0 ? "" : ", which is zero everywhere");
  std::printf("luminance  %.6g   (mean luminance ratio, image / reference)\n", ratio);

  if (!json_path.empty()) {
    JsonObject j;
    j.add_string("image", image_path).add_string("reference", reference_path);
    j.add_int("width", reference.width).add_int("height", reference.height);
    j.add_number("rmse", e_rmse).add_number("relmse", e_relmse).add_number("relmse_epsilon", epsilon);
    j.add_number("psnr_db", e_psnr).add_number("ssim", e_ssim);
    j.add_number("weighted_rmse", e_weighted).add_string("weights", weights_source);
    j.add_number("mean_luminance_ratio", ratio);
    write_text_file_atomic(json_path, j.str());
  }
  return kExitOk;
}

}  // namespace sel::app
