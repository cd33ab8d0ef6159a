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
#include <filesystem>
#include <unistd.h>
#include <vector>

#include "app/commands.h"
#include "app/frame_saliency.h"
#include "app/output_paths.h"
#include "app/screen_time.h"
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
    {"--channels", "LIST",
     "channels to compute, comma-separated, of rg, by, luminance, edges, motion, depth, "
     "habituation (default all); the others get weight 0 and are not computed"},
    {"--weights", "LIST", "composite weights as name=value pairs, e.g. edges=2,depth=0.5 "
                          "(default 1 each)"},
    {"--opponency", "M", "itti (default: |(Cr-Cg)-(Sg-Sr)|, ...) or printed (the design's "
                         "copy of the paper, with inner absolute values)"},
    {"--exposure", "E", "linear radiance scale before the sRGB tone map (default 1)"},
    {"--noise-floor", "F", "image-space channels are divided by max(their maximum, F) "
                           "(default 0.02)"},
    {"--view-angle", "DEG", "horizontal angle the image subtends at the viewer's eye, for "
                            "retinal speed (default 30)"},
    {"--degrees-per-pixel", "K", "retinal degrees per pixel (default: view angle / width)"},
    {"--fps", "F", "frame rate for speeds and on-screen times (default: the scene's)"},
    {"--stationary", "V", "slower retinal speeds, in deg/s, count as still (default 0.15)"},
    {"--motion-m", "M", "motion fall-off m (default 0.4)"},
    {"--motion-a", "A", "motion fall-off A_M, deg/s (default 20)"},
    {"--depth-d", "D", "depth fall-off d (default 0.6)"},
    {"--depth-a", "A", "depth fall-off A_D (default 1.5)"},
    {"--depth-unit", "U", "depth D = z / U in scene units (default: D = z over the frame's "
                          "visible depth range, 0 nearest to 1 farthest)"},
    {"--habituation-h", "H", "habituation fall-off h (default 8; 0.255 halves at 6 s)"},
    {"--habituation-a", "A", "habituation fall-off A_H, seconds (default 20)"},
    {"--colormap", "", "also write <name>.colour.png in false colour (viridis)"},
    {"--quiet", "", "no progress or summary lines"},
};

