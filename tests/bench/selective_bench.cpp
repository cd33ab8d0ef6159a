// Selective against uniform 16 spp, per bundled scene, in one run: wall time of the selective
// frame (snapshot + saliency map + allocation + trace) against the uniform trace, as a ratio,
// with the mean samples per pixel and each stage's time; with --reference-spp N also the error
// of both, weighted by the saliency map of the reference (issue #5's measure), and the fewest
// samples with which any allocation could match uniform's weighted error, as a fraction of
// uniform's (equal_error_fraction: from the weights alone, and from the weights and each
// pixel's error in the uniform render). A Markdown table
// on stdout, progress on stderr.
//
//   ./build/bench/selective_bench [--width W] [--height H] [--reference-spp N] [--stretch]
//                                 [--classic] [--itti] [--modulate] [--max-spp N] [--mean-spp X]
//                                 [SCENE...]
//
// The frame is the middle one. The pipeline starts two frames earlier (drawing the frames
// before that for visibility, as a shard would) and renders those two untimed (a still: its
// frame 0 twice untimed), the steady state of an animation: llvmpipe compiles its shaders on
// the first draw, and its per-frame buffers grow into fresh pages over the first two (the
// kitchen's second snapshot took 250 ms, its third 85 ms).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iterator>
#include <string>
#include <vector>

#include "app/cli.h"
#include "app/commands.h"
#include "bundled_scenes.h"
#include "core/scene_load.h"
#include "eval/image_metrics.h"
#include "selective/frame_saliency.h"
#include "selective/pipeline.h"
#include "tracer/tracer.h"

namespace sel {

using namespace sel::selective;  // the method (src/selective)
namespace {

using app::UsageError;

using bench::kBundledScenes;

constexpr app::OptionSpec kOptions[] = {
    {"--width", "W", "image width, 16 to 4096 (default 900)"},
    {"--height", "H", "image height, 16 to 4096 (default 900)"},
    {"--reference-spp", "N",
     "also trace a reference at N spp (in passes of at most 255) and report both renders' "
     "error weighted by the reference's saliency (default: no reference)"},
    {"--stretch", "", "selective with the map divided by its maximum (render --stretch)"},
    {"--classic", "", "both maps (selective's and the reference's weights) from the paper's "
                      "model (saliency --model classic) instead of the attention model"},
    {"--itti", "", "implies --classic: both maps with Itti's N(.) "
                   "normalisation (saliency --normalization itti)"},
    {"--modulate", "", "implies --classic: both maps as image-space mean times model-space mean (saliency "
                       "--combination modulate)"},
    {"--max-spp", "N", "selective's most samples per pixel, 1 to 255 (render --max-spp; default 16)"},
    {"--mean-spp", "X", "selective's budget, mean samples per pixel (render --mean-spp; default: "
                        "the paper's mapping)"},
    {"--image-space", "", "selective from the image-space channels alone (render --channels "
                          "rg,by,luminance,edges); the reference's weights stay the defaults"},
};

struct Settings {
  int width = 900, height = 900, reference_spp = 0;
  bool stretch = false;
  bool image_space = false;
  int max_spp = 16;
  double mean_spp = 0;
  bool classic = false, itti = false, modulate = false;
  std::vector<std::string> scenes;
};

int run(const Settings& s) {
  std::printf(
      "selective (%s, 1-%d spp%s%s%s%s) vs uniform 16 spp, %dx%d, middle frame, 2 threads\n\n| scene | uniform 16 spp | selective | ratio | mean spp | snapshot "
      "| map | allocation | trace |%s\n|---|---|---|---|---|---|---|---|---|%s\n",
      s.mean_spp > 0 ? "budget" : "paper mapping", s.max_spp, s.stretch ? ", stretched" : "",
      s.image_space ? ", image-space channels" : s.classic ? ", classic saliency" : ", attention saliency",
      s.itti ? ", Itti N(.)" : "", s.modulate ? ", modulated" : "", s.width, s.height,
      s.reference_spp ? " weighted RMSE uniform | weighted RMSE selective | equal-error "
                        "samples, flat | equal-error samples, oracle |"
                      : "",
      s.reference_spp ? "---|---|---|---|" : "");
  std::fflush(stdout);
  for (const std::string& name : s.scenes) {
    if (bench::bundled_scene_path(name).empty()) throw UsageError("no scene \"" + name + "\"");
    const Scene scene = bench::load_bundled_scene(name);
    const int frame = scene.frame_count / 2;
    std::fprintf(stderr, "%s: frame %d ...\n", name.c_str(), frame);
    Tracer tracer(scene);
    tracer.set_frame(scene.frame_view(frame));
    TraceOptions options;
    options.max_depth = scene.settings.max_depth;

    TraceStats uniform_stats;
    const ImageRGB uniform = tracer.render_uniform(s.width, s.height, 16, options, &uniform_stats);

    selective::AllocationOptions allocation;
    allocation.stretch = s.stretch;
    allocation.max_spp = s.max_spp;
    allocation.mean_spp = float(s.mean_spp);
    saliency::Options model = s.classic ? saliency::Options::classic() : saliency::Options{};
    model.channel_maps = false;
    if (s.itti) model.normalization = saliency::Normalization::kItti;
    if (s.modulate) model.combination = saliency::Combination::kModulate;
    if (s.image_space)
      for (saliency::Channel c : {saliency::Channel::kMotion, saliency::Channel::kDepth,
                                  saliency::Channel::kHabituation})
        model.weights[size_t(c)] = 0.f;
    selective::SelectivePipeline pipeline(scene, s.width, s.height, model, allocation);
    const int warm = std::max(frame - 2, 0);
    pipeline.start(warm);
    selective::SelectiveFrame sf;
    // Warm-up, untimed: the two frames before (fewer at an animation's start); a still, which
    // has no habituation to disturb, renders its frame again instead.
    int warmed = 0;
    for (int f = warm; f < frame; ++f, ++warmed) pipeline.frame(f, &sf);
    if (selective::is_still(scene))
      for (; warmed < 2; ++warmed) pipeline.frame(frame, &sf);
    pipeline.frame(frame, &sf);
    TraceStats selective_stats;
    const ImageRGB selective = tracer.render(sf.counts, options, &selective_stats);
    const double selective_s =
        sf.snapshot_s + sf.saliency_s + sf.allocation_s + selective_stats.trace_s;

    std::string errors;
    if (s.reference_spp > 0) {
      std::fprintf(stderr, "%s: reference at %d spp ...\n", name.c_str(), s.reference_spp);
      ImageRGB reference(s.width, s.height);
      const int passes = (s.reference_spp + 254) / 255;
      for (int p = 0; p < passes; ++p) {
        const int n = s.reference_spp / passes + (p < s.reference_spp % passes ? 1 : 0);
        TraceOptions o = options;
        o.seed = 1000 + uint32_t(p);  // independent of both renders' seed 0
        const ImageRGB pass = tracer.render_uniform(s.width, s.height, n, o);
        for (size_t i = 0; i < reference.size(); ++i)
          reference.pixels[i] += float(n) / float(s.reference_spp) * pass.pixels[i];
      }
      // The reference's own saliency, from its colour and the frame's buffers.
      saliency::Engine engine;
      saliency::Maps maps;
      const std::vector<float> no_time(scene.objects.size(), 0.f);
      saliency::Options o = s.classic ? saliency::Options::classic() : saliency::Options{};
      o.fps = scene.fps;
      o.normalization = model.normalization;
      o.combination = model.combination;
      engine.compute(selective::saliency_input(pipeline.buffers(), no_time, pipeline.still(),
                                         reference.pixels),
                     o, &maps);
      // The fewest samples, as a fraction of uniform's, with which any allocation could match
      // uniform's weighted error: from the weights alone, and knowing each pixel's variance.
      const EqualErrorFraction bound = equal_error_fraction(uniform, reference, maps.composite);
      char buf[128];
      std::snprintf(buf, sizeof buf, " %.4f | %.4f | %.2f | %.2f |",
                    weighted_rmse(uniform, reference, maps.composite),
                    weighted_rmse(selective, reference, maps.composite), bound.flat,
                    bound.oracle);
      errors = buf;
    }
    std::printf("| %s | %.2f s | %.2f s | %.2f | %.2f | %.0f ms | %.1f ms | %.1f ms | %.2f s |%s\n",
                name.c_str(), uniform_stats.trace_s, selective_s,
                selective_s / uniform_stats.trace_s, sf.allocation.mean, 1e3 * sf.snapshot_s,
                1e3 * sf.saliency_s, 1e3 * sf.allocation_s, selective_stats.trace_s,
                errors.c_str());
    std::fflush(stdout);
  }
  return app::kExitOk;
}

}  // namespace
}  // namespace sel

