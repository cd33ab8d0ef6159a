// selective render SCENE [options]
//
// Path-traces frames of SCENE. Selective (the default): per frame the snapshot, its saliency
// map (with habituation carried across frames), then the trace: by default (--allocation
// adaptive) a first pass spread by the map, whose noise and re-computed map decide where the
// rest go (selective/adaptive.h); with --allocation paper the paper's mapping of the map alone.
// Uniform (--mode uniform, or --spp N): the same number of samples in every pixel. Every frame
// is then denoised (src/denoise) unless --no-denoise is given. The option table
// below (kRenderOptions) is the reference for every option's meaning and default; `--help` prints
// it. Everything is validated before the first sample: a bad value, an out-of-range frame or an
// output folder that cannot be written stops the command with one line on stderr and exit code 2.
//
// Per frame it writes <base>.exr (linear float RGB, denoised; with --aovs also the feature
// buffers), <base>.png (sRGB, 8 bit), <base>.spp.png (samples per pixel as grey, the maximum
// white), <base>.noisy.exr (the raw render, when denoised) and <base>.stats.json (see
// app/stats_json.h);
// names follow app/output_paths.h. The stats file is written last, so its presence marks a
// complete frame.
#include <fcntl.h>
#include <tbb/info.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <optional>
#include <system_error>

#include "selective/adaptive.h"
#include "app/commands.h"
#include "selective/denoised_frame.h"
#include "app/output_paths.h"
#include "app/progress.h"
#include "app/saliency_options.h"
#include "selective/pipeline.h"
#include "app/stats_json.h"
#include "core/image_io.h"
#include "core/image_metrics.h"
#include "core/timing.h"
#include "denoise/denoise.h"
#include "selective/allocation.h"
#include "saliency/saliency.h"
#include "snapshot/gl_context.h"
#include "snapshot/snapshot.h"
#include "tracer/tracer.h"