const std::vector<OptionSpec>& saliency_options() {
  static const std::vector<OptionSpec> options = with_camera_options(kOwnOptions);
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

float positive_option(const ParsedArgs& args, std::string_view name, float fallback,
                      double hi = 1e9) {
  const auto v = args.get(name);
  if (!v) return fallback;
  return float(parse_number_open(name, *v, 0.0, hi));
}

float non_negative_option(const ParsedArgs& args, std::string_view name, float fallback) {
  const auto v = args.get(name);
  if (!v) return fallback;
  const double x = parse_number_open(name, *v, -1.0, 1e9);
  if (x < 0) throw UsageError(std::string(name) + ": expected a number >= 0, got " + *v);
  return float(x);
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  size_t start = 0;
  while (true) {
    const size_t end = s.find(sep, start);
    out.push_back(s.substr(start, end - start));
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return out;
}

int channel_or_throw(const char* option, const std::string& name) {
  const int c = sal::channel_index(name);
  if (c < 0)
    throw UsageError(std::string(option) + ": unknown channel \"" + name +
                     "\" (expected rg, by, luminance, edges, motion, depth or habituation)");
  return c;
}

sal::Options parse_saliency_options(const ParsedArgs& args, bool* colormap) {
  sal::Options o;
  std::array<bool, sal::kChannelCount> weighted{};
  if (auto list = args.get("--weights")) {
    for (const std::string& item : split(*list, ',')) {
      const size_t eq = item.find('=');
      if (eq == std::string::npos)
        throw UsageError("--weights: expected name=value pairs, got \"" + item + "\"");
      const int c = channel_or_throw("--weights", item.substr(0, eq));
      const double w = parse_number_open("--weights", item.substr(eq + 1), -1.0, 1e6);
      if (w < 0) throw UsageError("--weights: " + item + ": weights must be >= 0");
      o.weights[size_t(c)] = float(w);
      weighted[size_t(c)] = w > 0;
    }
  }
  if (auto list = args.get("--channels")) {
    std::array<bool, sal::kChannelCount> on{};
    for (const std::string& name : split(*list, ','))
      on[size_t(channel_or_throw("--channels", name))] = true;
    for (int c = 0; c < sal::kChannelCount; ++c) {
      if (on[size_t(c)]) continue;
      const std::string name(sal::kChannelNames[size_t(c)]);
      if (weighted[size_t(c)])
        throw UsageError("--weights: " + name + " has a weight but is not in --channels");
      o.weights[size_t(c)] = 0.f;
    }
  }
  float total = 0.f;
  for (float w : o.weights) total += w;
  if (total <= 0.f) throw UsageError("--channels/--weights: every channel has weight 0");
  if (auto m = args.get("--opponency")) {
    if (*m == "printed")
      o.opponency = sal::Opponency::kPrinted;
    else if (*m != "itti")
      throw UsageError("--opponency: expected itti or printed, got \"" + *m + "\"");
  }
  o.exposure = positive_option(args, "--exposure", o.exposure);
  o.noise_floor = positive_option(args, "--noise-floor", o.noise_floor);
  o.view_angle = positive_option(args, "--view-angle", o.view_angle, 360.0);
  o.degrees_per_pixel = positive_option(args, "--degrees-per-pixel", 0.f, 360.0);
  o.fps = positive_option(args, "--fps", 0.f, 1e6);  // 0: the scene's
  o.stationary = non_negative_option(args, "--stationary", o.stationary);
  o.motion_m = positive_option(args, "--motion-m", o.motion_m);
  o.motion_a = positive_option(args, "--motion-a", o.motion_a);
  o.depth_d = positive_option(args, "--depth-d", o.depth_d);
  o.depth_a = positive_option(args, "--depth-a", o.depth_a);
  o.depth_unit = positive_option(args, "--depth-unit", 0.f);
  o.habituation_h = positive_option(args, "--habituation-h", o.habituation_h);
  o.habituation_a = positive_option(args, "--habituation-a", o.habituation_a);
  *colormap = args.has("--colormap");
  return o;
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

void write_stats(const std::string& path, const std::string& source, int frame, bool still,
                 const sal::Options& o, const sal::Stats& st, int width, int height,
                 double snapshot_s) {
  JsonObject j;
  j.add_string("source", source);
  if (frame >= 0) j.add_int("frame", frame);
  j.add_int("width", width).add_int("height", height);
  j.add_string("still", still ? "yes" : "no");
  j.add_string("opponency", o.opponency == sal::Opponency::kItti ? "itti" : "printed");
  for (int c = 0; c < sal::kChannelCount; ++c) {
    const std::string name(sal::kChannelNames[size_t(c)]);
    j.add_string("channel." + name, std::string(sal::state_name(st.state[size_t(c)])));
    j.add_number("weight." + name, o.weights[size_t(c)]);
    if (sal::is_image_space(sal::Channel(c)))
      j.add_number("raw_max." + name, st.raw_max[size_t(c)]);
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

std::string channel_summary(const sal::Stats& st) {
  std::string s;
  for (int c = 0; c < sal::kChannelCount; ++c) {
    if (!s.empty()) s += ", ";
    s += std::string(sal::kChannelNames[size_t(c)]);
    if (st.state[size_t(c)] != sal::ChannelState::kComputed)
      s += " (" + std::string(sal::state_name(st.state[size_t(c)])) + ")";
  }
  return s;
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
  const std::string stem = std::filesystem::path(file).stem().string();
  const std::string base = out_dir + "/" + stem;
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
  bool colormap = false;
  sal::Options o = parse_saliency_options(args, &colormap);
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
  if (args.has("--frame") && args.has("--frames"))
    throw UsageError("--frame and --frames cannot be used together");
  const std::optional<int> frame_opt = int_option(args, "--frame", 0, 1 << 30);
  std::optional<FrameRange> range_opt;
  if (auto v = args.get("--frames")) range_opt = parse_frame_range("--frames", *v);
  const std::optional<int> width_opt = int_option(args, "--width", 1, 16384);
  const std::optional<int> height_opt = int_option(args, "--height", 1, 16384);
  const CameraOverrides camera = parse_camera_overrides(args);
  const Scene scene =
      load_scene_reporting(scene_path, camera, width_opt.value_or(0), height_opt.value_or(0));
  const int last = scene.frame_count - 1;
  const std::string available = "from 0 to " + std::to_string(last);
  FrameRange frames{0, scene.animated() ? last : 0};
  if (frame_opt) {
    if (*frame_opt > last)
      throw UsageError("--frame: expected a frame " + available + ", got " +
                       std::to_string(*frame_opt));
    frames = {*frame_opt, *frame_opt};
  } else if (range_opt) {
    if (range_opt->last > last)
      throw UsageError("--frames: expected frames " + available + ", got \"" +
                       *args.get("--frames") + "\"");
    frames = *range_opt;
  }
  const int width = width_opt.value_or(scene.settings.width);
  const int height = height_opt.value_or(scene.settings.height);
  check_image_size(width, height);
  if (o.fps <= 0.f) o.fps = scene.fps;
  const bool still = scene.frame_count == 1 || !scene.animated();
  check_output_folder(out_dir);

  const bool interactive = !quiet && ::isatty(STDERR_FILENO);
  try {
    // Habituation needs each object's time on screen before the first frame asked for.
    const bool habituation =
        !still && o.weights[size_t(sal::Channel::kHabituation)] > 0.f && frames.first > 0;
    ScreenTime screen(scene.objects.size());
    if (habituation) {
      const auto t0 = std::chrono::steady_clock::now();
      screen = screen_time_before(scene, frames.first, width, height, [&](int done) {
        if (interactive)
          std::fprintf(stderr, "\rvisibility of frames before %d: %d/%d", frames.first, done,
                       frames.first);
      });
      if (interactive) std::fprintf(stderr, "\r\033[K");
      if (!quiet)
        std::fprintf(stderr, "selective saliency: on-screen times from frames 0 to %d (%.2f s)\n",
                     frames.first - 1, seconds_since(t0));
    }
    Snapshot snap(scene);
    SnapshotBuffers b;
    sal::Engine engine;
    sal::Maps maps;
    for (int f = frames.first; f <= frames.last; ++f) {
      SnapshotStats snap_stats;
      snap.render(scene.frame_view(f), width, height, &b, VisibilityMethod::kHistogram,
                  &snap_stats);
      const std::vector<float> seconds = screen.seconds(o.fps);
      const sal::Input in = saliency_input(b, seconds, still);
      sal::Stats st;
      engine.compute(in, o, &maps, &st);
      screen.add_frame(b.visible_pixels);
      const std::string base = out_dir + "/" + scene.name + "." + zero_padded(f, 4);
      warn_nonfinite(st, scene.name + " frame " + std::to_string(f));
      for (int c = 0; c < sal::kChannelCount; ++c)
        if (st.state[size_t(c)] == sal::ChannelState::kComputed)
          write_map(base, sal::kChannelNames[size_t(c)], maps.channel[size_t(c)], colormap);
      write_map(base, "saliency", maps.composite, colormap);
      write_stats(base + ".saliency.json", scene.source_path, f, still, o, st, width, height,
                  snap_stats.total_s);
      if (!quiet)
        std::fprintf(stderr,
                     "selective saliency: %s frame %d (%d/%d), %dx%d, %s; snapshot %.1f ms, "
                     "map %.1f ms -> %s.*\n",
                     scene.name.c_str(), f, f - frames.first + 1, frames.count(), width, height,
                     channel_summary(st).c_str(), 1e3 * snap_stats.total_s, 1e3 * st.total_s,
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
