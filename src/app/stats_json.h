// Per-frame statistics as JSON, written the same crash-safe way as the images (temporary file
// beside the target, then rename). Hand-written: the output is one flat object, and the only
// subtle part, escaping, is tested on its own.
//
// <base>.stats.json keys (times in seconds, wall clock):
//   scene, scene_path, mode, frame, width, height, spp (uniform only: every pixel's count),
//   max_depth, seed, threads (threads used,
//   after resolving 0 = all cores), load_s and build_s (once per run: scene load, BVH build; the
//   same in every frame's file), set_frame_s, trace_s, write_s (images of this frame), total_s
//   (wall time from the start of the run to the end of this frame's images), samples,
//   camera_rays, extension_rays, shadow_rays, rays, rays_per_s, nonfinite_samples,
//   nonfinite_pixels, first_nonfinite_x, first_nonfinite_y (-1 when none),
//   exr, png, spp_png (file names), spp_png_white (the count the sample map draws white: the
//   most any pixel of the frame got), settings (what --resume compares: "key=value; ..." of
//   the scene's content hash and every setting that changes the frame), files (each other file
//   of the frame: name=size:hash, verified by --resume); in selective mode also snapshot_s, saliency_s,
//   allocation_s, min_spp, max_spp, mean_spp, samples_saved, fixed_pixels, map, channels,
//   lights_used, shadow_maps, environment_maps, motion_pass ("yes", or "no" when nothing moved
//   since the previous frame: the snapshot then draws no motion).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "core/files.h"
#include "core/json_write.h"
#include "tracer/tracer.h"

namespace sel::app {

// The JSON writer is core's (core/json_write.h).
using json::json_number;
using json::json_string;
using json::JsonObject;

struct FrameStats {
  std::string scene;
  std::string scene_path;
  std::string mode = "uniform";
  int frame = 0;
  int width = 0;
  int height = 0;
  int spp = 0;
  int max_depth = 0;
  uint32_t seed = 0;
  int threads = 0;
  double load_s = 0;
  double build_s = 0;
  double set_frame_s = 0;
  double write_s = 0;
  double total_s = 0;
  TraceStats trace;  // trace_s and ray counts
  std::string exr, png, spp_png;
  int spp_png_white = 0;  // <base>.spp.png's scale: this count is white, 0 black
  std::string settings;   // render_settings (app/render_settings.h): what --resume compares
  std::string files;      // files_record of the frame's other files: what --resume verifies
  // Selective mode only (written when mode is "selective"): the stages before the trace, the
  // allocation, and what was skipped.
  double snapshot_s = 0, saliency_s = 0, allocation_s = 0;
  int min_spp = 0, max_spp = 0;
  double mean_spp = 0;           // samples / pixels
  double samples_saved = 0;      // 1 - samples / (max_spp x pixels): against uniform at max_spp
  uint64_t fixed_pixels = 0;     // held at min_spp: background, emitters seen directly
  std::string map_source;        // "saliency" or the --map file
  std::string channels;          // each channel's state, e.g. "rg, ..., motion (still frame)"
  uint32_t shadow_maps = 0, environment_maps = 0, lights_used = 0;
  bool motion_pass = false;
  // render --adaptive (written when true): the first pass's mean spp and time (its allocation
  // and trace), and the noise estimate's and top-up's time; trace_s is then both passes'.
  // The last noise estimate's dispersion D and local trust (selective::PoolStats), and the map
  // the top-ups followed: "first pass" (re-mapped from the render) or "given" (--map).
  bool adaptive = false;
  double pilot_mean_spp = 0, pilot_s = 0, estimate_s = 0;
  double noise_dispersion = 0, noise_local_trust = 0;
  std::string top_up_map;
  // The denoiser (written when denoised is true): its method, time, parameters and outliers,
  // and the raw render's file.
  bool denoised = false;
  std::string denoiser, noisy_exr;
  double denoise_s = 0;
  int denoise_passes = 0;
  double denoise_sigma_luminance = 0, denoise_sigma_normal = 0, denoise_sigma_depth = 0;
  double denoise_saliency_strength = 0;
  uint64_t denoise_outliers = 0;
  bool aovs = false;  // the EXR carries the feature buffers
};

std::string frame_stats_json(const FrameStats& s);

// Throws IoError (core/image_io.h) naming the path; leaves no temporary behind.
void write_text_file_atomic(const std::string& path, std::string_view text);

}  // namespace sel::app
