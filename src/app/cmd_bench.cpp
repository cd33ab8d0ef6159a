// selective bench SCENE... --out DIR [options]
//
// Run time against error for every sampling strategy, per scene, against a converged reference
// (cached in DIR/references, keyed by the scene's content and the settings). Strategies, each
// timed per stage:
//   uniform N          N = 1, 2, 4, 8, 16 samples per pixel
//   selective          the paper's mapping (1-16 spp from the preview's saliency map)
//   selective@M        the same map at a budget of M mean spp (M = 2, 4, 8)
//   hybrid@M           render --adaptive at a budget of M (M = 4, 8): 70 % of the samples by the
//                      map's square root, traced as two halves whose difference estimates each
//                      pixel's noise v, the rest in two re-estimated top-ups towards
//                      n ~ sqrt(S v), S the map of the samples so far (selective/adaptive.h)
//   adaptive@M         the same with a flat map and no snapshot: variance-adaptive sampling
//                      without saliency (n ~ sqrt(v) minimises the plain MSE)
//   X +dn              each of the above denoised (selective/denoised_frame.h), timed with the
//                      denoiser; its family is the strategy's with "+dn"
//   uniform 64, 256    raw only: the bars a denoised frame at 4 mean spp is held to
// hybrid@M traces as `render` does by default (1 to 16 spp, the noise weighed by what the
// denoiser leaves of it), so "hybrid@4 +dn" is the default render at 4 mean spp.
// Each render is judged against the reference by every compare metric, the weighted RMSE by the
// reference's own saliency (SelectivePipeline::judging_map: the pipeline's model on the
// reference's colour and the frame's depth, motion and ids), and by the RMSE over the quarter of
// the pixels that map rates most salient (salient_rmse).
// Writes DIR/bench.csv, DIR/bench.md and DIR/<scene>.<metric>.svg (error against time, one
// line per strategy). bench.md's summary also gives, per scene, the fewest samples with which
// any allocation could match uniform 16's weighted error (equal_error_fraction), and the equal
// work comparison: each budget's weighted RMSE over uniform's at the same mean spp, and the
// paper's mapping's time against uniform 16's beside both one's error on the salient quarter.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "app/commands.h"
#include "app/progress.h"
#include "app/saliency_options.h"
#include "app/stats_json.h"
#include "core/image_io.h"
#include "core/scene_hash.h"
#include "core/timing.h"
#include "eval/bench_report.h"
#include "eval/image_metrics.h"
#include "selective/adaptive.h"
#include "selective/denoised_frame.h"
#include "selective/frame_saliency.h"
#include "selective/pipeline.h"
#include "tracer/tracer.h"