int main(int argc, char** argv) {
  using namespace sel;
  try {
    const std::vector<std::string> argv_s(argv + 1, argv + argc);
    const app::ParsedArgs args = app::parse_args(argv_s, kOptions);
    if (args.help) {
      std::printf("usage: selective_bench [options] [SCENE...]\n\noptions:\n%s",
                  app::format_options(kOptions).c_str());
      return app::kExitOk;
    }
    Settings s;
    s.width = app::int_option(args, "--width", 16, 4096).value_or(s.width);
    s.height = app::int_option(args, "--height", 16, 4096).value_or(s.height);
    s.reference_spp = app::int_option(args, "--reference-spp", 1, 65535).value_or(0);
    s.stretch = args.has("--stretch");
    s.image_space = args.has("--image-space");
    s.itti = args.has("--itti");
    s.modulate = args.has("--modulate");
    s.classic = args.has("--classic") || s.itti || s.modulate;
    s.max_spp = app::int_option(args, "--max-spp", 1, 255).value_or(s.max_spp);
    if (auto v = args.get("--mean-spp")) s.mean_spp = app::parse_number_open("--mean-spp", *v, 0.0, 256.0);
    if (s.mean_spp > s.max_spp)
      throw UsageError("--mean-spp " + std::to_string(s.mean_spp) + " is above --max-spp " +
                       std::to_string(s.max_spp));
    s.scenes = args.positionals;
    if (s.scenes.empty()) s.scenes.assign(std::begin(kBundledScenes), std::end(kBundledScenes));
    return run(s);
  } catch (const app::UsageError& e) {
    std::fprintf(stderr, "selective_bench: %s\n", e.what());
    return app::kExitUsage;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "selective_bench: failed: %s\n", e.what());
    return app::kExitFailure;
  }
}
