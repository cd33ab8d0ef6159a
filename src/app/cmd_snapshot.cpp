// selective snapshot SCENE [--frame N | --frames A-B] [--out DIR] [--width W --height H] ...
//
// The rasterized preview of frames, lined up pixel for pixel with the path-traced image: the
// shaded colour, object ids, linear view depth, screen motion, and per-object visible pixel
// counts with the snapshot's statistics.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "app/commands.h"
#include "app/output_paths.h"
#include "app/stats_json.h"
#include "core/colour.h"
#include "core/image_io.h"
#include "core/timing.h"
#include "snapshot/gl_context.h"
#include "snapshot/snapshot.h"

namespace sel::app {

namespace {

constexpr OptionSpec kOwnOptions[] = {
    {"--frame", "N", "frame to draw (default: frame 0 of a still, every frame of an animation)"},
    {"--frames", "A-B", "frames A to B inclusive"},
    {"--out", "DIR", "output folder (default out)"},
    kWidthOption,
    kHeightOption,
    {"--visibility", "M",
     "how visible pixels per object are counted: histogram (default, of the id buffer) or "
     "queries (depth pre-pass and one occlusion query per object)"},
    {"--lights", "K", "most significant lights shaded and shadowed, 1 to 64 (default 32)"},
    {"--shadow-resolution", "N", "texels per shadow cube-map face, 8 to 4096 (default 256)"},
    {"--environment-resolution", "N",
     "texels per environment cube-map face, 8 to 4096 (default 128)"},
    {"--shading", "M",
     "half (default: shade one pixel in four and fill the others from those of the same "
     "object, shading the pixels with none) or full (shade every pixel)"},
    {"--ambient", "S", "scale of the ambient term standing in for indirect light, 0 to 100 "
                       "(default 1)"},
    kForceOption,
    {"--quiet", "", "no summary line"},
};

// The command's own options, then the camera options every scene-loading command shares.
const std::vector<OptionSpec>& snapshot_options() {
  static const std::vector<OptionSpec> options = with_camera_options(kOwnOptions);
  return options;
}

const std::string kHelp =
    "usage: selective snapshot SCENE [options]\n\n"
    "Rasterizes frames of SCENE with OSMesa and writes, per frame, in the output folder,\n"
    "<scene>.<frame>.preview.exr/.png (the shaded preview: linear radiance; PNG sRGB),\n"
    "<scene>.<frame>.ids.exr/.png (object index + 1, 0 background; PNG in false colour),\n"
    "<scene>.<frame>.depth.exr/.png (linear view depth; PNG near white, far dark),\n"
    "<scene>.<frame>.motion.exr/.png (pixels moved since the previous frame: R = x right,\n"
    "G = y down; PNG hue = direction, brightness = length) and\n"
    "<scene>.<frame>.visibility.json (visible pixels per object, lights, shadow and\n"
    "environment map work, times).\n\noptions:\n";

// What the command line asks of every frame.
struct SnapshotJob {
  int width = 0, height = 0;
  VisibilityMethod visibility = VisibilityMethod::kHistogram;
  SnapshotOptions options;
  std::string out_dir;
  bool quiet = false;
};

// The options that need no scene.
SnapshotJob parse_job(const ParsedArgs& args) {
  SnapshotJob job;
  if (auto v = args.get("--visibility")) {
    if (*v == "queries")
      job.visibility = VisibilityMethod::kQueries;
    else if (*v != "histogram")
      throw UsageError("--visibility: expected histogram or queries, got \"" + std::string(*v) +
                       "\"");
  }
  job.out_dir = folder_option(args, "snapshot", "out");
  job.quiet = args.has("--quiet");
  SnapshotOptions& o = job.options;
  o.max_lights = int_option(args, "--lights", 1, SnapshotOptions::kMaxLights).value_or(32);
  o.shadow_resolution = int_option(args, "--shadow-resolution", 8, 4096).value_or(256);
  o.environment_resolution = int_option(args, "--environment-resolution", 8, 4096).value_or(128);
  if (auto m = args.get("--shading")) {
    if (*m == "full")
      o.shading_step = 1;
    else if (*m != "half")
      throw UsageError("--shading: expected half or full, got \"" + *m + "\"");
  }
  if (auto a = args.get("--ambient"))
    o.ambient_scale = float(parse_number_from("--ambient", *a, 0.0, 100.0));
  return job;
}

std::string frame_base(const SnapshotJob& job, const Scene& scene, int frame) {
  return job.out_dir + "/" + scene.name + "." + zero_padded(frame, 4);
}

// The preview, ids, depth and motion as EXR and as PNGs to look at.
void write_buffers(const SnapshotBuffers& b, int width, int height, const std::string& base) {
  ImageF ids(width, height), depth(width, height), depth_vis(width, height);
  ImageRGB ids_png(width, height), motion(width, height), motion_png(width, height);
  float dmin = INFINITY, dmax = 0.f, mmax = 0.f;
  for (size_t i = 0; i < b.depth.size(); ++i) {
    if (std::isfinite(b.depth[i]))
      dmin = std::min(dmin, b.depth[i]), dmax = std::max(dmax, b.depth[i]);
    mmax = std::max(mmax, glm::length(b.motion[i]));
  }
  for (size_t i = 0; i < b.depth.size(); ++i) {
    ids.pixels[i] = float(b.object_id[i]);
    ids_png.pixels[i] = id_colour(b.object_id[i]);
    depth.pixels[i] = b.depth[i];
    // Near white, far dark, log scale between the nearest and farthest surface.
    depth_vis.pixels[i] = std::isfinite(b.depth[i]) && dmax > dmin
                              ? 1.f - 0.85f * std::log(b.depth[i] / dmin) / std::log(dmax / dmin)
                              : (std::isfinite(b.depth[i]) ? 1.f : 0.f);
    const vec2 m = b.motion[i];
    motion.pixels[i] = vec3(m.x, m.y, 0.f);
    const float len = glm::length(m);
    motion_png.pixels[i] =
        len > 0.f ? hsv(std::atan2(m.y, m.x) / (2.f * kPi) + 0.5f, 1.f, len / std::max(mmax, 1e-6f))
                  : vec3(0.f);
  }
  ImageRGB preview(width, height);
  preview.pixels = b.colour;
  write_exr(base + ".preview.exr", preview);
  write_png(base + ".preview.png", preview);
  write_exr(base + ".ids.exr", ids);
  write_png(base + ".ids.png", ids_png);
  write_exr(base + ".depth.exr", depth);
  write_png(base + ".depth.png", depth_vis);
  write_exr(base + ".motion.exr", motion);
  write_png(base + ".motion.png", motion_png);
}

// <base>.visibility.json: the frame's statistics and visible pixels per object; returns the
// number of visible objects.
uint64_t write_visibility(const SnapshotJob& job, const Scene& scene, int frame,
                          const std::string& renderer, const SnapshotBuffers& b,
                          const SnapshotStats& stats, const std::string& base) {
  JsonObject j;
  j.add_string("scene", scene.name).add_int("frame", frame).add_int("width", job.width);
  j.add_int("height", job.height);
  j.add_string("visibility", job.visibility == VisibilityMethod::kQueries ? "queries" : "histogram");
  j.add_string("renderer", renderer);
  j.add_number("total_s", stats.total_s).add_number("draw_s", stats.draw_s);
  j.add_number("readback_s", stats.readback_s).add_number("shadow_s", stats.shadow_s);
  j.add_number("environment_s", stats.environment_s).add_number("shade_s", stats.shade_s);
  j.add_uint("objects_drawn", stats.objects_drawn)
      .add_uint("objects_culled", stats.objects_culled)
      .add_uint("triangles_drawn", stats.triangles_drawn);
  j.add_uint("occlusion_queries", stats.occlusion_queries);
  j.add_uint("lights", stats.lights).add_uint("lights_reaching_screen", stats.lights_reaching_screen);
  j.add_uint("lights_used", stats.lights_used).add_uint("shadow_maps", stats.shadow_maps);
  j.add_uint("shadow_faces", stats.shadow_faces).add_uint("shadow_triangles", stats.shadow_triangles);
  j.add_uint("sun_maps", stats.sun_maps);
  j.add_string("shading", job.options.shading_step == 1 ? "full" : "half");
  j.add_uint("pixels_shaded", stats.pixels_shaded);
  j.add_uint("environment_maps", stats.environment_maps)
      .add_uint("environment_triangles", stats.environment_triangles);
  j.add_uint("planar_mirrors", stats.planar_mirrors)
      .add_uint("mirror_triangles", stats.mirror_triangles);
  j.add_string("motion_pass", stats.moving ? "yes" : "no");
  uint64_t visible_objects = 0;
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    j.add_uint("pixels." + std::to_string(i) + "." + scene.objects[i].name, b.visible_pixels[i]);
    visible_objects += b.visible_pixels[i] > 0;
  }
  j.add_uint("visible_objects", visible_objects);
  write_text_file_atomic(base + ".visibility.json", j.str());
  return visible_objects;
}



}  // namespace

