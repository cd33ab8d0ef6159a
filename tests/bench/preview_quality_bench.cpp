// How close the snapshot preview comes to the path-traced image: per bundled scene, SSIM and the
// mean-luminance ratio of the preview against a converged-enough trace of the same frame, as a
// Markdown table on stdout (progress on stderr; a scene takes minutes at 256 spp).
//
//   ./build/bench/preview_quality_bench [--width W] [--height H] [--spp N] [--frame F]
//                                       [--out DIR] [SCENE...]
//
// The reference uses what `selective render` uses by default (the scene's render.max_depth,
// seed 0, all cores, NEE + MIS, Russian roulette) except for the size and the sample count. The
// preview uses SnapshotOptions{} (half-size shading) and histogram visibility, and its time is
// that of a second render call: the first compiles llvmpipe's shaders. A second SSIM column is
// for the preview with every pixel shaded.
//
// A second table compares the saliency maps (saliency::Options{}) computed from the preview and
// from the traced image, both with the snapshot's depth, motion and ids (the model-space
// channels are then the same by construction): Pearson's r of the composite of all channels,
// of the composite of the image-space channels alone, and of each image-space channel. The
// paper's premise is that both command a similar response; issue #4 aims at r >= 0.9.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iterator>
#include <string>
#include <vector>

#include "app/cli.h"
#include "app/commands.h"
#include "app/progress.h"
#include "bundled_scenes.h"
#include "core/image_io.h"
#include "core/scene_load.h"
#include "eval/image_metrics.h"
#include "saliency/saliency.h"
#include "selective/frame_saliency.h"
#include "snapshot/snapshot.h"
#include "tracer/tracer.h"

