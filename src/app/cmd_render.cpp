// selective render SCENE [options]
//
// Path-traces frames of SCENE with the same number of samples in every pixel. The option table
// below (kRenderOptions) is the reference for every option's meaning and default; `--help` prints
// it. Everything is validated before the first sample: a bad value, an out-of-range frame or an
// output folder that cannot be written stops the command with one line on stderr and exit code 2.
//
// Per frame it writes <base>.exr (linear float RGB), <base>.png (sRGB, 8 bit), <base>.spp.png
// (samples per pixel as grey, the maximum white) and <base>.stats.json (see app/stats_json.h);
// names follow app/output_paths.h. The stats file is written last, so its presence marks a
// complete frame.
#include <fcntl.h>
#include <tbb/info.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <optional>
#include <system_error>

#include "app/commands.h"
#include "app/output_paths.h"
#include "app/progress.h"
#include "app/stats_json.h"
#include "core/image_io.h"
#include "tracer/tracer.h"

namespace sel::app {

namespace fs = std::filesystem;

namespace {

// Counts are 8 bits per pixel in the tracer (ImageU8), so uniform renders share that limit.
constexpr int kMaxSpp = 255;
constexpr int kMaxSide = 16384;
constexpr int kMaxThreads = 1024;
constexpr int kMaxDepth = 1024;

constexpr OptionSpec kRenderOptions[] = {
    {"--frame", "N",
     "render frame N only (default: frame 0 of a still, all frames of an animation)"},
    {"--frames", "A-B", "render frames A to B inclusive"},
    {"--spp", "N", "samples per pixel, 1 to 255 (default: the scene's render.spp)"},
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
    {"--mode", "M", "uniform (default), or selective (not built yet, issue #5)"},
    {"--eye", "X,Y,Z", "camera position (default: the scene's camera; a bare OBJ is framed)"},
    {"--look-at", "X,Y,Z", "point the camera looks at"},
    {"--up", "X,Y,Z", "camera up direction (default 0,1,0 for a bare OBJ)"},
    {"--fov", "DEG", "vertical field of view in degrees, between 0 and 180"},
    {"--quiet", "", "no progress bar and no summary line"},
};

const std::string kHelp =
    "usage: selective render SCENE [options]\n\n"
    "Path-traces SCENE (a .json scene or a bare .obj) with the same number of samples in every\n"
    "pixel. Per frame it writes <base>.exr (linear), <base>.png (sRGB), <base>.spp.png (samples\n"
    "per pixel, the maximum white) and <base>.stats.json.\n\noptions:\n";

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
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

}  // namespace

int cmd_render(std::span<const std::string> argv) {
  const auto t_start = Clock::now();
  const ParsedArgs args = parse_args(argv, kRenderOptions);
  if (args.help) {
    std::printf("%s%s", kHelp.c_str(), format_options(kRenderOptions).c_str());
    return kExitOk;
  }

  // Everything that can be checked without the scene, before loading it.
  if (auto mode = args.get("--mode")) {
    if (*mode == "selective") {
      std::fprintf(stderr, "selective render --mode selective: not built yet (see issue 5)\n");
      return kExitUsage;
    }
    if (*mode != "uniform")
      throw UsageError("--mode: expected uniform or selective, got \"" + *mode + "\"");
  }
  const std::string& scene_path = scene_argument(args);
  if (args.has("--frame") && args.has("--frames"))
    throw UsageError("--frame and --frames cannot be used together");
  const std::optional<int> frame_opt = int_option(args, "--frame", 0, 1 << 30);
  std::optional<FrameRange> frames_opt;
  if (auto v = args.get("--frames")) frames_opt = parse_frame_range("--frames", *v);
  const std::optional<int> spp_opt = int_option(args, "--spp", 1, kMaxSpp);
  const std::optional<int> width_opt = int_option(args, "--width", 1, kMaxSide);
  const std::optional<int> height_opt = int_option(args, "--height", 1, kMaxSide);
  const std::optional<int> depth_opt = int_option(args, "--max-depth", 0, kMaxDepth);
  Settings s;
  s.threads = int_option(args, "--threads", 0, kMaxThreads).value_or(0);
  if (auto v = args.get("--seed")) s.seed = uint32_t(parse_integer("--seed", *v, 0, UINT32_MAX));
  s.quiet = args.has("--quiet");
  const CameraOverrides camera = parse_camera_overrides(args);
  const std::string out_arg = args.get("--out").value_or("");
  if (args.has("--out") && out_arg.empty()) throw UsageError("--out: expected a path, got \"\"");

  const auto t_load = Clock::now();
  const Scene scene =
      load_scene_reporting(scene_path, camera, width_opt.value_or(0), height_opt.value_or(0));
  const double load_s = seconds_since(t_load);

  // What depends on the scene.
  s.width = width_opt.value_or(scene.settings.width);
  s.height = height_opt.value_or(scene.settings.height);
  s.max_depth = depth_opt.value_or(scene.settings.max_depth);
  s.spp = spp_opt.value_or(scene.settings.spp);  // the loader bounds render.spp to 1..255
  check_image_size(s.width, s.height);
  const int last_frame = scene.frame_count - 1;
  const std::string frames_available = "from 0 to " + std::to_string(last_frame) +
                                       " (the scene has " + std::to_string(scene.frame_count) +
                                       (scene.frame_count == 1 ? " frame)" : " frames)");
  if (frame_opt) {
    if (*frame_opt > last_frame)
      throw UsageError("--frame: expected a frame " + frames_available + ", got \"" +
                       *args.get("--frame") + "\"");
    s.frames = {*frame_opt, *frame_opt};
  } else if (frames_opt) {
    if (frames_opt->last > last_frame)
      throw UsageError("--frames: expected frames " + frames_available + ", got \"" +
                       *args.get("--frames") + "\"");
    s.frames = *frames_opt;
    s.frame_range = true;
  } else {
    s.frames = {0, scene.animated() ? last_frame : 0};
    s.frame_range = s.frames.count() > 1;
  }

  std::error_code ec;
  const bool out_is_dir = !out_arg.empty() && fs::is_directory(out_arg, ec);
  const OutputPattern pattern = make_output_pattern(out_arg, scene.name, s.frame_range, out_is_dir);
  check_output_folder(pattern.directory());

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

  const uint64_t samples_per_frame = uint64_t(s.width) * uint64_t(s.height) * uint64_t(s.spp);
  Progress progress(!s.quiet && ::isatty(STDERR_FILENO), s.frames.count(), samples_per_frame);
  const ProgressFn on_progress = [&progress](uint64_t done, uint64_t) { progress.update(done); };

  // The sample map is the same for every frame of a uniform render.
  const ImageF spp_map(s.width, s.height, float(s.spp));
  TraceStats total;
  double set_frame_total_s = 0, write_total_s = 0;
  FramePaths last_paths;
  for (int f = s.frames.first; f <= s.frames.last; ++f) {
    const auto t_set = Clock::now();
    tracer.set_frame(scene.frame_view(f));
    const double set_frame_s = seconds_since(t_set);

    TraceStats stats;
    const ImageRGB image =
        tracer.render_uniform(s.width, s.height, s.spp, options, &stats, on_progress);

    const auto t_write = Clock::now();
    const FramePaths paths = pattern.paths(f);
    write_exr(paths.exr, image);
    write_png(paths.png, image);
    write_png(paths.spp_png, spp_map, 1.f / float(s.spp));
    const double write_s = seconds_since(t_write);

    FrameStats record;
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
                   "warning: frame %d: %llu samples were NaN or infinite and were dropped\n", f,
                   static_cast<unsigned long long>(stats.nonfinite_samples));
    }
    total.trace_s += stats.trace_s;
    total.samples += stats.samples;
    total.camera_rays += stats.camera_rays;
    total.extension_rays += stats.extension_rays;
    total.shadow_rays += stats.shadow_rays;
    set_frame_total_s += set_frame_s;
    write_total_s += write_s;
    last_paths = paths;
    progress.frame_finished();
  }
  progress.clear();

  if (!s.quiet) {
    const int n = s.frames.count();
    const std::string where = n == 1 ? last_paths.exr : pattern.describe();
    std::fprintf(stderr,
                 "selective render: %s, %d frame%s of %dx%d at %d spp in %.2f s (load %.2f s, "
                 "build %.2f s, trace %.2f s, write %.2f s), %.1f Mrays/s -> %s\n",
                 scene.name.c_str(), n, n == 1 ? "" : "s", s.width, s.height, s.spp,
                 seconds_since(t_start), load_s, build_s, total.trace_s + set_frame_total_s,
                 write_total_s, total.rays_per_s() / 1e6, where.c_str());
  }
  return kExitOk;
}

}  // namespace sel::app
