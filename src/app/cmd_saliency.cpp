// selective saliency SCENE [--frame N | --frames A-B] [--out DIR] [--channels LIST] ...
// selective saliency --image FILE [--out DIR] ...
//
// The saliency map of frames of a scene (from the snapshot's preview and buffers, with the
// habituation history of the frames before) or of any picture (image-space channels only):
// every channel computed and the composite, as float EXR and grey PNG, with the statistics.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <filesystem>
#include <unistd.h>
#include <vector>

#include "app/commands.h"
#include "app/frame_saliency.h"
#include "app/output_paths.h"
#include "app/saliency_options.h"
#include "app/selective.h"
#include "app/stats_json.h"
#include "core/image_io.h"
#include "saliency/saliency.h"
#include "snapshot/gl_context.h"
#include "snapshot/snapshot.h"

namespace sel::app {

namespace {

namespace sal = sel::saliency;

constexpr OptionSpec kOwnOptions[] = {
    {"--image", "FILE", "analyse a picture (EXR, HDR: linear; PNG, JPEG: sRGB) instead of a "
                        "scene: image-space channels only"},
    {"--frame", "N", "frame to analyse (default: frame 0 of a still, every frame of an animation)"},
    {"--frames", "A-B", "frames A to B inclusive"},
    {"--out", "DIR", "output folder (default out)"},
    {"--width", "W", "image width in pixels, 1 to 16384 (default: the scene's render.width)"},
    {"--height", "H", "image height in pixels, 1 to 16384 (default: the scene's render.height)"},
    {"--colormap", "", "also write <name>.colour.png in false colour (viridis)"},
    kForceOption,
    {"--quiet", "", "no progress or summary lines"},
};

const std::vector<OptionSpec>& saliency_options() {
  static const std::vector<OptionSpec> options = [] {
    std::vector<OptionSpec> own(std::begin(kOwnOptions), std::end(kOwnOptions));
    const std::span<const OptionSpec> model = saliency_model_option_specs();
    own.insert(own.end() - 2, model.begin(), model.end());  // before --colormap and --quiet
    return with_camera_options(own);
  }();
  return options;
}

const std::string kHelp =
    "usage: selective saliency SCENE [options]\n"
    "       selective saliency --image FILE [options]\n\n"
    "Computes the saliency map of frames of SCENE (from the rasterized snapshot: colour,\n"
    "depth, motion, object ids, and each object's time on screen over the frames before)\n"
    "or of a picture, and writes in the output folder, per frame, for each channel computed\n"
    "and for the composite (\"saliency\"): <base>.<name>.exr (float) and <base>.<name>.png\n"
    "(grey, 0 black to 1 white), and <base>.saliency.json (what was computed or skipped and\n"
    "why, stage times, non-finite inputs). <base> is <scene>.<frame> or the picture's name.\n"
    "A still (one frame, or nothing moves) has no motion or habituation channel.\n\noptions:\n";

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// viridis (matplotlib's, sampled at nine points, sRGB display values), linear between them.
vec3 viridis(float v) {
  static const vec3 k[] = {{0.267f, 0.005f, 0.329f}, {0.283f, 0.141f, 0.458f},
                           {0.254f, 0.265f, 0.530f}, {0.207f, 0.372f, 0.553f},
                           {0.164f, 0.471f, 0.558f}, {0.128f, 0.567f, 0.551f},
                           {0.135f, 0.659f, 0.518f}, {0.478f, 0.821f, 0.318f},
                           {0.993f, 0.906f, 0.144f}};
  v = std::clamp(std::isfinite(v) ? v : 0.f, 0.f, 1.f) * 8.f;
  const int i = std::min(int(v), 7);
  const vec3 c = glm::mix(k[i], k[i + 1], v - float(i));
  return vec3(srgb_decode(c.x), srgb_decode(c.y), srgb_decode(c.z));  // write_png encodes
}

void write_map(const std::string& base, std::string_view name, const ImageF& map, bool colormap) {
  const std::string path = base + "." + std::string(name);
  write_exr(path + ".exr", map);
  write_png(path + ".png", map);
  if (colormap) {
    ImageRGB c(map.width, map.height);
    for (size_t i = 0; i < map.pixels.size(); ++i) c.pixels[i] = viridis(map.pixels[i]);
    write_png(path + ".colour.png", c);
  }
}

// Every file a frame could write (which channels are computed is only known afterwards): any
// that exists stops the command before the work, unless --force.
std::vector<std::string> possible_outputs(const std::string& base) {
  std::vector<std::string> out = {base + ".saliency.json"};
  std::vector<std::string_view> names(sal::kChannelNames.begin(), sal::kChannelNames.end());
  names.push_back("saliency");
  for (std::string_view n : names)
    for (const char* ext : {".exr", ".png", ".colour.png"})
      out.push_back(base + "." + std::string(n) + ext);
  return out;
}

void write_stats(const std::string& path, const std::string& source, int frame, bool still,
                 const sal::Options& o, const sal::Stats& st, int width, int height,
                 double snapshot_s) {
  JsonObject j;
  j.add_string("source", source);
  if (frame >= 0) j.add_int("frame", frame);
  j.add_int("width", width).add_int("height", height);
  j.add_string("still", still ? "yes" : "no");
  j.add_string("opponency", o.opponency == sal::Opponency::kItti ? "itti" : "printed");
  j.add_string("normalization", o.normalization == sal::Normalization::kItti ? "itti" : "max");
  j.add_string("combination", o.combination == sal::Combination::kModulate ? "modulate" : "mean");
  for (int c = 0; c < sal::kChannelCount; ++c) {
    const std::string name(sal::kChannelNames[size_t(c)]);
    j.add_string("channel." + name, std::string(sal::state_name(st.state[size_t(c)])));
    j.add_number("weight." + name, o.weights[size_t(c)]);
    if (sal::is_image_space(sal::Channel(c)))
      j.add_number("raw_max." + name, st.raw_max[size_t(c)]);
    if (st.state[size_t(c)] == sal::ChannelState::kComputed)
      j.add_number("factor." + name, st.factor[size_t(c)]);
  }
  j.add_int("pyramid_levels", st.pyramid_levels).add_int("pairs_used", st.pairs_used);
  j.add_uint("nonfinite_rgb", st.nonfinite_rgb).add_uint("nonfinite_depth", st.nonfinite_depth);
  j.add_uint("nonfinite_motion", st.nonfinite_motion);
  if (snapshot_s >= 0) j.add_number("snapshot_s", snapshot_s);
  j.add_number("tonemap_pyramid_s", st.tonemap_pyramid_s)
      .add_number("centre_surround_s", st.centre_surround_s);
  j.add_number("model_s", st.model_s).add_number("composite_s", st.composite_s);
  j.add_number("saliency_s", st.total_s);
  write_text_file_atomic(path, j.str());
}

void warn_nonfinite(const sal::Stats& st, const std::string& what) {
  if (st.nonfinite_rgb)
    std::fprintf(stderr, "warning: %s: %llu pixels with a NaN or infinite colour (NaN taken as 0, "
                 "infinities clamped)\n", what.c_str(), (unsigned long long)st.nonfinite_rgb);
  if (st.nonfinite_depth)
    std::fprintf(stderr, "warning: %s: %llu NaN depths (taken as background)\n", what.c_str(),
                 (unsigned long long)st.nonfinite_depth);
  if (st.nonfinite_motion)
    std::fprintf(stderr, "warning: %s: %llu NaN or infinite motion values (no motion saliency)\n",
                 what.c_str(), (unsigned long long)st.nonfinite_motion);
}

int run_image(const ParsedArgs& args, const std::string& file, const std::string& out_dir,
              sal::Options o, bool colormap, bool quiet) {
  for (const char* scene_only : {"--frame", "--frames", "--width", "--height", "--eye",
                                 "--look-at", "--up", "--fov"})
    if (args.has(scene_only))
      throw UsageError(std::string(scene_only) + " applies to scenes, not to --image");
  if (!args.positionals.empty())
    throw UsageError("give a SCENE or --image FILE, not both");
  const ImageRGB image = read_rgb(file);
  check_output_folder(out_dir);
  const std::string base = out_dir + "/" + std::filesystem::path(file).stem().string();
  claim_outputs(possible_outputs(base), args.has("--force"));
  if (o.fps <= 0.f) o.fps = 24.f;
  sal::Input in;
  in.width = image.width;
  in.height = image.height;
  in.rgb = image.pixels;
  in.still = true;
  sal::Engine engine;
  sal::Maps maps;
  sal::Stats st;
  engine.compute(in, o, &maps, &st);
  warn_nonfinite(st, file);
  for (int c = 0; c < sal::kChannelCount; ++c)
    if (st.state[size_t(c)] == sal::ChannelState::kComputed)
      write_map(base, sal::kChannelNames[size_t(c)], maps.channel[size_t(c)], colormap);
  write_map(base, "saliency", maps.composite, colormap);
  write_stats(base + ".saliency.json", file, -1, true, o, st, image.width, image.height, -1);
  if (!quiet)
    std::fprintf(stderr, "selective saliency: %s, %dx%d, %s; %.1f ms -> %s.*\n", file.c_str(),
                 image.width, image.height, channel_summary(st).c_str(), 1e3 * st.total_s,
                 base.c_str());
  return kExitOk;
}

}  // namespace

int cmd_saliency(std::span<const std::string> argv) {
  const auto t_start = std::chrono::steady_clock::now();
  const ParsedArgs args = parse_args(argv, saliency_options());
  if (args.help) {
    std::printf("%s%s", kHelp.c_str(), format_options(saliency_options()).c_str());
    return kExitOk;
  }
  const bool colormap = args.has("--colormap");
  sal::Options o = parse_saliency_model_options(args);
  const std::string out_dir = args.get("--out").value_or("out");
  if (out_dir.empty()) throw UsageError("--out: expected a folder, got \"\"");
  const bool quiet = args.has("--quiet");
  if (auto file = args.get("--image")) {
    if (file->empty()) throw UsageError("--image: expected a file, got \"\"");
    return run_image(args, *file, out_dir, o, colormap, quiet);
  }

  if (args.positionals.empty())
    throw UsageError("missing SCENE (a .json scene or an .obj file) or --image FILE");
  const std::string& scene_path = scene_argument(args);
  const FrameChoice frame_choice = parse_frame_choice(args);
  const std::optional<int> width_opt = int_option(args, "--width", 1, 16384);
  const std::optional<int> height_opt = int_option(args, "--height", 1, 16384);
  const CameraOverrides camera = parse_camera_overrides(args);
  const Scene scene =
      load_scene_reporting(scene_path, camera, width_opt.value_or(0), height_opt.value_or(0));
  const FrameRange frames = select_frames(frame_choice, args, scene);
  const int width = width_opt.value_or(scene.settings.width);
  const int height = height_opt.value_or(scene.settings.height);
  check_image_size(width, height);
  if (o.fps <= 0.f) o.fps = scene.fps;
  const bool still = is_still(scene);
  check_output_folder(out_dir);
  {
    std::vector<std::string> outputs;
    for (int f = frames.first; f <= frames.last; ++f) {
      const std::vector<std::string> o =
          possible_outputs(out_dir + "/" + scene.name + "." + zero_padded(f, 4));
      outputs.insert(outputs.end(), o.begin(), o.end());
    }
    claim_outputs(outputs, args.has("--force"));
  }

  const bool interactive = !quiet && ::isatty(STDERR_FILENO);
  try {
    // Habituation needs each object's time on screen before the first frame asked for.
    SelectivePipeline pipeline(scene, width, height, o, saliency::AllocationOptions{});
    const auto t0 = std::chrono::steady_clock::now();
    bool counted = false;
    pipeline.start(frames.first, [&](int done) {
      counted = true;
      if (interactive)
        std::fprintf(stderr, "\rvisibility of frames before %d: %d/%d", frames.first, done,
                     frames.first);
    });
    if (counted && interactive) std::fprintf(stderr, "\r\033[K");
    if (counted && !quiet)
      std::fprintf(stderr, "selective saliency: on-screen times from frames 0 to %d (%.2f s)\n",
                   frames.first - 1, seconds_since(t0));
    SelectiveFrame sf;
    for (int f = frames.first; f <= frames.last; ++f) {
      pipeline.map(f, &sf);
      const sal::Stats& st = sf.saliency;
      const sal::Maps& maps = pipeline.maps();
      const std::string base = out_dir + "/" + scene.name + "." + zero_padded(f, 4);
      warn_nonfinite(st, scene.name + " frame " + std::to_string(f));
      for (int c = 0; c < sal::kChannelCount; ++c)
        if (st.state[size_t(c)] == sal::ChannelState::kComputed)
          write_map(base, sal::kChannelNames[size_t(c)], maps.channel[size_t(c)], colormap);
      write_map(base, "saliency", maps.composite, colormap);
      write_stats(base + ".saliency.json", scene.source_path, f, still, o, st, width, height,
                  sf.snapshot.total_s);
      if (!quiet)
        std::fprintf(stderr,
                     "selective saliency: %s frame %d (%d/%d), %dx%d, %s; snapshot %.1f ms, "
                     "map %.1f ms -> %s.*\n",
                     scene.name.c_str(), f, f - frames.first + 1, frames.count(), width, height,
                     sf.channels.c_str(), 1e3 * sf.snapshot.total_s, 1e3 * st.total_s,
                     base.c_str());
    }
  } catch (const GlError& e) {
    std::fprintf(stderr, "selective saliency: %s\n", e.what());
    return kExitFailure;
  }
  if (!quiet && frames.count() > 1)
    std::fprintf(stderr, "selective saliency: %d frames in %.2f s\n", frames.count(),
                 seconds_since(t_start));
  return kExitOk;
}

}  // namespace sel::app
