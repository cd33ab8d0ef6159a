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

#include "app/commands.h"
#include "app/memory_limit.h"
#include "app/output_paths.h"
#include "app/frame_lock.h"
#include "app/progress.h"
#include "app/render_settings.h"
#include "app/saliency_options.h"
#include "app/stats_json.h"
#include "core/image_io.h"
#include "core/scene_hash.h"
#include "core/timing.h"
#include "denoise/denoise.h"
#include "eval/image_metrics.h"
#include "saliency/saliency.h"
#include "selective/adaptive.h"
#include "selective/allocation.h"
#include "selective/denoised_frame.h"
#include "selective/memory_estimate.h"
#include "selective/pipeline.h"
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
    {"--resume", "",
     "skip frames whose files are all there and whose stats.json records these settings "
     "(scene content, size, sampling, seed, depth, model, denoising); frames made otherwise "
     "are refused, or rendered again with --force"},
    kForceOption,
    kWidthOption,
    kHeightOption,
    {"--memory-limit", "SIZE",
     "the memory the render may use, e.g. 4G or 512M (K, M, G, T: powers of 1024; default: "
     "what the machine has available, MemAvailable or the cgroup's limit if smaller); a frame "
     "whose estimated need is larger is refused before any work"},
    {"--out", "PATH",
     "the frame's files, <base>.exr and the others beside it (.exr or .png optional); a run "
     "of # is the frame number; a folder or PATH/ means PATH/<scene>.exr (default "
     "out/<scene>.exr, out/<scene>.####.exr when the scene has several frames)"},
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
    "per pixel, the frame's most white) and <base>.stats.json (written last, with the settings\n"
    "--resume compares). A scene with several frames gives every frame its number in the\n"
    "names.\n\noptions:\n";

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

// What the command line asks for, with every check that needs no scene.
struct Request {
  bool selective = true;
  bool adaptive = true;
  bool denoise = true;
  bool aovs = false;
  bool resume = false;
  selective::AllocationOptions alloc;
  AdaptiveOptions adaptive_options;
  saliency::Options model;
  std::string map_arg;
  std::string model_args;  // the saliency model's options as given ("" = its defaults)
  std::string scene_path;
  std::string out_arg;
  FrameChoice frame_choice;
  std::optional<int> spp, width, height, depth;
  std::optional<uint64_t> memory_limit;  // --memory-limit, bytes
  Settings s;  // threads, seed and quiet so far
  CameraOverrides camera;
  ModelOptions gltf_lights;
};

// --mode, --allocation and the options that apply to one of them only.
void parse_mode(const ParsedArgs& args, Request* r) {
  r->selective = !args.has("--spp");
  if (auto mode = args.get("--mode")) {
    if (*mode != "uniform" && *mode != "selective")
      throw UsageError("--mode: expected uniform or selective, got \"" + *mode + "\"");
    r->selective = *mode == "selective";
  }
  if (r->selective && args.has("--spp"))
    throw UsageError("--spp: applies to --mode uniform (selective takes --min-spp, --max-spp, "
                     "--mean-spp)");
  const char* selective_only[] = {"--min-spp",  "--max-spp",   "--mean-spp", "--smooth",
                                  "--max-jump", "--map",       "--stretch",  "--curve",
                                  "--adaptive", "--allocation"};
  // Uniform because of --mode uniform, or because --spp alone asks for it: say which.
  const std::string why_uniform =
      args.has("--mode") ? "applies to selective sampling, not to --mode uniform"
                         : "applies to selective sampling, but --spp asks for uniform sampling "
                           "(the same count in every pixel; a selective budget is --mean-spp)";
  if (!r->selective)
    for (const char* name : selective_only)
      if (args.has(name)) throw UsageError(std::string(name) + ": " + why_uniform);
  if (!r->selective)
    for (const OptionSpec& o : saliency_model_option_specs())
      if (args.has(o.name)) throw UsageError(std::string(o.name) + ": " + why_uniform);
  r->adaptive = r->selective;
  if (auto a = args.get("--allocation")) {
    if (*a != "adaptive" && *a != "paper")
      throw UsageError("--allocation: expected adaptive or paper, got \"" + *a + "\"");
    if (*a == "paper" && args.has("--adaptive"))
      throw UsageError("--adaptive: contradicts --allocation paper");
    r->adaptive = *a == "adaptive";
  }
  if (r->adaptive)
    for (const char* name : {"--smooth", "--max-jump", "--stretch", "--curve"})
      if (args.has(name))
        throw UsageError(std::string(name) +
                         ": applies to --allocation paper (the adaptive "
                         "allocation's first pass uses the square-root "
                         "curve, its top-ups the noise)");
}