namespace sel::app {

using namespace sel::eval;  // the bench's rows and report writers

using namespace sel::selective;  // the method (src/selective)

namespace {

namespace fs = std::filesystem;

constexpr OptionSpec kOptions[] = {
    {"--out", "DIR",
     "folder for bench.csv, bench.md, the SVG plots and the reference cache "
     "(required)"},
    {"--width", "W", "image width, 16 to 16384 (at least 16: SSIM's window is 11 pixels; render "
                     "takes 1 and up; default 900), with width x height at most 2^26 (67 Mpixel)"},
    {"--height", "H", "image height, 16 to 16384, with width x height at most 2^26 (default 900)"},
    {"--frame", "N", "the frame to render (default: the middle one)"},
    {"--reference-spp", "N", "samples per pixel of the reference, 16 to 65536 (default 512)"},
    {"--fresh-reference", "",
     "render the reference even if the cache has it (after a change "
     "to the tracer: the key is the scene and the settings only)"},
    {"--curve", "C",
     "the budget renders' allocation curve (selective@M): linear (default, the "
     "paper's mapping scaled to the budget) or sqrt (render --curve)"},
    {"--budget-max-spp", "N",
     "the budget renders' most samples per pixel, 8 to 255 (default "
     "16)"},
    kGltfLightsOption,
    kStudioOption,
    kForceOption,
    {"--quiet", "", "no progress lines"},
};

const std::string kHelp =
    "usage: selective bench SCENE... --out DIR [options]\n\n"
    "Renders each SCENE's frame with every strategy (uniform 1-16 spp, selective with the\n"
    "paper's mapping and at budgets of 2, 4 and 8 mean spp, a variance-adaptive baseline and\n"
    "render --adaptive (saliency and noise) at 4 and 8 as hybrid@M) and measures each one's\n"
    "time and error (RMSE, relMSE, PSNR, SSIM, the RMSE weighted by the reference's saliency\n"
    "and the RMSE over the quarter of the pixels that saliency rates highest) against a\n"
    "converged reference, cached in DIR/references. Writes DIR/bench.csv, DIR/bench.md and\n"
    "DIR/<scene>.<metric>.svg.\n\n"
    "options:\n";

struct Settings {
  std::vector<std::string> scenes;
  std::string out;
  int width = 900, height = 900;
  std::optional<int> frame;
  int reference_spp = 512;
  bool fresh = false, quiet = false;
  selective::AllocationOptions::Curve curve = selective::AllocationOptions::Curve::kLinear;
  int budget_max_spp = 16;
  ModelOptions gltf_lights;
};


// The reference's seed, and its way of sampling: 2 since the tracer's own passes (render_uniform
// above 255 spp) replaced passes of seeds 1000, 1001, ... here; 3 since the key covers every
// material field and the whole scene (it missed the glTF maps and blend), so older entries miss.
constexpr uint32_t kReferenceSeed = 1000;
constexpr uint32_t kReferenceVersion = 3;

// The reference depends on what the scene renders (core/scene_hash.h: geometry, materials and
// their maps, textures, lights, camera, animation, background), the frame, the size, the
// samples and the depth (not on file names or formatting).
uint64_t reference_key(const Scene& scene, int frame, int width, int height, int spp,
                       const TraceOptions& o) {
  ContentHash k;
  k.value(scene_content_hash(scene));
  hash_frame_view(scene.frame_view(frame), &k);
  for (int v : {width, height, spp, o.max_depth, int(o.light_sampling), int(o.russian_roulette)})
    k.value(v);
  k.value(kReferenceVersion);
  return k.digest();
}

// The tracer's uniform render (passes of at most 255 spp above 255, Tracer::render_uniform) with
// seed 1000, independent of every strategy's seed, with a progress line per fifth.
ImageRGB render_reference(Tracer& tracer, int width, int height, int spp, TraceOptions o,
                          const std::string& scene, bool quiet) {
  o.seed = kReferenceSeed;
  const auto t0 = std::chrono::steady_clock::now();
  int fifths_done = 0;
  ProgressFn progress;
  if (!quiet)
    progress = [&](uint64_t done, uint64_t total) {
      const int fifths = total ? int(5 * done / total) : 5;
      if (fifths <= fifths_done || done == 0) return;
      fifths_done = fifths;
      const double t = seconds_since(t0);
      const double left = t / double(done) * double(total - done);
      std::fprintf(stderr, "%s: reference %d %% done, %s elapsed, ETA %s\n", scene.c_str(),
                   20 * fifths, format_duration(t).c_str(), format_duration(left).c_str());
    };
  return tracer.render_uniform(width, height, spp, o, nullptr, progress);
}

// The scene's reference at s.reference_spp, from the command's cache when its key matches (the
// scene's content, frame, size, spp and trace options), else rendered and cached.
ImageRGB bench_reference(const Settings& s, const Scene& scene, const std::string& name,
                         int frame, Tracer& tracer, const TraceOptions& options) {
  const int W = s.width, H = s.height;
  const uint64_t key = reference_key(scene, frame, W, H, s.reference_spp, options);
  const std::string cached =
      s.out + "/references/" + name + "." + std::to_string(frame) + "." + hex64(key) + ".exr";
  if (!s.fresh && fs::is_regular_file(cached)) {
    if (!s.quiet) std::fprintf(stderr, "%s: reference from %s\n", name.c_str(), cached.c_str());
    return read_rgb(cached);
  }
  if (!s.quiet)
    std::fprintf(stderr, "%s: frame %d, reference at %d spp, %dx%d ...\n", name.c_str(), frame,
                 s.reference_spp, W, H);
  ImageRGB reference = render_reference(tracer, W, H, s.reference_spp, options, name, s.quiet);
  ensure_parent_dir(cached);
  // The cache is the command's own: --fresh-reference replaces its entry without --force.
  std::error_code ec;
  if (s.fresh) fs::remove(cached, ec);
  write_exr(cached, reference);
  return reference;
}

ReportSetup report_setup(const Settings& s) {
  ReportSetup r;
  r.width = s.width;
  r.height = s.height;
  r.reference_spp = s.reference_spp;
  r.budget_max_spp = s.budget_max_spp;
  r.sqrt_curve = s.curve == selective::AllocationOptions::Curve::kSqrt;
  return r;
}

std::vector<Row> bench_scene(const Settings& s, const Scene& scene, const std::string& path) {
  const std::string name = scene.name.empty() ? fs::path(path).stem().string() : scene.name;
  const int frame = s.frame.value_or(scene.frame_count / 2);
  const int W = s.width, H = s.height;
  Tracer tracer(scene);
  tracer.set_frame(scene.frame_view(frame));
  TraceOptions options;
  options.max_depth = scene.settings.max_depth;

  const ImageRGB reference = bench_reference(s, scene, name, frame, tracer, options);

  // The selective pipeline: the frame before, untimed (llvmpipe compiles its shaders on the
  // first draw, which an animation pays once), then the frame itself.
  saliency::Options model;
  model.fps = scene.fps;
  model.channel_maps = false;  // only the composite is used (and judging_map's)
  SelectivePipeline pipeline(scene, W, H, model, selective::AllocationOptions{});
  const int warm = frame > 0 ? frame - 1 : 0;
  pipeline.start(warm);
  SelectiveFrame sf;
  pipeline.frame(warm, &sf);
  pipeline.frame(frame, &sf);
  const ImageF selective_map = pipeline.maps().composite;

  // The reference's own saliency: the judge, not the map that guided the selective renders.
  const ImageF weights = pipeline.judging_map(reference.pixels);
  double weights_sum = 0.0;
  for (float w : weights.pixels) weights_sum += double(w);

  std::vector<Row> rows;
  const auto add_one = [&](Row r, const ImageRGB& image) {
    r.scene = name;
    r.e = image_errors(image, reference, weights);
    if (weights_sum > 0.0) r.salient = salient_rmse(image, reference, weights);
    if (!s.quiet)
      std::fprintf(
          stderr, "%s: %-13s %5.2f spp  %7.2f s  weighted RMSE %.5f  salient quarter %.5f\n",
          name.c_str(), r.strategy.c_str(), r.mean_spp, r.total_s(), r.e.weighted, r.salient);
    rows.push_back(r);
  };
  // The raw row, then (with features) its denoised twin.
  const auto add = [&](Row r, const ImageRGB& image, const PixelFeatures* features,
                       const ImageU8& counts, const ImageF* map) {
    add_one(r, image);
    if (!features) return;
    const DenoisedFrame d = denoise_frame(image, *features, counts, map, 0);
    r.strategy += " +dn";
    r.family += "+dn";
    r.denoise_s = d.stats.seconds;
    r.equal = EqualErrorFraction{std::nan(""), std::nan("")};
    add_one(r, d.image);
  };

  for (int n : {1, 2, 4, 8, 16, 64, 256}) {
    TraceStats ts;
    PixelFeatures features;
    const bool denoised = n <= 16;
    const ImageRGB image =
        tracer.render_uniform(W, H, n, options, &ts, {}, denoised ? &features : nullptr);
    Row r;
    r.strategy = "uniform " + std::to_string(n);
    r.family = "uniform";
    r.mean_spp = n;
    r.trace_s = ts.trace_s;
    if (n == 16) r.equal = equal_error_fraction(image, reference, weights);
    add(r, image, denoised ? &features : nullptr, ImageU8(W, H, uint8_t(std::min(n, 255))),
        nullptr);
  }

  const auto selective = [&](const std::string& label, const ImageU8& counts, double mean_spp,
                             double budget, double allocation_s) {
    TraceStats ts;
    PixelFeatures features;
    const ImageRGB image = tracer.render(counts, options, &ts, {}, &features);
    Row r;
    r.strategy = label;
    r.family = "selective";
    r.budget = budget;
    r.mean_spp = mean_spp;
    r.snapshot_s = sf.snapshot_s;
    r.map_s = sf.saliency_s;
    r.allocation_s = allocation_s;
    r.trace_s = ts.trace_s;
    add(r, image, &features, counts, &selective_map);
  };
  selective("selective", sf.counts, sf.allocation.mean, 0, sf.allocation_s);
  for (double m : {2.0, 4.0, 8.0}) {
    selective::AllocationOptions a;
    a.mean_spp = float(m);
    a.curve = s.curve;
    a.max_spp = s.budget_max_spp;
    const auto t0 = std::chrono::steady_clock::now();
    selective::AllocationStats st;
    const ImageU8 counts = pipeline.reallocate(selective_map, a, &st);
    selective("selective@" + std::to_string(int(m)), counts, st.mean, m, seconds_since(t0));
  }

  // The noise-aware renders (render --adaptive): adaptive@M with a flat map (no saliency, no
  // snapshot), hybrid@M with the attention map and the pipeline's held pixels.
  const ImageF flat(W, H, 1.f);
  const auto adaptive = [&](const std::string& family, double m) {
    const bool with_saliency = family == "hybrid";
    AdaptiveOptions ao;  // render's defaults: 1 to 16 spp
    ao.mean_spp = m;
    ao.max_spp = 16;
    TraceOptions eo = options;
    eo.seed = with_saliency ? 300 : 200;
    PixelFeatures features;
    // As render does: the top-ups weigh the noise by what the denoiser will leave of it.
    const NoiseShapeFn shape = denoiser_noise_shape(0);
    const AdaptiveResult ar =
        with_saliency ? render_adaptive(
                            tracer, selective_map, pipeline.fixed(), ao, eo, {},
                            [&](const ImageRGB& c) { return pipeline.rendered_map(c.pixels); },
                            &features, shape)
                      : render_adaptive(tracer, flat, {}, ao, eo, {}, {}, &features, shape);
    Row r;
    r.strategy = family + "@" + std::to_string(int(m));
    r.family = family;
    r.budget = m;
    r.mean_spp = ar.allocation.mean;
    r.pilot_s = ar.pilot_s;
    r.allocation_s = ar.estimate_s;
    r.trace_s = ar.trace_s;
    if (with_saliency) {
      r.snapshot_s = sf.snapshot_s;
      r.map_s = sf.saliency_s;
    }
    add(r, ar.image, &features, ar.counts, with_saliency ? &ar.weights : nullptr);
  };
  for (double m : {4.0, 8.0}) {
    adaptive("adaptive", m);
    adaptive("hybrid", m);
  }
  return rows;
}


}  // namespace

int cmd_bench(std::span<const std::string> argv) {
  const ParsedArgs args = parse_args(argv, kOptions);
  if (args.help) {
    std::printf("%s%s", kHelp.c_str(), format_options(kOptions).c_str());
    return kExitOk;
  }
  Settings s;
  s.scenes = args.positionals;
  if (s.scenes.empty()) throw UsageError("missing SCENE (one or more .json scenes or .obj files)");
  s.out = folder_option(args, "bench", "");
  s.width = int_option(args, "--width", 16, 16384).value_or(s.width);
  s.height = int_option(args, "--height", 16, 16384).value_or(s.height);
  check_image_size(s.width, s.height);
  s.frame = int_option(args, "--frame", 0, 1 << 30);
  s.reference_spp = int_option(args, "--reference-spp", 16, 65536).value_or(s.reference_spp);
  s.fresh = args.has("--fresh-reference");
  s.quiet = args.has("--quiet");
  s.curve = parse_curve_option(args);
  s.budget_max_spp = int_option(args, "--budget-max-spp", 8, 255).value_or(s.budget_max_spp);
  s.gltf_lights = parse_model_options(args);
  for (const std::string& scene : s.scenes)
    if (!fs::is_regular_file(scene)) throw UsageError(scene + ": file not found or not a regular file");
  // Every scene loaded and its frame checked before any work: a bad scene named last must not
  // cost the others' run and leave a report without it.
  std::vector<Scene> scenes;
  for (const std::string& path : s.scenes) {
    scenes.push_back(load_scene_reporting(path, {}, s.width, s.height, 0.f, s.gltf_lights));
    const int count = scenes.back().frame_count;
    if (s.frame && *s.frame >= count)
      throw UsageError("--frame: expected a frame from 0 to " + std::to_string(count - 1) +
                       " of " + path + ", got " + std::to_string(*s.frame));
  }
  check_output_folder(s.out);
  {
    std::vector<std::string> outputs = {s.out + "/bench.csv", s.out + "/bench.md"};
    for (const std::string& scene : s.scenes)
      for (const Metric& m : kMetrics)
        outputs.push_back(s.out + "/" + fs::path(scene).stem().string() + "." + m.name + ".svg");
    claim_outputs(outputs, args.has("--force"), " (the cached references are kept either way)");
  }

  std::vector<Row> rows;
  std::vector<std::string> names;
  for (size_t i = 0; i < s.scenes.size(); ++i) {
    std::vector<Row> r = bench_scene(s, scenes[i], s.scenes[i]);
    if (!r.empty()) names.push_back(r.front().scene);
    rows.insert(rows.end(), r.begin(), r.end());
    // Written after every scene: a long run stopped part way keeps what it measured.
    write_text_file_atomic(s.out + "/bench.csv", csv(rows));
    write_text_file_atomic(s.out + "/bench.md", markdown(rows, names, report_setup(s)));
    for (const Metric& m : kMetrics)
      write_text_file_atomic(s.out + "/" + names.back() + "." + m.name + ".svg",
                             svg(rows, names.back(), m));
  }
  if (!s.quiet) std::fprintf(stderr, "selective bench: %s/bench.md\n", s.out.c_str());
  std::printf("%s", markdown(rows, names, report_setup(s)).c_str());
  return kExitOk;
}

}  // namespace sel::app