namespace sel::app {

using namespace sel::selective;  // the method (src/selective)

namespace fs = std::filesystem;

namespace {

// Uniform renders above 255 spp are traced in passes (the tracer's per-pixel counts are 8 bits);
// selective counts stay within 255.
constexpr int kMaxSpp = Tracer::kMaxUniformSpp;
constexpr int kMaxSide = 16384;
constexpr int kMaxThreads = 1024;
constexpr int kMaxDepth = 1024;

constexpr OptionSpec kRenderOptions[] = {
    {"--frame", "N",
     "render frame N only (default: frame 0 of a still, all frames of an animation)"},
    {"--frames", "A-B", "render frames A to B inclusive"},
    {"--mode", "M",
     "selective (default: samples where the saliency map says) or uniform (--spp N everywhere; "
     "giving --spp alone means uniform)"},
    {"--spp", "N",
     "uniform: samples per pixel, 1 to 65536; above 255 traced in passes of at most 255, "
     "averaged (default: the scene's render.spp)"},
    {"--allocation", "A",
     "selective: adaptive (default: by saliency and each pixel's noise, both measured again on "
     "a first pass of 70 % of the samples) or paper (the paper's mapping of the map alone, "
     "n = min + round(S (max - min)), for comparison)"},
    {"--adaptive", "", "selective: --allocation adaptive (the default; kept for scripts)"},
    {"--min-spp", "N",
     "selective: fewest samples per pixel, 1 to 255 (default 1; adaptive: the "
     "first pass's least)"},
    {"--max-spp", "N",
     "selective: most samples per pixel, up to 255 (default 16; adaptive: at "
     "least 2)"},
    {"--mean-spp", "X",
     "selective: the budget, mean samples per pixel from --min-spp to --max-spp (adaptive: "
     "default 4; paper: default none, the mapping as it is)"},
    {"--smooth", "SIGMA",
     "--allocation paper: blur the map by a Gaussian of SIGMA pixels first "
     "(default 0)"},
    {"--max-jump", "N",
     "--allocation paper: neighbouring pixels differ by at most N samples "
     "(raising the lower; default 0, no cap)"},
    {"--stretch", "",
     "--allocation paper: divide the map by its maximum first, so the most "
     "salient pixel gets --max-spp (maps peaking under 0.05 are left alone)"},
    {"--curve", "C",
     "--allocation paper: samples from the map (linear, default) or from its "
     "square root (sqrt)"},
    {"--no-denoise", "",
     "write the raw Monte Carlo image (default: denoise every frame, and "
     "write the raw one beside it as <base>.noisy.exr)"},
    {"--aovs", "",
     "also write the feature buffers into the EXR as channels albedo.R/G/B, "
     "normal.X/Y/Z, depth.Z, emitted.R/G/B, variance.Y and samples.Y (docs/usage.md, "
     "\"Outputs\")"},
    {"--map", "FILE",
     "selective: use this saliency map (grey EXR or PNG, values 0 to 1, the "
     "image's size; a run of # is the frame number) instead of computing one"},
    {"--resume", "", "skip frames whose files are all complete"},
    kForceOption,
    {"--width", "W", "image width in pixels, 1 to 16384 (default: the scene's render.width)"},
    {"--height", "H", "image height in pixels, 1 to 16384 (default: the scene's render.height)"},
    {"--out", "PATH",
     "output EXR; a run of # is the frame number; a folder or PATH/ means "
     "PATH/<scene>.exr (default out/<scene>.exr, out/<scene>.####.exr for "
     "several frames)"},
    {"--seed", "S", "random seed, 0 to 4294967295 (default 0); with the frame it fixes the image"},
    {"--threads", "N", "worker threads, 0 = all cores (default 0), at most 1024"},
    {"--max-depth", "D",
     "scattering events per path, 0 to 1024 (default: the scene's "
     "render.max_depth)"},
    {"--quiet", "", "no progress bar and no summary line"},
};

// Own options, the saliency model's, then the camera's.
const std::vector<OptionSpec>& render_options() {
  static const std::vector<OptionSpec> options = [] {
    std::vector<OptionSpec> o(std::begin(kRenderOptions), std::end(kRenderOptions));
    const std::span<const OptionSpec> model = saliency_model_option_specs();
    o.insert(o.end() - 1, model.begin(), model.end());
    return with_camera_options(o);
  }();
  return options;
}

const std::string kHelp =
    "usage: selective render SCENE [options]\n\n"
    "Path-traces SCENE (a .json, .gltf or .glb scene, or a bare .obj). By default each frame\n"
    "is rasterized, its saliency map computed, 4 samples per pixel on average (1 to 16) shared\n"
    "out by the map and by each pixel's measured noise, and the result denoised; with\n"
    "--mode uniform every pixel gets --spp samples. Per frame it writes <base>.exr (linear,\n"
    "denoised), <base>.noisy.exr (the raw render), <base>.png (sRGB), <base>.spp.png (samples\n"
    "per pixel, the maximum white) and <base>.stats.json (written last: its presence marks a\n"
    "complete frame).\n\noptions:\n";

// The EXR with the feature buffers as named channels (--aovs): the colour as R, G, B, then
// albedo.R/G/B, normal.X/Y/Z, depth.Z, emitted.R/G/B, variance.Y (the variance of the pixel's
// mean luminance of scattered light, from its samples; 0 with fewer than two) and samples.Y.
void write_exr_with_aovs(const std::string& path, const ImageRGB& colour, const ImageRGB& raw,
                         const PixelFeatures& f, const ImageU8& counts) {
  const size_t n = colour.size();
  const std::vector<std::string> names = {"R",         "G",          "B",         "albedo.R",
                                          "albedo.G",  "albedo.B",   "normal.X",  "normal.Y",
                                          "normal.Z",  "depth.Z",    "emitted.R", "emitted.G",
                                          "emitted.B", "variance.Y", "samples.Y"};
  std::vector<std::vector<float>> planes(names.size(), std::vector<float>(n));
  for (size_t i = 0; i < n; ++i) {
    const vec3 c = colour.pixels[i], a = f.albedo.pixels[i], nn = f.normal.pixels[i],
               e = f.emitted.pixels[i];
    const int k = counts.pixels[i];
    const float l = luminance(raw.pixels[i] - e);
    const float var = k >= 2 ? std::max(0.f, f.luma_m2.pixels[i] - l * l) / float(k - 1) : 0.f;
    const float values[] = {c.r, c.g, c.b, a.r, a.g,     a.b, nn.x, nn.y, nn.z, f.depth.pixels[i],
                            e.r, e.g, e.b, var, float(k)};
    for (size_t p = 0; p < names.size(); ++p) planes[p][i] = values[p];
  }
  std::vector<const float*> ptrs;
  for (const auto& p : planes) ptrs.push_back(p.data());
  write_exr_channels(path, colour.width, colour.height, names, ptrs);
}

struct Settings {
  int width = 0;
  int height = 0;
  int spp = 0;
  int max_depth = 0;
  uint32_t seed = 0;
  int threads = 0;
  FrameRange frames;
  bool frame_range = false;  // --frames given, or the default covers several frames
  bool quiet = false;
};

// The render command; with `plan` set it stops after every check (options, scene, frames,
// outputs) and describes the frames instead of rendering them.
int render_command(std::span<const std::string> argv, RenderPlan* plan) {
  const auto t_start = Clock::now();
  const ParsedArgs args = parse_args(argv, render_options());
  if (args.help) {
    std::printf("%s%s", kHelp.c_str(), format_options(render_options()).c_str());
    return kExitOk;
  }

  // Everything that can be checked without the scene, before loading it.
  bool selective = !args.has("--spp");
  if (auto mode = args.get("--mode")) {
    if (*mode != "uniform" && *mode != "selective")
      throw UsageError("--mode: expected uniform or selective, got \"" + *mode + "\"");
    selective = *mode == "selective";
  }
  if (selective && args.has("--spp"))
    throw UsageError("--spp: applies to --mode uniform (selective takes --min-spp, --max-spp, "
                     "--mean-spp)");
  const char* selective_only[] = {"--min-spp",  "--max-spp",   "--mean-spp", "--smooth",
                                  "--max-jump", "--map",       "--stretch",  "--curve",
                                  "--adaptive", "--allocation"};
  if (!selective)
    for (const char* name : selective_only)
      if (args.has(name)) throw UsageError(std::string(name) + ": applies to --mode selective");
  if (!selective)
    for (const OptionSpec& o : saliency_model_option_specs())
      if (args.has(o.name))
        throw UsageError(std::string(o.name) + ": applies to --mode selective");
  bool adaptive = selective;
  if (auto a = args.get("--allocation")) {
    if (*a != "adaptive" && *a != "paper")
      throw UsageError("--allocation: expected adaptive or paper, got \"" + *a + "\"");
    if (*a == "paper" && args.has("--adaptive"))
      throw UsageError("--adaptive: contradicts --allocation paper");
    adaptive = *a == "adaptive";
  }
  if (adaptive)
    for (const char* name : {"--smooth", "--max-jump", "--stretch", "--curve"})
      if (args.has(name))
        throw UsageError(std::string(name) +
                         ": applies to --allocation paper (the adaptive "
                         "allocation's first pass uses the square-root "
                         "curve, its top-ups the noise)");
  const bool denoise_frames = !args.has("--no-denoise");
  const bool aovs = args.has("--aovs");
  selective::AllocationOptions alloc;
  alloc.min_spp = int_option(args, "--min-spp", 1, 255).value_or(1);
  alloc.max_spp = int_option(args, "--max-spp", adaptive ? 2 : 1, 255).value_or(16);
  if (alloc.max_spp < alloc.min_spp)
    throw UsageError("--max-spp: expected at least --min-spp (" + std::to_string(alloc.min_spp) +
                     "), got " + std::to_string(alloc.max_spp));
  if (auto v = args.get("--mean-spp")) {
    const double m = parse_number_open("--mean-spp", *v, 0.0, 1e9);
    if (m < alloc.min_spp || m > alloc.max_spp)
      throw UsageError("--mean-spp: expected a mean from " + std::to_string(alloc.min_spp) +
                       " to " + std::to_string(alloc.max_spp) +
                       " (--min-spp to --max-spp), got " + *v);
    alloc.mean_spp = float(m);
  }
  AdaptiveOptions adaptive_options;
  if (adaptive) {
    if (alloc.mean_spp <= 0.f) {
      alloc.mean_spp = float(std::clamp(4, alloc.min_spp, alloc.max_spp));
    }
    adaptive_options.mean_spp = alloc.mean_spp;
    adaptive_options.max_spp = alloc.max_spp;
    adaptive_options.pilot_min_spp = alloc.min_spp;
    try {
      validate(adaptive_options);
    } catch (const std::invalid_argument& e) {
      throw UsageError(e.what());
    }
  }
  if (auto v = args.get("--smooth")) {
    alloc.smooth = float(parse_number_from("--smooth", *v, 0.0, 1000.0));
  }
  alloc.max_jump = int_option(args, "--max-jump", 0, 255).value_or(0);
  alloc.stretch = args.has("--stretch");
  alloc.curve = parse_curve_option(args);
  saliency::Options model = selective ? parse_saliency_model_options(args) : saliency::Options{};
  // The counts need the composite alone; render writes no channel map, so none is upsampled.
  model.channel_maps = false;
  const std::string map_arg = args.get("--map").value_or("");
  if (args.has("--map") && map_arg.empty()) throw UsageError("--map: expected a file, got \"\"");
  const bool resume = args.has("--resume");
  const std::string& scene_path = scene_argument(args);
  const FrameChoice frame_choice = parse_frame_choice(args);
  const std::optional<int> spp_opt = int_option(args, "--spp", 1, kMaxSpp);
  const std::optional<int> width_opt = int_option(args, "--width", 1, kMaxSide);
  const std::optional<int> height_opt = int_option(args, "--height", 1, kMaxSide);
  const std::optional<int> depth_opt = int_option(args, "--max-depth", 0, kMaxDepth);
  Settings s;
  s.threads = int_option(args, "--threads", 0, kMaxThreads).value_or(0);
  if (auto v = args.get("--seed")) s.seed = uint32_t(parse_integer("--seed", *v, 0, UINT32_MAX));
  s.quiet = args.has("--quiet");
  const CameraOverrides camera = parse_camera_overrides(args);
  const ModelOptions gltf_lights = parse_model_options(args);
  const std::string out_arg = args.get("--out").value_or("");
  if (args.has("--out") && out_arg.empty()) throw UsageError("--out: expected a path, got \"\"");

  const auto t_load = Clock::now();
  // --fps (selective mode) is also the rate a glTF file's animation is sampled at.
  const Scene scene = load_scene_reporting(scene_path, camera, width_opt.value_or(0),
                                           height_opt.value_or(0), model.fps, gltf_lights);
  const double load_s = seconds_since(t_load);

  // What depends on the scene.
  s.width = width_opt.value_or(scene.settings.width);
  s.height = height_opt.value_or(scene.settings.height);
  s.max_depth = depth_opt.value_or(scene.settings.max_depth);
  s.spp = selective ? alloc.max_spp : spp_opt.value_or(scene.settings.spp);
  check_image_size(s.width, s.height);
  s.frames = select_frames(frame_choice, args, scene, &s.frame_range);

  std::error_code ec;
  const bool out_is_dir = !out_arg.empty() && fs::is_directory(out_arg, ec);
  const OutputPattern pattern = make_output_pattern(out_arg, scene.name, s.frame_range, out_is_dir);
  check_output_folder(pattern.directory());
  {
    std::vector<std::string> outputs;
    for (int f = s.frames.first; f <= s.frames.last; ++f) {
      const FramePaths p = pattern.paths(f);
      outputs.insert(outputs.end(), {p.exr, p.png, p.spp_png, p.stats_json});
      if (denoise_frames) outputs.push_back(p.noisy_exr);
    }
    claim_outputs(outputs, args.has("--force") || resume, ", --resume skips complete frames");
  }

  // A --map without a frame field is read now, so a missing file or a wrong size stops the
  // command before any work.
  const OutputPattern map_pattern = split_frame_field(map_arg);  // a run of # = frame number
  const bool map_per_frame = map_pattern.digits > 0;
  std::optional<ImageF> fixed_map;
  auto read_map = [&](const std::string& path) {
    ImageF m;
    try {
      m = read_grey(path);
    } catch (const IoError& e) {
      throw UsageError("--map: " + std::string(e.what()));
    }
    if (m.width != s.width || m.height != s.height)
      throw UsageError("--map: " + path + " is " + std::to_string(m.width) + "x" +
                       std::to_string(m.height) + ", the image " + std::to_string(s.width) + "x" +
                       std::to_string(s.height));
    return m;
  };
  if (selective && !map_arg.empty() && !map_per_frame) fixed_map = read_map(map_arg);
  if (plan) {
    plan->scene_name = scene.name;
    plan->frames = s.frames;
    plan->frame_range = s.frame_range;
    plan->pattern = pattern;
    plan->selective = selective;
    plan->width = s.width;
    plan->height = s.height;
    plan->spp = s.spp;
    return kExitOk;
  }

  // The work.
  const auto t_build = Clock::now();
  Tracer tracer(scene);
  // Wall time of the whole construction, which includes what tracer.build_s() counts.
  const double build_s = seconds_since(t_build);

  TraceOptions options;
  options.max_depth = s.max_depth;
  options.seed = s.seed;
  options.threads = s.threads;
  const int threads_used = s.threads > 0 ? s.threads : tbb::info::default_concurrency();

  const uint64_t pixels = uint64_t(s.width) * uint64_t(s.height);
  const uint64_t samples_per_frame =
      pixels * uint64_t(selective && alloc.mean_spp > 0 ? alloc.mean_spp : s.spp);
  Progress progress(!s.quiet && ::isatty(STDERR_FILENO), s.frames.count(), samples_per_frame);
  const ProgressFn on_progress = [&progress](uint64_t done, uint64_t) { progress.update(done); };

  // Selective: the snapshot, the saliency engine, and each object's time on screen before the
  // first frame (a shard starting at frame N draws 0..N-1 for visibility only, so it gives the
  // frames a full run gives).
  std::unique_ptr<SelectivePipeline> pipeline;
  if (selective) {
    try {
      pipeline = std::make_unique<SelectivePipeline>(scene, s.width, s.height, model, alloc);
      pipeline->start(s.frames.first);
    } catch (const GlError& e) {
      throw IoError(std::string("the snapshot needs OpenGL: ") + e.what());
    }
  }

  // The sample map of a uniform render is the same for every frame.
  const ImageF uniform_spp_map(s.width, s.height, float(s.spp));
  TraceStats total;
  double set_frame_total_s = 0, write_total_s = 0, before_trace_total_s = 0, denoise_total_s = 0;
  int rendered = 0, skipped = 0;
  bool black_warned = false;  // once per run
  for (int f = s.frames.first; f <= s.frames.last; ++f) {
    const FramePaths paths = pattern.paths(f);
    if (resume && frame_complete(pattern, f)) {
      ++skipped;
      if (pipeline) pipeline->skip(f);  // its visibility still counts for habituation
      progress.frame_finished();
      continue;
    }
    if (resume)  // a run killed while writing this frame left its temporaries beside it
      for (const std::string& file :
           {paths.exr, paths.png, paths.spp_png, paths.stats_json, paths.noisy_exr})
        remove_stale_temporaries(file);
    const auto t_set = Clock::now();
    tracer.set_frame(scene.frame_view(f));
    const double set_frame_s = seconds_since(t_set);

    FrameStats record;
    TraceStats stats;
    ImageRGB image;
    ImageU8 counts;
    const bool want_features = denoise_frames || aovs;
    PixelFeatures features;
    PixelFeatures* const fp = want_features ? &features : nullptr;
    ImageF guide_map;  // the map the samples followed last (selective), for the denoiser
    if (selective) {
      SelectiveFrame sf;
      ImageF frame_map;
      const ImageF* map = nullptr;
      if (fixed_map) {
        map = &*fixed_map;
        record.map_source = map_arg;
      } else if (map_per_frame) {
        record.map_source = map_pattern.base(f);
        frame_map = read_map(record.map_source);
        map = &frame_map;
      } else {
        record.map_source = "saliency";
      }
      pipeline->frame(f, &sf, map, !adaptive);
      selective::AllocationStats& alloc_stats = sf.allocation;
      counts = std::move(sf.counts);
      record.snapshot_s = sf.snapshot_s;
      record.saliency_s = sf.saliency_s;
      record.allocation_s = sf.allocation_s;
      record.channels = sf.channels;
      record.lights_used = sf.snapshot.lights_used;
      record.shadow_maps = sf.snapshot.shadow_maps;
      record.environment_maps = sf.snapshot.environment_maps;
      record.motion_pass = sf.snapshot.moving;
      if (adaptive) {
        progress.set_samples_per_frame(uint64_t(std::llround(alloc.mean_spp * double(pixels))));
        // The top-ups follow the map of the first pass's own colour, unless the map is given.
        RemapFn remap;
        if (!map) remap = [&](const ImageRGB& c) { return pipeline->rendered_map(c.pixels); };
        // A denoised frame's top-ups weigh the noise by what the denoiser will leave of it.
        const NoiseShapeFn shape =
            denoise_frames ? denoiser_noise_shape(s.threads) : NoiseShapeFn{};
        AdaptiveResult ar =
            render_adaptive(tracer, map ? *map : pipeline->maps().composite, pipeline->fixed(),
                            adaptive_options, options, on_progress, remap, fp, shape);
        guide_map = std::move(ar.weights);
        counts = std::move(ar.counts);
        image = std::move(ar.image);
        stats = ar.trace;
        alloc_stats = ar.allocation;
        record.adaptive = true;
        record.pilot_mean_spp = ar.pilot_mean;
        record.pilot_s = ar.pilot_s;
        record.estimate_s = ar.estimate_s;
        record.noise_dispersion = ar.pool.dispersion;
        record.noise_local_trust = ar.pool.trust;
        record.top_up_map = map ? "given" : "first pass";
      }
      if (alloc.mean_spp > 0.f && alloc_stats.mean < 0.995 * alloc.mean_spp) {
        progress.clear();
        std::fprintf(stderr,
                     "warning: frame %d: --mean-spp %g is out of reach (%llu pixels are held at "
                     "--min-spp: background or emitters seen directly); the mean is %.3f\n",
                     f, double(alloc.mean_spp), (unsigned long long)alloc_stats.fixed,
                     alloc_stats.mean);
      }
      record.fixed_pixels = alloc_stats.fixed;
      record.mean_spp = alloc_stats.mean;
      record.samples_saved = 1.0 - double(alloc_stats.total) / (16.0 * double(pixels));
      record.min_spp = alloc.min_spp;
      record.max_spp = alloc.max_spp;
      record.mode = "selective";
      before_trace_total_s +=
          record.snapshot_s + record.saliency_s + record.allocation_s + record.estimate_s;
      if (!adaptive) {
        progress.set_samples_per_frame(alloc_stats.total);
        image = tracer.render(counts, options, &stats, on_progress, fp);
        guide_map = map ? *map : pipeline->maps().composite;
      }
    } else {
      image = tracer.render_uniform(s.width, s.height, s.spp, options, &stats, on_progress, fp);
      // The denoiser's counts are 8 bits: above 255 spp it takes the noise of 255, which is
      // already small.
      counts = ImageU8(s.width, s.height, uint8_t(std::min(s.spp, 255)));
    }

    // A black frame is almost never what was meant: say so, and why it may be.
    if (const double mean = mean_luminance(image); mean < 1e-4 && !black_warned) {
      black_warned = true;
      progress.clear();
      const double power = scene.emitted_power(f);
      std::string why =
          scene.lights.empty() && power <= 0.0 ? "the scene has no lights and nothing emits"
          : scene.lights.empty()
              ? "its only light is what its emitters send out (" + std::to_string(power) + " W)"
              : "its lights do not reach what the camera sees";
      std::fprintf(stderr, "warning: frame %d renders nearly black (mean luminance %.3g): %s%s\n",
                   f, mean, why.c_str(),
                   scene.lights.empty() ? "; a bare OBJ or glTF model takes --studio on" : "");
    }

    ImageRGB denoised;
    if (denoise_frames) {
      DenoisedFrame dn = denoise_frame(image, features, counts, &guide_map, s.threads);
      denoised = std::move(dn.image);
      const denoise::Options& dopt = dn.options;
      const denoise::Stats& dstats = dn.stats;
      record.denoised = true;
      record.denoiser = denoise::method_name();
      record.denoise_s = dstats.seconds;
      record.denoise_passes = dopt.passes;
      record.denoise_sigma_luminance = dopt.sigma_luminance;
      record.denoise_sigma_normal = dopt.sigma_normal;
      record.denoise_sigma_depth = dopt.sigma_depth;
      record.denoise_saliency_strength = dn.saliency_aware ? dopt.saliency_strength : 0.0;
      record.denoise_outliers = dstats.outliers;
      record.noisy_exr = fs::path(paths.noisy_exr).filename().string();
      denoise_total_s += dstats.seconds;
    }
    const ImageRGB& final_image = denoise_frames ? denoised : image;

    const auto t_write = Clock::now();
    if (denoise_frames) write_exr(paths.noisy_exr, image);
    if (aovs) {
      write_exr_with_aovs(paths.exr, final_image, image, features, counts);
      record.aovs = true;
    } else {
      write_exr(paths.exr, final_image);
    }
    write_png(paths.png, final_image);
    if (selective) {
      ImageF spp_map(s.width, s.height);
      for (size_t i = 0; i < pixels; ++i) spp_map.pixels[i] = float(counts.pixels[i]);
      write_png(paths.spp_png, spp_map, 1.f / float(alloc.max_spp));
    } else {
      write_png(paths.spp_png, uniform_spp_map, 1.f / float(s.spp));
    }
    const double write_s = seconds_since(t_write);

    record.scene = scene.name;
    record.scene_path = scene.source_path.empty() ? scene_path : scene.source_path;
    record.frame = f;
    record.width = s.width;
    record.height = s.height;
    record.spp = s.spp;
    record.max_depth = s.max_depth;
    record.seed = s.seed;
    record.threads = threads_used;
    record.load_s = load_s;
    record.build_s = build_s;
    record.set_frame_s = set_frame_s;
    record.write_s = write_s;
    record.total_s = seconds_since(t_start);
    record.trace = stats;
    record.exr = fs::path(paths.exr).filename().string();
    record.png = fs::path(paths.png).filename().string();
    record.spp_png = fs::path(paths.spp_png).filename().string();
    write_text_file_atomic(paths.stats_json, frame_stats_json(record));

    if (stats.nonfinite_samples > 0) {
      progress.clear();
      std::fprintf(stderr,
                   "warning: frame %d: %llu samples in %llu pixels were NaN or infinite and were "
                   "dropped (first at pixel %d,%d; those pixels average their other samples)\n",
                   f, static_cast<unsigned long long>(stats.nonfinite_samples),
                   static_cast<unsigned long long>(stats.nonfinite_pixels),
                   stats.first_nonfinite_x, stats.first_nonfinite_y);
    }
    total += stats;
    set_frame_total_s += set_frame_s;
    write_total_s += write_s;
    ++rendered;
    progress.frame_finished();
  }
  progress.clear();

  if (!s.quiet) {
    const int n = rendered;
    const std::string where = s.frames.count() == 1 ? pattern.paths(s.frames.first).exr
                                                    : pattern.describe();
    const std::string skipped_text =
        skipped ? ", " + std::to_string(skipped) + " complete frame" + (skipped == 1 ? "" : "s") +
                      " skipped"
                : "";
    if (selective) {
      const double mean = n ? double(total.samples) / (double(pixels) * n) : 0.0;
      std::fprintf(stderr,
                   "selective render: %s, %d frame%s of %dx%d, selective%s %d-%d spp (mean %.2f, "
                   "%.0f%% fewer samples than %d spp)%s in %.2f s (load %.2f s, build %.2f s, "
                   "snapshot + map + allocation %.2f s, trace %.2f s, denoise %.2f s, write "
                   "%.2f s)%s -> %s\n",
                   scene.name.c_str(), n, n == 1 ? "" : "s", s.width, s.height,
                   adaptive ? " and noise-adaptive" : "", alloc.min_spp, alloc.max_spp, mean,
                   100.0 * (1.0 - mean / alloc.max_spp), alloc.max_spp,
                   denoise_frames ? ", denoised" : "", seconds_since(t_start), load_s, build_s,
                   before_trace_total_s, total.trace_s + set_frame_total_s, denoise_total_s,
                   write_total_s, skipped_text.c_str(), where.c_str());
    } else {
      std::fprintf(stderr,
                   "selective render: %s, %d frame%s of %dx%d at %d spp%s in %.2f s (load %.2f s, "
                   "build %.2f s, trace %.2f s, denoise %.2f s, write %.2f s), %.1f Mrays/s%s -> "
                   "%s\n",
                   scene.name.c_str(), n, n == 1 ? "" : "s", s.width, s.height, s.spp,
                   denoise_frames ? ", denoised" : "", seconds_since(t_start), load_s, build_s,
                   total.trace_s + set_frame_total_s, denoise_total_s, write_total_s,
                   total.rays_per_s() / 1e6, skipped_text.c_str(), where.c_str());
    }
  }
  return kExitOk;
}

}  // namespace

std::span<const OptionSpec> render_option_specs() { return render_options(); }

int cmd_render(std::span<const std::string> args) { return render_command(args, nullptr); }

void check_render(std::span<const std::string> args, RenderPlan* plan) {
  render_command(args, plan);
}

}  // namespace sel::app