namespace sel {

using namespace sel::selective;  // the method (src/selective)
namespace {

using app::UsageError;

using bench::kBundledScenes;
// The tracer's per-pixel counts are 8 bits, so more samples take several passes.
constexpr int kMaxPassSpp = 255;
constexpr int kMaxSpp = 64 * kMaxPassSpp;
// SSIM's 11x11 window must fit; the pixel cap is the scene format's.
constexpr int kMinSide = 11;
constexpr int kMaxSide = 16384;
constexpr int64_t kMaxPixels = int64_t(1) << 26;

constexpr app::OptionSpec kOptions[] = {
    {"--width", "W", "image width in pixels, 11 to 16384 (default 480)"},
    {"--height", "H", "image height in pixels, 11 to 16384 (default 360)"},
    {"--spp", "N", "reference samples per pixel, 1 to 16320 (default 256)"},
    {"--frame", "F", "frame to compare; every scene must have it (default 0)"},
    {"--out", "DIR",
     "write <scene>.preview.{png,exr} and <scene>.reference.{png,exr} there (default: nothing)"},
};

struct Settings {
  int width = 480;
  int height = 360;
  int spp = 256;
  int frame = 0;
  std::string out_dir;  // empty: write no images
  std::vector<std::string> scenes;
};

Settings parse_settings(int argc, char** argv) {
  const std::vector<std::string> argv_s(argv + 1, argv + argc);
  const app::ParsedArgs args = app::parse_args(argv_s, kOptions);
  if (args.help) {
    std::printf(
        "usage: preview_quality_bench [options] [SCENE...]\n\nSCENE is a name in "
        "scenes/ (default: all bundled scenes).\n\noptions:\n%s",
        app::format_options(kOptions).c_str());
    std::exit(app::kExitOk);
  }
  Settings s;
  s.width = app::int_option(args, "--width", kMinSide, kMaxSide).value_or(s.width);
  s.height = app::int_option(args, "--height", kMinSide, kMaxSide).value_or(s.height);
  if (int64_t(s.width) * s.height > kMaxPixels)
    throw UsageError("--width/--height: " + std::to_string(s.width) + "x" +
                     std::to_string(s.height) + " is more than " + std::to_string(kMaxPixels) +
                     " pixels");
  s.spp = app::int_option(args, "--spp", 1, kMaxSpp).value_or(s.spp);
  s.frame = app::int_option(args, "--frame", 0, 1 << 30).value_or(s.frame);
  if (auto v = args.get("--out")) {
    if (v->empty()) throw UsageError("--out: expected a folder, got \"\"");
    s.out_dir = *v;
  }
  s.scenes = args.positionals;
  if (s.scenes.empty()) s.scenes.assign(std::begin(kBundledScenes), std::end(kBundledScenes));
  return s;
}


// Everything a scene needs checked before minutes of tracing start: it loads, and has the frame.
std::vector<Scene> load_scenes(const Settings& s) {
  std::vector<Scene> scenes;
  for (const std::string& name : s.scenes) {
    if (bench::bundled_scene_path(name).empty()) {
      std::string known;
      for (const char* b : kBundledScenes) known += std::string(known.empty() ? "" : ", ") + b;
      throw UsageError("no scene \"" + name +
                       "\" in " SELECTIVE_SOURCE_DIR "/scenes (bundled: " + known + ")");
    }
    std::vector<std::string> warnings;
    scenes.push_back(bench::load_bundled_scene(name, {}, &warnings));
    for (const std::string& w : warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
    if (s.frame >= scenes.back().frame_count)
      throw UsageError("--frame: " + std::to_string(s.frame) + " is past " + name +
                       "'s last frame " + std::to_string(scenes.back().frame_count - 1));
  }
  return scenes;
}

// `spp` samples per pixel as equal passes of at most 255, pass p with seed p, averaged by sample
// count. Up to 255 spp this is exactly `selective render --spp N`; beyond, each pass is an
// independently scrambled Sobol net, so the average is still unbiased.
ImageRGB trace_reference(Tracer& tracer, const Scene& scene, const Settings& s, double* trace_s) {
  const int passes = (s.spp + kMaxPassSpp - 1) / kMaxPassSpp;
  const uint64_t total = uint64_t(s.width) * uint64_t(s.height) * uint64_t(s.spp);
  app::Progress progress(::isatty(STDERR_FILENO) ? app::Progress::Style::kBar : app::Progress::Style::kNone, 1, total);
  TraceOptions options;
  options.max_depth = scene.settings.max_depth;
  ImageRGB sum(s.width, s.height);
  uint64_t done_before = 0;
  *trace_s = 0;
  for (int p = 0; p < passes; ++p) {
    const int n = s.spp / passes + (p < s.spp % passes ? 1 : 0);
    options.seed = uint32_t(p);
    TraceStats stats;
    const ImageRGB pass = tracer.render_uniform(
        s.width, s.height, n, options, &stats,
        [&](uint64_t done, uint64_t) { progress.update(done_before + done); });
    done_before += stats.samples;
    *trace_s += stats.trace_s;
    if (stats.nonfinite_samples > 0) {
      progress.clear();
      std::fprintf(stderr, "warning: %s: %llu NaN or infinite samples were dropped\n",
                   scene.name.c_str(), static_cast<unsigned long long>(stats.nonfinite_samples));
    }
    for (size_t i = 0; i < sum.size(); ++i) sum.pixels[i] += float(n) * pass.pixels[i];
  }
  progress.clear();
  for (vec3& c : sum.pixels) c /= float(s.spp);
  return sum;
}

struct SaliencyAgreement {
  double all = 0, image_space = 0;
  double channel[4] = {};  // rg, by, luminance, edges
};

SaliencyAgreement saliency_agreement(const Scene& scene, const SnapshotBuffers& b,
                                     const ImageRGB& preview, const ImageRGB& reference) {
  namespace sal = saliency;
  const bool still = selective::is_still(scene);
  const std::vector<float> screen_time(scene.objects.size(), 0.f);  // frame 0: nothing yet
  auto maps_of = [&](const ImageRGB& colour, bool image_only) {
    const sal::Input in = selective::saliency_input(b, screen_time, still, colour.pixels);
    sal::Options o;
    o.fps = scene.fps;
    if (image_only)
      for (int c = int(sal::Channel::kMotion); c < sal::kChannelCount; ++c) o.weights[size_t(c)] = 0;
    sal::Engine engine;
    sal::Maps m;
    engine.compute(in, o, &m);
    return m;
  };
  SaliencyAgreement a;
  const sal::Maps p_all = maps_of(preview, false), r_all = maps_of(reference, false);
  a.all = pearson(p_all.composite, r_all.composite);
  const sal::Maps p_img = maps_of(preview, true), r_img = maps_of(reference, true);
  a.image_space = pearson(p_img.composite, r_img.composite);
  for (int c = 0; c < 4; ++c) a.channel[c] = pearson(p_img.channel[size_t(c)], r_img.channel[size_t(c)]);
  return a;
}

void write_pair(const std::string& base, const ImageRGB& image) {
  write_png(base + ".png", image);
  write_exr(base + ".exr", image);
}

int run(const Settings& s) {
  const std::vector<Scene> scenes = load_scenes(s);
  if (!s.out_dir.empty()) app::check_output_folder(s.out_dir);

  std::printf(
      "preview vs %d spp path tracing, %dx%d, frame %d (SSIM on display luma: sRGB-encoded, "
      "clamped, Rec.709 weights; Wang et al. 2004 window)\n\n"
      "| scene | triangles | lights | SSIM | SSIM, every pixel shaded | mean luminance ratio "
      "(preview / traced) | preview ms | trace s |\n|---|---|---|---|---|---|---|---|\n",
      s.spp, s.width, s.height, s.frame);
  std::fflush(stdout);

  std::string renderer, depths, saliency_rows;
  for (const Scene& scene : scenes) {
    std::fprintf(stderr, "%s: preview, then %d spp path tracing ...\n", scene.name.c_str(), s.spp);
    const FrameView view = scene.frame_view(s.frame);

    // The default (half-size shading) and every pixel shaded.
    ImageRGB preview(s.width, s.height), preview_full(s.width, s.height);
    SnapshotBuffers buffers;  // of the default preview, for the saliency maps
    SnapshotStats stats;
    for (int step : {2, 1}) {
      SnapshotOptions options;
      options.shading_step = step;
      Snapshot snap(scene, options);
      SnapshotBuffers b;
      snap.render(view, s.width, s.height, &b);  // warm-up: llvmpipe compiles shaders here
      SnapshotStats st;
      snap.render(view, s.width, s.height, &b, VisibilityMethod::kHistogram, &st);
      (step == 2 ? preview : preview_full).pixels = b.colour;
      if (step == 2) {
        stats = st;
        buffers = std::move(b);
      }
      renderer = snap.renderer();
    }
    if (const size_t bad = count_non_finite(preview))
      std::fprintf(stderr, "warning: %s: %zu preview pixels are NaN or infinite\n",
                   scene.name.c_str(), bad);

    Tracer tracer(scene);
    tracer.set_frame(view);
    double trace_s = 0;
    const ImageRGB reference = trace_reference(tracer, scene, s, &trace_s);

    const ImageF reference_luma = display_luminance(reference);
    const double ssim_value = ssim(display_luminance(preview), reference_luma);
    const double ssim_full = ssim(display_luminance(preview_full), reference_luma);
    const double ratio = mean_luminance_ratio(preview, reference);
    std::printf("| %s | %zu | %u | %.3f | %.3f | %.2f | %.1f | %.1f |\n", scene.name.c_str(),
                scene.triangle_count(), stats.lights, ssim_value, ssim_full, ratio,
                1e3 * stats.total_s, trace_s);
    std::fflush(stdout);
    std::fprintf(stderr, "%s: done, SSIM %.3f, trace %.1f s\n", scene.name.c_str(), ssim_value,
                 trace_s);
    const SaliencyAgreement sa = saliency_agreement(scene, buffers, preview, reference);
    char row[256];
    std::snprintf(row, sizeof row, "| %s | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f |\n",
                  scene.name.c_str(), sa.all, sa.image_space, sa.channel[0], sa.channel[1],
                  sa.channel[2], sa.channel[3]);
    saliency_rows += row;

    if (!s.out_dir.empty()) {
      write_pair(s.out_dir + "/" + scene.name + ".preview", preview);
      write_pair(s.out_dir + "/" + scene.name + ".reference", reference);
    }
    depths +=
        (depths.empty() ? "" : ", ") + scene.name + " " + std::to_string(scene.settings.max_depth);
  }

  std::printf(
      "\nsaliency maps from the preview vs from the traced image (Pearson's r; same depth, "
      "motion and ids)\n\n| scene | composite, all channels | composite, image space | "
      "R-G | B-Y | luminance | edges |\n|---|---|---|---|---|---|---|\n%s",
      saliency_rows.c_str());
  const int passes = (s.spp + kMaxPassSpp - 1) / kMaxPassSpp;
  // The split trace_reference() makes: passes of n or n + 1 samples.
  const int n = s.spp / passes;
  const std::string seeds =
      passes == 1 ? "seed 0"
                  : std::to_string(passes) + " passes of " + std::to_string(n) +
                        (s.spp % passes ? "-" + std::to_string(n + 1) : "") +
                        " spp with seeds 0 to " + std::to_string(passes - 1) + ", averaged";
  const SnapshotOptions o;
  std::printf(
      "\ntracer: max depth = the scene's render.max_depth (%s), NEE + MIS, Russian roulette, "
      "%s\npreview: %s; SnapshotOptions defaults: %d lights, %d px shadow faces, %d px "
      "environment faces, ambient x%g, light cutoff %g, min alpha %g; histogram visibility; time "
      "of a second render call\n",
      depths.c_str(), seeds.c_str(), renderer.c_str(), o.max_lights, o.shadow_resolution,
      o.environment_resolution, o.ambient_scale, o.light_cutoff, o.min_alpha);
  return app::kExitOk;
}

}  // namespace
}  // namespace sel

int main(int argc, char** argv) {
  using namespace sel;
  try {
    return run(parse_settings(argc, argv));
  } catch (const app::UsageError& e) {
    std::fprintf(stderr, "preview_quality_bench: %s\n", e.what());
    return app::kExitUsage;
  } catch (const SceneError& e) {
    std::fprintf(stderr, "%s\n", e.what());  // already "file:line:col: message"
    return app::kExitUsage;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "preview_quality_bench: failed: %s\n", e.what());
    return app::kExitFailure;
  }
}