int cmd_snapshot(std::span<const std::string> argv) {
  const auto t_start = std::chrono::steady_clock::now();
  const ParsedArgs args = parse_args(argv, snapshot_options());
  if (args.help) {
    std::printf("%s%s", kHelp.c_str(), format_options(snapshot_options()).c_str());
    return kExitOk;
  }
  const std::string& scene_path = scene_argument(args);
  const FrameChoice frame_choice = parse_frame_choice(args);
  const std::optional<int> width_opt = int_option(args, "--width", 1, 16384);
  const std::optional<int> height_opt = int_option(args, "--height", 1, 16384);
  SnapshotJob job = parse_job(args);
  const CameraOverrides camera = parse_camera_overrides(args);

  const Scene scene = load_scene_reporting(scene_path, camera, width_opt.value_or(0),
                                           height_opt.value_or(0), 0.f, parse_model_options(args));
  const FrameRange frames = select_frames(frame_choice, args, scene);
  job.width = width_opt.value_or(scene.settings.width);
  job.height = height_opt.value_or(scene.settings.height);
  check_image_size(job.width, job.height);
  check_output_folder(job.out_dir);
  {
    std::vector<std::string> outputs;
    for (int f = frames.first; f <= frames.last; ++f) {
      const std::string base = frame_base(job, scene, f);
      for (const char* kind : {"preview", "ids", "depth", "motion"})
        for (const char* ext : {".exr", ".png"}) outputs.push_back(base + "." + kind + ext);
      outputs.push_back(base + ".visibility.json");
    }
    claim_outputs(outputs, args.has("--force"));
  }

  std::unique_ptr<Snapshot> snap;
  try {
    snap = std::make_unique<Snapshot>(scene, job.options);
  } catch (const GlError& e) {
    throw IoError(std::string("the snapshot needs OpenGL: ") + e.what());
  }
  for (int f = frames.first; f <= frames.last; ++f) {
    const auto t_frame = std::chrono::steady_clock::now();
    SnapshotStats stats;
    const SnapshotBuffers b =
        snap->render(scene.frame_view(f), job.width, job.height, job.visibility, &stats);
    const auto t_write = std::chrono::steady_clock::now();
    const std::string base = frame_base(job, scene, f);
    write_buffers(b, job.width, job.height, base);
    const uint64_t visible_objects =
        write_visibility(job, scene, f, snap->renderer(), b, stats, base);
    if (!job.quiet)
      std::fprintf(stderr,
                   "selective snapshot: %s frame %d, %dx%d, %llu of %zu objects visible, %u of %u "
                   "lights used, %u shadow faces, %u environment maps, %u planar mirrors; preview "
                   "%.1f ms (G-buffer %.1f, shadows %.1f, reflections %.1f, shading %.1f), write "
                   "%.2f s, frame %.2f s -> %s.*\n",
                   scene.name.c_str(), f, job.width, job.height,
                   (unsigned long long)visible_objects, scene.objects.size(), stats.lights_used,
                   stats.lights, stats.shadow_faces, stats.environment_maps, stats.planar_mirrors,
                   1e3 * stats.total_s, 1e3 * (stats.draw_s + stats.readback_s),
                   1e3 * stats.shadow_s, 1e3 * stats.environment_s, 1e3 * stats.shade_s,
                   seconds_since(t_write), seconds_since(t_frame), base.c_str());
  }
  if (!job.quiet && frames.count() > 1)
    std::fprintf(stderr, "selective snapshot: %s, %d frames in %.2f s -> %s\n", scene.name.c_str(),
                 frames.count(), seconds_since(t_start), job.out_dir.c_str());
  return kExitOk;
}

}  // namespace sel::app
