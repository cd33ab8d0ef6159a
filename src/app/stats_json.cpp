#include "app/stats_json.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "core/image_io.h"

namespace sel::app {

std::string frame_stats_json(const FrameStats& s) {
  JsonObject j;
  j.add_string("scene", s.scene)
      .add_string("scene_path", s.scene_path)
      .add_string("mode", s.mode)
      .add_int("frame", s.frame)
      .add_int("width", s.width)
      .add_int("height", s.height);
  // Uniform: the count of every pixel. A selective frame's counts are min_spp, max_spp and
  // mean_spp below; one "spp" there would be read as its count.
  if (s.mode != "selective") j.add_int("spp", s.spp);
  j.add_int("max_depth", s.max_depth)
      .add_uint("seed", s.seed)
      .add_int("threads", s.threads)
      .add_number("load_s", s.load_s)
      .add_number("build_s", s.build_s)
      .add_number("set_frame_s", s.set_frame_s)
      .add_number("trace_s", s.trace.trace_s)
      .add_number("write_s", s.write_s)
      .add_number("total_s", s.total_s)
      .add_uint("samples", s.trace.samples)
      .add_uint("camera_rays", s.trace.camera_rays)
      .add_uint("extension_rays", s.trace.extension_rays)
      .add_uint("shadow_rays", s.trace.shadow_rays)
      .add_uint("rays", s.trace.rays())
      .add_number("rays_per_s", s.trace.rays_per_s())
      .add_uint("nonfinite_samples", s.trace.nonfinite_samples)
      .add_uint("nonfinite_pixels", s.trace.nonfinite_pixels)
      .add_int("first_nonfinite_x", s.trace.first_nonfinite_x)
      .add_int("first_nonfinite_y", s.trace.first_nonfinite_y)
      .add_string("exr", s.exr)
      .add_string("png", s.png)
      .add_string("spp_png", s.spp_png)
      .add_int("spp_png_white", s.spp_png_white)
      .add_string("settings", s.settings)
      .add_string("files", s.files);
  if (s.mode == "selective") {
    j.add_number("snapshot_s", s.snapshot_s)
        .add_number("saliency_s", s.saliency_s)
        .add_number("allocation_s", s.allocation_s)
        .add_int("min_spp", s.min_spp)
        .add_int("max_spp", s.max_spp)
        .add_number("mean_spp", s.mean_spp)
        .add_number("samples_saved", s.samples_saved)
        .add_uint("fixed_pixels", s.fixed_pixels)
        .add_string("map", s.map_source)
        .add_string("channels", s.channels)
        .add_uint("lights_used", s.lights_used)
        .add_uint("shadow_maps", s.shadow_maps)
        .add_uint("environment_maps", s.environment_maps)
        .add_string("motion_pass", s.motion_pass ? "yes" : "no")
        .add_bool("adaptive", s.adaptive);
    if (s.adaptive)
      j.add_number("pilot_mean_spp", s.pilot_mean_spp)
          .add_number("pilot_s", s.pilot_s)
          .add_number("estimate_s", s.estimate_s)
          .add_number("noise_dispersion", s.noise_dispersion)
          .add_number("noise_local_trust", s.noise_local_trust)
          .add_string("top_up_map", s.top_up_map);
  }
  j.add_bool("denoised", s.denoised).add_bool("aovs", s.aovs);
  if (s.denoised)
    j.add_string("denoiser", s.denoiser)
        .add_number("denoise_s", s.denoise_s)
        .add_int("denoise_passes", s.denoise_passes)
        .add_number("denoise_sigma_luminance", s.denoise_sigma_luminance)
        .add_number("denoise_sigma_normal", s.denoise_sigma_normal)
        .add_number("denoise_sigma_depth", s.denoise_sigma_depth)
        .add_number("denoise_saliency_strength", s.denoise_saliency_strength)
        .add_uint("denoise_outliers", s.denoise_outliers)
        .add_string("noisy_exr", s.noisy_exr);
  return j.str();
}

void write_text_file_atomic(const std::string& path, std::string_view text) {
  // The image writers' path: each write, the fsync, the close and the folder's sync checked.
  write_file_atomic(path, text.data(), text.size());
}

}  // namespace sel::app