// The sample counts: --min-spp, --max-spp, --mean-spp and the paper mapping's shape.
void parse_allocation(const ParsedArgs& args, Request* r) {
  selective::AllocationOptions& alloc = r->alloc;
  alloc.min_spp = int_option(args, "--min-spp", 1, 255).value_or(1);
  alloc.max_spp = int_option(args, "--max-spp", r->adaptive ? 2 : 1, 255).value_or(16);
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
  if (r->adaptive) {
    if (alloc.mean_spp <= 0.f) {
      alloc.mean_spp = float(std::clamp(4, alloc.min_spp, alloc.max_spp));
    }
    r->adaptive_options.mean_spp = alloc.mean_spp;
    r->adaptive_options.max_spp = alloc.max_spp;
    r->adaptive_options.pilot_min_spp = alloc.min_spp;
    try {
      validate(r->adaptive_options);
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
}

Request parse_request(const ParsedArgs& args) {
  Request r;
  parse_mode(args, &r);
  r.denoise = !args.has("--no-denoise");
  r.aovs = args.has("--aovs");
  parse_allocation(args, &r);
  r.model = r.selective ? parse_saliency_model_options(args) : saliency::Options{};
  for (const OptionSpec& o : saliency_model_option_specs())
    if (const auto v = args.get(o.name)) {
      if (!r.model_args.empty()) r.model_args += ' ';
      r.model_args.append(o.name).append(" ").append(*v);
    }
  // The counts need the composite alone; render writes no channel map, so none is upsampled.
  r.model.channel_maps = false;
  r.map_arg = args.get("--map").value_or("");
  if (args.has("--map") && r.map_arg.empty()) throw UsageError("--map: expected a file, got \"\"");
  r.resume = args.has("--resume");
  r.scene_path = scene_argument(args);
  r.frame_choice = parse_frame_choice(args);
  r.spp = int_option(args, "--spp", 1, kMaxSpp);
  r.width = int_option(args, "--width", 1, kMaxSide);
  r.height = int_option(args, "--height", 1, kMaxSide);
  r.depth = int_option(args, "--max-depth", 0, kMaxDepth);
  if (auto v = args.get("--memory-limit")) r.memory_limit = parse_memory_size("--memory-limit", *v);
  r.s.threads = int_option(args, "--threads", 0, kMaxThreads).value_or(0);
  if (auto v = args.get("--seed")) r.s.seed = uint32_t(parse_integer("--seed", *v, 0, UINT32_MAX));
  r.s.quiet = args.has("--quiet");
  r.camera = parse_camera_overrides(args);
  r.gltf_lights = parse_model_options(args);
  r.out_arg = args.get("--out").value_or("");
  if (args.has("--out") && r.out_arg.empty()) throw UsageError("--out: expected a path, got \"\"");
  return r;
}

// A --map file: grey, the image's size.
ImageF read_map(const std::string& path, int width, int height) {
  ImageF m;
  try {
    m = read_grey(path);
  } catch (const IoError& e) {
    throw UsageError("--map: " + std::string(e.what()));
  }
  if (m.width != width || m.height != height)
    throw UsageError("--map: " + path + " is " + std::to_string(m.width) + "x" +
                     std::to_string(m.height) + ", the image " + std::to_string(width) + "x" +
                     std::to_string(height));
  return m;
}

// The scene and what depends on it: the image size, the frames, the outputs (claimed before
// any work) and a --map without a frame field (read now, so a missing file or a wrong size
// stops the command before any work).
struct Prepared {
  Scene scene;
  uint64_t content_hash = 0;  // core/scene_hash.h
  double load_s = 0;
  Settings s;
  OutputPattern pattern;
  OutputPattern map_pattern;  // a run of # = frame number
  bool map_per_frame = false;
  std::optional<ImageF> fixed_map;
  std::vector<bool> skip;  // per frame from frames.first: --resume found it complete
};

std::string yes_no(bool b) { return b ? "yes" : "no"; }

std::string number_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

// What stats.json records as the frame's settings, and --resume compares (app/render_settings.h).
RenderSettings frame_settings(const Request& r, const Prepared& p, int frame) {
  ContentHash scene;
  scene.value(p.content_hash);
  hash_frame_view(p.scene.frame_view(frame), &scene);
  const Settings& s = p.s;
  RenderSettings st;
  st.add("scene", hex64(scene.digest()))
      .add("width", std::to_string(s.width))
      .add("height", std::to_string(s.height))
      .add("mode", r.selective ? "selective" : "uniform");
  if (r.selective) {
    const selective::AllocationOptions& a = r.alloc;
    st.add("allocation", r.adaptive ? "adaptive" : "paper")
        .add("min_spp", std::to_string(a.min_spp))
        .add("max_spp", std::to_string(a.max_spp))
        .add("mean_spp", number_text(a.mean_spp));
    if (!r.adaptive)
      st.add("smooth", number_text(a.smooth))
          .add("max_jump", std::to_string(a.max_jump))
          .add("stretch", yes_no(a.stretch))
          .add("curve", a.curve == selective::AllocationOptions::Curve::kSqrt ? "sqrt" : "linear");
    st.add("map", r.map_arg.empty() ? "saliency" : r.map_arg)
        .add("model", r.model_args.empty() ? "default" : r.model_args);
  } else {
    st.add("spp", std::to_string(s.spp));
  }
  st.add("max_depth", std::to_string(s.max_depth))
      .add("seed", std::to_string(s.seed))
      .add("denoise", yes_no(r.denoise))
      .add("aovs", yes_no(r.aovs));
  return st;
}

// What a frame's files on disk are, for --resume.
enum class FrameState { kMissing, kComplete, kOtherSettings, kBroken };

// kComplete: its files are all there, its stats record these settings, and every file is the
// one the frame wrote (a file cut short by a full disk, or replaced by another run's, is
// kBroken: rendered again). *why says what differs for kOtherSettings and kBroken.
FrameState frame_state(const Request& r, const Prepared& p, int f, std::string* why) {
  if (!frame_complete(p.pattern, f)) return FrameState::kMissing;
  const FramePaths paths = p.pattern.paths(f);
  std::string files;
  const std::optional<RenderSettings> was = recorded_settings(paths.stats_json, why, &files);
  if (was) *why = was->differences(frame_settings(r, p, f));
  if (!why->empty()) return FrameState::kOtherSettings;
  *why = check_files(files, p.pattern.directory());
  return why->empty() ? FrameState::kComplete : FrameState::kBroken;
}

// --resume: which frames are complete and were rendered with these settings (skipped), and a
// refusal naming the differences for those made otherwise, unless --force renders them again.
// A broken frame (a file cut short or not its own) is rendered again, with a warning.
void check_resume(const Request& r, bool force, Prepared* p) {
  const FrameRange& frames = p->s.frames;
  p->skip.assign(size_t(frames.count()), false);
  if (!r.resume) return;
  std::vector<std::string> mismatched;
  for (int f = frames.first; f <= frames.last; ++f) {
    std::string why;
    const FrameState state = frame_state(r, *p, f, &why);
    const std::string stats = p->pattern.paths(f).stats_json;
    if (state == FrameState::kComplete)
      p->skip[size_t(f - frames.first)] = true;
    else if (state == FrameState::kBroken)
      std::fprintf(stderr, "warning: frame %d is not complete (%s): rendering it again\n", f,
                   why.c_str());
    else if (state == FrameState::kOtherSettings && !force)
      mismatched.push_back(stats + ": " + why);
  }
  if (mismatched.empty()) return;
  std::string msg = "--resume: " + std::to_string(mismatched.size()) + " complete frame" +
                    (mismatched.size() == 1 ? " was" : "s were") +
                    " rendered with other settings; --force renders ";
  msg += mismatched.size() == 1 ? "it" : "them";
  msg += " again, or choose another --out:";
  const size_t shown = std::min<size_t>(mismatched.size(), 3);
  for (size_t i = 0; i < shown; ++i) msg += (i ? " | " : " ") + mismatched[i];
  if (mismatched.size() > shown) msg += " | and " + std::to_string(mismatched.size() - shown) + " more";
  throw UsageError(msg);
}

// The frame's estimated memory against --memory-limit, or else, when `machine`, against what this
// machine has free (not when the farm plans a job that another machine runs), before any output.
void check_render_memory(const Request& r, const Settings& s, const Scene& scene, bool machine) {
  std::optional<MemoryLimit> limit;
  if (r.memory_limit)
    limit = MemoryLimit{*r.memory_limit, "--memory-limit"};
  else if (machine)
    limit = machine_memory_limit();
  if (!limit) return;
  selective::MemoryRequest m;
  m.width = s.width;
  m.height = s.height;
  m.selective = r.selective;
  m.adaptive = r.adaptive;
  m.denoise = r.denoise;
  m.aovs = r.aovs;
  m.uniform_passes = !r.selective && s.spp > 255;
  m.scene = selective::scene_size(scene);
  check_memory(s.width, s.height, r.selective ? "selective" : "uniform",
               selective::estimate_memory(m), *limit);
}

Prepared prepare(const ParsedArgs& args, const Request& r, bool machine_memory) {
  Prepared p;
  p.s = r.s;
  const auto t_load = Clock::now();
  // --fps (selective mode) is also the rate a glTF file's animation is sampled at.
  p.scene = load_scene_reporting(r.scene_path, r.camera, r.width.value_or(0), r.height.value_or(0),
                                 r.model.fps, r.gltf_lights);
  p.load_s = seconds_since(t_load);
  p.content_hash = scene_content_hash(p.scene);
  const Scene& scene = p.scene;
  Settings& s = p.s;
  s.width = r.width.value_or(scene.settings.width);
  s.height = r.height.value_or(scene.settings.height);
  s.max_depth = r.depth.value_or(scene.settings.max_depth);
  s.spp = r.selective ? r.alloc.max_spp : r.spp.value_or(scene.settings.spp);
  check_image_size(s.width, s.height);
  check_render_memory(r, s, scene, machine_memory);
  s.frames = select_frames(r.frame_choice, args, scene, &s.frame_range);

  std::error_code ec;
  const bool out_is_dir = !r.out_arg.empty() && fs::is_directory(r.out_arg, ec);
  p.pattern = make_output_pattern(r.out_arg, scene.name, s.frame_range, out_is_dir);
  check_output_folder(p.pattern.directory());
  std::vector<std::string> outputs;
  for (int f = s.frames.first; f <= s.frames.last; ++f) {
    const FramePaths fp = p.pattern.paths(f);
    outputs.insert(outputs.end(), {fp.exr, fp.png, fp.spp_png, fp.stats_json});
    if (r.denoise) outputs.push_back(fp.noisy_exr);
  }
  claim_outputs(outputs, args.has("--force") || r.resume, ", --resume skips complete frames");
  check_resume(r, args.has("--force"), &p);

  p.map_pattern = split_frame_field(r.map_arg);
  p.map_per_frame = p.map_pattern.digits > 0;
  if (r.selective && !r.map_arg.empty() && !p.map_per_frame)
    p.fixed_map = read_map(r.map_arg, s.width, s.height);
  return p;
}

// One frame's samples: the image, its per-pixel counts, the map they followed (selective; the
// denoiser's guide) and the tracer's statistics.
struct Sampled {
  ImageRGB image;
  ImageU8 counts;
  ImageF guide_map;
  TraceStats stats;
};

// Sums over the frames, for the summary line.
struct Totals {
  TraceStats trace;
  double set_frame_s = 0, write_s = 0, before_trace_s = 0, denoise_s = 0;
  int rendered = 0, skipped = 0;
  int busy = 0;  // of the skipped: left to another run that was rendering them
};

// The frame loop's state and its stages, frame by frame.
class FrameRenderer {
 public:
  FrameRenderer(const Request& r, const Prepared& p, std::chrono::steady_clock::time_point t_start)
      : r_(r), p_(p), s_(p.s), scene_(p.scene), t_start_(t_start), locks_(p.pattern) {
    const auto t_build = Clock::now();
    tracer_ = std::make_unique<Tracer>(scene_);
    // Wall time of the whole construction, which includes what tracer.build_s() counts.
    build_s_ = seconds_since(t_build);
    options_.max_depth = s_.max_depth;
    options_.seed = s_.seed;
    options_.threads = s_.threads;
    threads_used_ = s_.threads > 0 ? s_.threads : tbb::info::default_concurrency();
    pixels_ = uint64_t(s_.width) * uint64_t(s_.height);
    const uint64_t samples_per_frame =
        pixels_ * uint64_t(r_.selective && r_.alloc.mean_spp > 0 ? r_.alloc.mean_spp : s_.spp);
    // A bar on a terminal; in a log a line per frame, when there are several.
    const Progress::Style style = s_.quiet                 ? Progress::Style::kNone
                                  : ::isatty(STDERR_FILENO) ? Progress::Style::kBar
                                  : s_.frames.count() > 1   ? Progress::Style::kLines
                                                            : Progress::Style::kNone;
    progress_ = std::make_unique<Progress>(style, s_.frames.count(), samples_per_frame);
    on_progress_ = [this](uint64_t done, uint64_t) { progress_->update(done); };
    // Selective: the snapshot, the saliency engine, and each object's time on screen before the
    // first frame (a shard starting at frame N draws 0..N-1 for visibility only, so it gives
    // the frames a full run gives).
    if (r_.selective) {
      try {
        pipeline_ = std::make_unique<SelectivePipeline>(scene_, s_.width, s_.height, r_.model,
                                                        r_.alloc);
        pipeline_->start(s_.frames.first);
      } catch (const GlError& e) {
        throw IoError(std::string("the snapshot needs OpenGL: ") + e.what());
      }
    }
  }

  void run(Totals* totals) {
    for (int f = s_.frames.first; f <= s_.frames.last; ++f) frame(f, totals);
    progress_->clear();
  }

  double build_s() const { return build_s_; }

 private:
  // A frame this run does not render: its visibility still counts for habituation.
  void pass_over(int f, const char* why, Totals* totals) {
    ++totals->skipped;
    if (pipeline_) pipeline_->skip(f);
    progress_->frame_finished(f, why, false);
  }

  // The frame's lock (app/frame_lock.h), or false when it is not to be rendered here: with
  // --resume another run holding it renders it, or finished it meanwhile; without, this run
  // waits its turn and then writes the frame whole.
  bool take_frame(int f, Totals* totals) {
    if (!r_.resume) {
      locks_.lock(f);
      return true;
    }
    pid_t holder = 0;
    if (!locks_.try_lock(f, &holder)) {
      ++totals->busy;
      pass_over(f, ("being rendered by another run (pid " + std::to_string(holder) + "), left to it")
                       .c_str(),
                totals);
      return false;
    }
    std::string why;
    if (frame_state(r_, p_, f, &why) == FrameState::kComplete) {  // another run just made it
      locks_.unlock(f);
      pass_over(f, "complete, skipped", totals);
      return false;
    }
    return true;
  }

  void frame(int f, Totals* totals) {
    const FramePaths paths = p_.pattern.paths(f);
    if (p_.skip[size_t(f - s_.frames.first)]) return pass_over(f, "complete, skipped", totals);
    if (!take_frame(f, totals)) return;
    // The completeness marker goes first and comes back last: a frame interrupted anywhere in
    // between (a kill, a full disk) has no stats, so --resume renders it again.
    // From the stats' removal until they are written again the frame's files (old ones being
    // replaced, or new ones) are as good as temporaries: a termination signal (scancel, Ctrl-C)
    // removes them with the writers' temporaries, so that no frame is left with some files and
    // no stats. They are marked first: marking loads the image module, which installs the
    // handlers. (SIGKILL cannot be caught: --resume renders such a frame again.)
    std::vector<std::unique_ptr<InFlightTemporary>> unfinished;
    for (const std::string* file : {&paths.exr, &paths.png, &paths.spp_png, &paths.noisy_exr})
      if (file != &paths.noisy_exr || r_.denoise)
        unfinished.push_back(std::make_unique<InFlightTemporary>(*file));
    std::error_code ec;
    fs::remove(paths.stats_json, ec);
    if (r_.resume)  // a run killed while writing this frame left its temporaries beside it
      for (const std::string& file :
           {paths.exr, paths.png, paths.spp_png, paths.stats_json, paths.noisy_exr})
        remove_stale_temporaries(file);
    const auto t_set = Clock::now();
    tracer_->set_frame(scene_.frame_view(f));
    const double set_frame_s = seconds_since(t_set);

    FrameStats record;
    PixelFeatures features;
    PixelFeatures* const fp = r_.denoise || r_.aovs ? &features : nullptr;
    Sampled sampled = r_.selective ? sample_selective(f, fp, &record, totals) : sample_uniform(fp);
    warn_if_black(f, sampled.image);
    ImageRGB denoised;
    if (r_.denoise) denoised = denoise(sampled, features, paths, &record, totals);
    const ImageRGB& final_image = r_.denoise ? denoised : sampled.image;
    const double write_s = write_images(paths, final_image, sampled, features, &record);
    describe(f, paths, set_frame_s, write_s, sampled.stats, &record);
    record.settings = frame_settings(r_, p_, f).str();
    std::vector<std::string> written = {paths.exr, paths.png, paths.spp_png};
    if (r_.denoise) written.push_back(paths.noisy_exr);
    record.files = files_record(written);
    write_text_file_atomic(paths.stats_json, frame_stats_json(record));
    unfinished.clear();  // the frame is complete
    locks_.unlock(f);
    warn_if_nonfinite(f, sampled.stats);
    totals->trace += sampled.stats;
    totals->set_frame_s += set_frame_s;
    totals->write_s += write_s;
    ++totals->rendered;
    progress_->frame_finished(f, "-> " + paths.exr, true);
  }

  // The selective frame: the snapshot and its map (or the given one), the counts, and the
  // trace, in the adaptive rounds or in one pass.
  Sampled sample_selective(int f, PixelFeatures* fp, FrameStats* record, Totals* totals) {
    Sampled out;
    SelectiveFrame sf;
    ImageF frame_map;
    const ImageF* map = nullptr;
    if (p_.fixed_map) {
      map = &*p_.fixed_map;
      record->map_source = r_.map_arg;
    } else if (p_.map_per_frame) {
      record->map_source = p_.map_pattern.base(f);
      frame_map = read_map(record->map_source, s_.width, s_.height);
      map = &frame_map;
    } else {
      record->map_source = "saliency";
    }
    pipeline_->frame(f, &sf, map, !r_.adaptive);
    selective::AllocationStats& alloc_stats = sf.allocation;
    out.counts = std::move(sf.counts);
    record->snapshot_s = sf.snapshot_s;
    record->saliency_s = sf.saliency_s;
    record->allocation_s = sf.allocation_s;
    record->channels = sf.channels;
    record->lights_used = sf.snapshot.lights_used;
    record->shadow_maps = sf.snapshot.shadow_maps;
    record->environment_maps = sf.snapshot.environment_maps;
    record->motion_pass = sf.snapshot.moving;
    const selective::AllocationOptions& alloc = r_.alloc;
    if (r_.adaptive) {
      progress_->set_samples_per_frame(uint64_t(std::llround(alloc.mean_spp * double(pixels_))));
      // The top-ups follow the map of the first pass's own colour, unless the map is given.
      RemapFn remap;
      if (!map) remap = [&](const ImageRGB& c) { return pipeline_->rendered_map(c.pixels); };
      // A denoised frame's top-ups weigh the noise by what the denoiser will leave of it.
      const NoiseShapeFn shape = r_.denoise ? denoiser_noise_shape(s_.threads) : NoiseShapeFn{};
      AdaptiveResult ar = render_adaptive(*tracer_, map ? *map : pipeline_->maps().composite,
                                          pipeline_->fixed(), r_.adaptive_options, options_,
                                          on_progress_, remap, fp, shape);
      out.guide_map = std::move(ar.weights);
      out.counts = std::move(ar.counts);
      out.image = std::move(ar.image);
      out.stats = ar.trace;
      alloc_stats = ar.allocation;
      record->adaptive = true;
      record->pilot_mean_spp = ar.pilot_mean;
      record->pilot_s = ar.pilot_s;
      record->estimate_s = ar.estimate_s;
      record->noise_dispersion = ar.pool.dispersion;
      record->noise_local_trust = ar.pool.trust;
      record->top_up_map = map ? "given" : "first pass";
    }
    if (alloc.mean_spp > 0.f && alloc_stats.mean < 0.995 * alloc.mean_spp) {
      progress_->clear();
      std::fprintf(stderr,
                   "warning: frame %d: --mean-spp %g is out of reach (%llu pixels are held at "
                   "--min-spp: background or emitters seen directly); the mean is %.3f\n",
                   f, double(alloc.mean_spp), (unsigned long long)alloc_stats.fixed,
                   alloc_stats.mean);
    }
    record->fixed_pixels = alloc_stats.fixed;
    record->mean_spp = alloc_stats.mean;
    // Against uniform rendering at the most samples a pixel may get (--max-spp).
    record->samples_saved =
        1.0 - double(alloc_stats.total) / (double(alloc.max_spp) * double(pixels_));
    record->min_spp = alloc.min_spp;
    record->max_spp = alloc.max_spp;
    record->mode = "selective";
    totals->before_trace_s +=
        record->snapshot_s + record->saliency_s + record->allocation_s + record->estimate_s;
    if (!r_.adaptive) {
      progress_->set_samples_per_frame(alloc_stats.total);
      out.image = tracer_->render(out.counts, options_, &out.stats, on_progress_, fp);
      out.guide_map = map ? *map : pipeline_->maps().composite;
    }
    return out;
  }

  Sampled sample_uniform(PixelFeatures* fp) {
    Sampled out;
    out.image =
        tracer_->render_uniform(s_.width, s_.height, s_.spp, options_, &out.stats, on_progress_, fp);
    // The denoiser's counts are 8 bits: above 255 spp it takes the noise of 255, which is
    // already small.
    out.counts = ImageU8(s_.width, s_.height, uint8_t(std::min(s_.spp, 255)));
    return out;
  }

  // A black frame is almost never what was meant: say so (once a run), and why it may be.
  void warn_if_black(int f, const ImageRGB& image) {
    const double mean = mean_luminance(image);
    if (mean >= 1e-4 || black_warned_) return;
    black_warned_ = true;
    progress_->clear();
    const double power = scene_.emitted_power(f);
    std::string why =
        scene_.lights.empty() && power <= 0.0 ? "the scene has no lights and nothing emits"
        : scene_.lights.empty()
            ? "its only light is what its emitters send out (" + std::to_string(power) + " W)"
            : "its lights do not reach what the camera sees";
    std::fprintf(stderr, "warning: frame %d renders nearly black (mean luminance %.3g): %s%s\n", f,
                 mean, why.c_str(),
                 scene_.lights.empty() ? "; a bare OBJ or glTF model takes --studio on" : "");
  }

  ImageRGB denoise(const Sampled& sampled, const PixelFeatures& features, const FramePaths& paths,
                   FrameStats* record, Totals* totals) {
    DenoisedFrame dn =
        denoise_frame(sampled.image, features, sampled.counts, &sampled.guide_map, s_.threads);
    const denoise::Options& dopt = dn.options;
    const denoise::Stats& dstats = dn.stats;
    record->denoised = true;
    record->denoiser = denoise::method_name();
    record->denoise_s = dstats.seconds;
    record->denoise_passes = dopt.passes;
    record->denoise_sigma_luminance = dopt.sigma_luminance;
    record->denoise_sigma_normal = dopt.sigma_normal;
    record->denoise_sigma_depth = dopt.sigma_depth;
    record->denoise_saliency_strength = dn.saliency_aware ? dopt.saliency_strength : 0.0;
    record->denoise_outliers = dstats.outliers;
    record->noisy_exr = fs::path(paths.noisy_exr).filename().string();
    totals->denoise_s += dstats.seconds;
    return std::move(dn.image);
  }

  // The frame's images (the stats file comes after them); returns the seconds they took.
  double write_images(const FramePaths& paths, const ImageRGB& final_image, const Sampled& sampled,
                      const PixelFeatures& features, FrameStats* record) {
    const auto t_write = Clock::now();
    if (r_.denoise) write_exr(paths.noisy_exr, sampled.image);
    if (r_.aovs) {
      write_exr_with_aovs(paths.exr, final_image, sampled.image, features, sampled.counts);
      record->aovs = true;
    } else {
      write_exr(paths.exr, final_image);
    }
    write_png(paths.png, final_image);
    // The sample map: white is the most samples a pixel of this frame got (spp_png_white in
    // stats.json), so a frame's map uses the whole grey range whatever the cap.
    if (r_.selective) {
      ImageF spp_map(s_.width, s_.height);
      int most = 1;
      for (size_t i = 0; i < pixels_; ++i) {
        spp_map.pixels[i] = float(sampled.counts.pixels[i]);
        most = std::max(most, int(sampled.counts.pixels[i]));
      }
      write_png(paths.spp_png, spp_map, 1.f / float(most));
      record->spp_png_white = most;
    } else {
      // The sample map of a uniform render is the same for every frame, and white.
      if (uniform_spp_map_.empty()) uniform_spp_map_ = ImageF(s_.width, s_.height, float(s_.spp));
      write_png(paths.spp_png, uniform_spp_map_, 1.f / float(s_.spp));
      record->spp_png_white = s_.spp;
    }
    return seconds_since(t_write);
  }

  // What stats.json records of the frame besides its samples and denoising.
  void describe(int f, const FramePaths& paths, double set_frame_s, double write_s,
                const TraceStats& stats, FrameStats* record) const {
    record->scene = scene_.name;
    record->scene_path = scene_.source_path.empty() ? r_.scene_path : scene_.source_path;
    record->frame = f;
    record->width = s_.width;
    record->height = s_.height;
    record->spp = s_.spp;
    record->max_depth = s_.max_depth;
    record->seed = s_.seed;
    record->threads = threads_used_;
    record->load_s = p_.load_s;
    record->build_s = build_s_;
    record->set_frame_s = set_frame_s;
    record->write_s = write_s;
    record->total_s = seconds_since(t_start_);
    record->trace = stats;
    record->exr = fs::path(paths.exr).filename().string();
    record->png = fs::path(paths.png).filename().string();
    record->spp_png = fs::path(paths.spp_png).filename().string();
  }

  void warn_if_nonfinite(int f, const TraceStats& stats) {
    if (stats.nonfinite_samples == 0) return;
    progress_->clear();
    std::fprintf(stderr,
                 "warning: frame %d: %llu samples in %llu pixels were NaN or infinite and were "
                 "dropped (first at pixel %d,%d; those pixels average their other samples)\n",
                 f, static_cast<unsigned long long>(stats.nonfinite_samples),
                 static_cast<unsigned long long>(stats.nonfinite_pixels), stats.first_nonfinite_x,
                 stats.first_nonfinite_y);
  }

  const Request& r_;
  const Prepared& p_;
  const Settings& s_;
  const Scene& scene_;
  const std::chrono::steady_clock::time_point t_start_;
  FrameLocks locks_;
  std::unique_ptr<Tracer> tracer_;
  double build_s_ = 0;
  TraceOptions options_;
  int threads_used_ = 0;
  uint64_t pixels_ = 0;
  std::unique_ptr<Progress> progress_;
  ProgressFn on_progress_;
  std::unique_ptr<SelectivePipeline> pipeline_;
  ImageF uniform_spp_map_;
  bool black_warned_ = false;  // once per run
};

// The line render prints when it is done.
void print_summary(const Request& r, const Prepared& p, const Totals& t, double build_s,
                   double total_s) {
  const Settings& s = p.s;
  const int n = t.rendered;
  const uint64_t pixels = uint64_t(s.width) * uint64_t(s.height);
  const std::string where =
      s.frames.count() == 1 ? p.pattern.paths(s.frames.first).exr : p.pattern.describe();
  const int complete = t.skipped - t.busy;
  std::string skipped_text =
      complete ? ", " + std::to_string(complete) + " complete frame" +
                     (complete == 1 ? "" : "s") + " skipped"
               : "";
  if (t.busy)
    skipped_text += ", " + std::to_string(t.busy) + " left to another run rendering " +
                    (t.busy == 1 ? "it" : "them");
  if (n == 0) {  // --resume found every frame complete
    std::fprintf(stderr, "selective render: %s, no frame rendered%s in %.2f s -> %s\n",
                 p.scene.name.c_str(), skipped_text.c_str(), total_s, where.c_str());
    return;
  }
  if (r.selective) {
    const double mean = double(t.trace.samples) / (double(pixels) * n);
    std::fprintf(stderr,
                 "selective render: %s, %d frame%s of %dx%d, selective%s %d-%d spp (mean %.2f, "
                 "%.0f%% fewer samples than %d spp)%s in %.2f s (load %.2f s, build %.2f s, "
                 "snapshot + map + allocation %.2f s, trace %.2f s, denoise %.2f s, write "
                 "%.2f s)%s -> %s\n",
                 p.scene.name.c_str(), n, n == 1 ? "" : "s", s.width, s.height,
                 r.adaptive ? " and noise-adaptive" : "", r.alloc.min_spp, r.alloc.max_spp, mean,
                 100.0 * (1.0 - mean / r.alloc.max_spp), r.alloc.max_spp,
                 r.denoise ? ", denoised" : "", total_s, p.load_s, build_s, t.before_trace_s,
                 t.trace.trace_s + t.set_frame_s, t.denoise_s, t.write_s, skipped_text.c_str(),
                 where.c_str());
  } else {
    std::fprintf(stderr,
                 "selective render: %s, %d frame%s of %dx%d, uniform %d spp%s in %.2f s (load %.2f s, "
                 "build %.2f s, trace %.2f s, denoise %.2f s, write %.2f s), %.1f Mrays/s%s -> "
                 "%s\n",
                 p.scene.name.c_str(), n, n == 1 ? "" : "s", s.width, s.height, s.spp,
                 r.denoise ? ", denoised" : "", total_s, p.load_s, build_s,
                 t.trace.trace_s + t.set_frame_s, t.denoise_s, t.write_s,
                 t.trace.rays_per_s() / 1e6, skipped_text.c_str(), where.c_str());
  }
}

// The render command; with `plan` set it stops after every check (options, scene, frames,
// outputs) and describes the frames instead of rendering them.
int render_command(std::span<const std::string> argv, RenderPlan* plan) {
  const auto t_start = Clock::now();
  const ParsedArgs args = parse_args(argv, render_options());
  if (args.help) {
    std::printf("%s%s", kHelp.c_str(), format_options(render_options()).c_str());
    return kExitOk;
  }
  const Request r = parse_request(args);  // everything that can be checked without the scene
  const Prepared p = prepare(args, r, /*machine_memory=*/plan == nullptr);
  if (plan) {
    plan->scene_name = p.scene.name;
    plan->frames = p.s.frames;
    plan->frame_range = p.s.frame_range;
    plan->pattern = p.pattern;
    plan->selective = r.selective;
    plan->width = p.s.width;
    plan->height = p.s.height;
    plan->spp = p.s.spp;
    plan->complete = p.skip;
    return kExitOk;
  }
  FrameRenderer renderer(r, p, t_start);
  Totals totals;
  renderer.run(&totals);
  if (!p.s.quiet) print_summary(r, p, totals, renderer.build_s(), seconds_since(t_start));
  return kExitOk;
}

}  // namespace

std::span<const OptionSpec> render_option_specs() { return render_options(); }

int cmd_render(std::span<const std::string> args) { return render_command(args, nullptr); }

void check_render(std::span<const std::string> args, RenderPlan* plan) {
  render_command(args, plan);
}

}  // namespace sel::app
