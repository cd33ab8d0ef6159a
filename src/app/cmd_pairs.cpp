// selective pairs SCENE... --out DIR [--frames A-B] [--seed S] [options]
//
// The stimuli of the paper's 2AFC experiment: per scene, the high-quality reference (uniform
// 16 spp; --reference) and the selective render (the paper's mapping; --test), rendered at
// 900x900 and filtered down
// to 600x600 for display, as lossless PNG, in a seeded random order within each pair; for an
// animated scene the pair is two frame sequences. Writes DIR/<pair>/{1,2}.png (stills) or
// DIR/<pair>/{1,2}/NNNN.png (sequences), and the manifest (manifest.json, manifest.csv) with
// per pair the files, the order, the settings, render times and the selective render's errors
// against its reference; and experiment.html, the experiment itself (experiment_page.h).
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "app/commands.h"
#include "app/experiment_page.h"
#include "app/stats_json.h"
#include "core/image_filter.h"
#include "core/image_io.h"
#include "eval/image_metrics.h"
#include "selective/adaptive.h"
#include "selective/denoised_frame.h"
#include "selective/frame_saliency.h"
#include "selective/pipeline.h"
#include "tracer/sampler.h"
#include "tracer/tracer.h"

namespace sel::app {

using namespace sel::selective;  // the method (src/selective)

namespace {

namespace fs = std::filesystem;

constexpr OptionSpec kOptions[] = {
    {"--out", "DIR", "folder for the pairs and the manifest (required)"},
    {"--frames", "A-B",
     "frames of animated scenes, one sequence per scene (default 0-23, cut "
     "to the scene's length); still scenes give frame 0"},
    {"--seed", "S", "seed of the order within each pair (default 1)"},
    {"--width", "W", "render width, 16 to 16384 as bench's (at least 16: the pairs' error metrics "
                     "include SSIM's 11-pixel window; default 900)"},
    {"--height", "H", "render height, 16 to 16384, with width x height at most 2^26 (67 Mpixel; "
                      "default 900)"},
    {"--display-width", "W",
     "display width the renders are filtered to (default 2/3 of the "
     "render: 600)"},
    {"--display-height", "H", "display height (default 2/3 of the render: 600)"},
    {"--reference", "R",
     "the pair's reference: uniform:N (N spp everywhere, default uniform:16), "
     "paper (the paper's mapping, 1-16 spp) or adaptive:M (render's default "
     "allocation at M mean spp); +dn denoises it (e.g. uniform:4+dn)"},
    {"--test", "T", "the render compared with it, in the same form (default paper)"},
    kGltfLightsOption,
    kStudioOption,
    kForceOption,
    {"--quiet", "", "no progress lines"},
};

const std::string kHelp =
    "usage: selective pairs SCENE... --out DIR [options]\n\n"
    "Renders, per scene, the reference (default uniform 16 spp) and the render tested against\n"
    "it (default the paper's selective mapping), filters both to the display size and writes\n"
    "them as PNG in a seeded random order, with manifest.json and manifest.csv (files, order,\n"
    "settings, times, errors). --reference and --test choose any uniform, paper or adaptive\n"
    "render, raw or denoised.\n\n"
    "options:\n";

// One side of a pair: how it is rendered.
struct Variant {
  enum Kind { kUniform, kPaper, kAdaptive } kind = kUniform;
  int spp = 16;     // uniform
  double mean = 4;  // adaptive
  bool denoised = false;
  std::string text;  // as given, for the manifest
};

Variant parse_variant(const std::string& option, const std::string& text) {
  Variant v;
  v.text = text;
  std::string t = text;
  if (t.ends_with("+dn")) {
    v.denoised = true;
    t.resize(t.size() - 3);
  }
  const auto bad = [&]() {
    return UsageError(option +
                      ": expected uniform:N, paper or adaptive:M (each optionally "
                      "+dn), got \"" +
                      text + "\"");
  };
  if (t == "paper") {
    v.kind = Variant::kPaper;
  } else if (t.starts_with("uniform:")) {
    v.kind = Variant::kUniform;
    v.spp = int(parse_integer(option, t.substr(8), 1, 255));
  } else if (t.starts_with("adaptive:")) {
    v.kind = Variant::kAdaptive;
    v.mean = parse_number_from(option, t.substr(9), 1.0, 16.0);
  } else {
    throw bad();
  }
  return v;
}

struct VariantRender {
  ImageRGB image;
  double seconds = 0, mean_spp = 0;
};

// `sf` is the frame's selective pipeline output (its snapshot, map and paper counts).
VariantRender render_variant(const Variant& v, Tracer& tracer, SelectivePipeline& pipeline,
                             const SelectiveFrame& sf, int W, int H, const TraceOptions& options) {
  VariantRender r;
  PixelFeatures features;
  PixelFeatures* const fp = v.denoised ? &features : nullptr;
  ImageU8 counts;
  ImageF map;
  TraceStats ts;
  if (v.kind == Variant::kUniform) {
    r.image = tracer.render_uniform(W, H, v.spp, options, &ts, {}, fp);
    counts = ImageU8(W, H, uint8_t(v.spp));
    r.seconds = ts.trace_s;
    r.mean_spp = v.spp;
  } else if (v.kind == Variant::kPaper) {
    r.image = tracer.render(sf.counts, options, &ts, {}, fp);
    counts = sf.counts;
    map = pipeline.maps().composite;
    r.seconds = sf.snapshot_s + sf.saliency_s + sf.allocation_s + ts.trace_s;
    r.mean_spp = sf.allocation.mean;
  } else {
    AdaptiveOptions ao;
    ao.mean_spp = v.mean;
    ao.max_spp = 16;
    const NoiseShapeFn shape = v.denoised ? denoiser_noise_shape(options.threads) : NoiseShapeFn{};
    AdaptiveResult ar = render_adaptive(
        tracer, pipeline.maps().composite, pipeline.fixed(), ao, options, {},
        [&](const ImageRGB& c) { return pipeline.rendered_map(c.pixels); }, fp, shape);
    r.image = std::move(ar.image);
    counts = std::move(ar.counts);
    map = std::move(ar.weights);
    r.seconds = sf.snapshot_s + sf.saliency_s + ar.pilot_s + ar.estimate_s + ar.trace_s;
    r.mean_spp = ar.allocation.mean;
  }
  if (v.denoised) {
    DenoisedFrame d = denoise_frame(r.image, features, counts, &map, options.threads);
    r.image = std::move(d.image);
    r.seconds += d.stats.seconds;
  }
  return r;
}


// The selective render's errors against its reference, summed over a sequence's frames.
struct Errors {
  ImageErrors sum;
  int frames = 0;
  void add(const ImageRGB& image, const ImageRGB& reference, const ImageF& w) {
    const ImageErrors e = image_errors(image, reference, w);
    sum.rmse += e.rmse;
    sum.relmse += e.relmse;
    sum.psnr += e.psnr;
    sum.ssim += e.ssim;
    sum.weighted += e.weighted;
    ++frames;
  }
  double mean(double v) const { return frames ? v / frames : std::nan(""); }
};

struct Pair {
  std::string id, scene, kind;
  std::vector<int> frames;
  std::vector<std::string> first, second;  // files, relative to DIR, in showing order
  int reference = 1;                       // which of the two is the reference
  double reference_s = 0, selective_s = 0, mean_spp = 0;
  double fps = 24;  // a sequence's playback rate
  Errors errors;
};

std::string json_list(const std::vector<std::string>& v) {
  std::string s = "[";
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + json_string(v[i]);
  return s + "]";
}

std::string manifest_json(const std::vector<Pair>& pairs, uint32_t seed, int w, int h, int dw,
                          int dh, const Variant& ref, const Variant& test) {
  std::ostringstream o;
  o << "{\n  \"seed\": " << seed << ",\n  \"render_width\": " << w
    << ",\n  \"render_height\": " << h << ",\n  \"display_width\": " << dw
    << ",\n  \"display_height\": " << dh
    << ",\n  \"filter\": \"area (box over each display pixel's footprint, linear radiance)\","
       "\n  \"reference_spp\": "
    << (ref.kind == Variant::kUniform ? std::to_string(ref.spp) : std::string("null"))
    << ",\n  \"reference_render\": " << json_string(ref.text)
    << ",\n  \"test_render\": " << json_string(test.text) << ",\n  \"selective\": "
    << json_string(test.kind == Variant::kPaper
                       ? std::string("paper mapping, 1-16 spp, default saliency")
                       : test.text)
    << ",\n  \"pairs\": [";
  for (size_t i = 0; i < pairs.size(); ++i) {
    const Pair& p = pairs[i];
    std::string frames = "[";
    for (size_t k = 0; k < p.frames.size(); ++k)
      frames += (k ? ", " : "") + std::to_string(p.frames[k]);
    frames += "]";
    o << (i ? "," : "") << "\n    {\n      \"id\": " << json_string(p.id)
      << ",\n      \"scene\": " << json_string(p.scene) << ",\n      \"kind\": "
      << json_string(p.kind) << ",\n      \"frames\": " << frames
      << ",\n      \"first\": " << json_list(p.first) << ",\n      \"second\": "
      << json_list(p.second) << ",\n      \"fps\": " << json_number(p.fps)
      << ",\n      \"reference\": " << p.reference
      << ",\n      \"reference_s\": " << json_number(p.reference_s)
      << ",\n      \"selective_s\": " << json_number(p.selective_s)
      << ",\n      \"selective_mean_spp\": " << json_number(p.mean_spp)
      << ",\n      \"rmse\": " << json_number(p.errors.mean(p.errors.sum.rmse))
      << ",\n      \"relmse\": " << json_number(p.errors.mean(p.errors.sum.relmse))
      << ",\n      \"psnr_db\": " << json_number(p.errors.mean(p.errors.sum.psnr))
      << ",\n      \"ssim\": " << json_number(p.errors.mean(p.errors.sum.ssim))
      << ",\n      \"weighted_rmse\": " << json_number(p.errors.mean(p.errors.sum.weighted))
      << "\n    }";
  }
  o << "\n  ]\n}\n";
  return o.str();
}

std::string manifest_csv(const std::vector<Pair>& pairs) {
  std::ostringstream o;
  o << "id,scene,kind,frames,first,second,reference,reference_s,selective_s,selective_mean_spp,"
       "rmse,relmse,psnr_db,ssim,weighted_rmse\n";
  char buf[512];
  for (const Pair& p : pairs) {
    const std::string first = p.first.size() == 1 ? p.first[0] : fs::path(p.first[0]).parent_path().string() + "/";
    const std::string second = p.second.size() == 1 ? p.second[0] : fs::path(p.second[0]).parent_path().string() + "/";
    std::snprintf(buf, sizeof buf, "%s,%s,%s,%d-%d,%s,%s,%d,%.3f,%.3f,%.3f,%.6g,%.6g,%.4f,%.5f,%.6g\n",
                  p.id.c_str(), p.scene.c_str(), p.kind.c_str(), p.frames.front(),
                  p.frames.back(), first.c_str(), second.c_str(), p.reference, p.reference_s,
                  p.selective_s, p.mean_spp, p.errors.mean(p.errors.sum.rmse),
                  p.errors.mean(p.errors.sum.relmse), p.errors.mean(p.errors.sum.psnr),
                  p.errors.mean(p.errors.sum.ssim), p.errors.mean(p.errors.sum.weighted));
    o << buf;
  }
  return o.str();
}

}  // namespace

int cmd_pairs(std::span<const std::string> argv) {
  const ParsedArgs args = parse_args(argv, kOptions);
  if (args.help) {
    std::printf("%s%s", kHelp.c_str(), format_options(kOptions).c_str());
    return kExitOk;
  }
  if (args.positionals.empty()) throw UsageError("missing SCENE (one or more .json scenes)");
  const std::string out = folder_option(args, "pairs", "");
  const int W = int_option(args, "--width", 16, 16384).value_or(900);
  const int H = int_option(args, "--height", 16, 16384).value_or(900);
  check_image_size(W, H);
  const int DW = int_option(args, "--display-width", 1, W).value_or(std::max(1, W * 2 / 3));
  const int DH = int_option(args, "--display-height", 1, H).value_or(std::max(1, H * 2 / 3));
  const uint32_t seed = uint32_t(int_option(args, "--seed", 0, 0x7fffffff).value_or(1));
  FrameRange range{0, 23};
  if (auto f = args.get("--frames")) range = parse_frame_range("--frames", *f);
  const bool quiet = args.has("--quiet");
  const Variant ref_variant =
      parse_variant("--reference", args.get("--reference").value_or("uniform:16"));
  const Variant test_variant = parse_variant("--test", args.get("--test").value_or("paper"));
  const ModelOptions gltf_lights = parse_model_options(args);
  for (const std::string& s : args.positionals)
    if (!fs::is_regular_file(s)) throw UsageError(s + ": file not found or not a regular file");
  // Every scene is loaded and checked before anything is written: a bad one named last must not
  // leave an experiment without its pair.
  std::vector<Scene> scenes;
  for (const std::string& path : args.positionals)
    scenes.push_back(load_scene_reporting(path, {}, W, H, 0.f, gltf_lights));
  check_output_folder(out);
  claim_outputs({out + "/manifest.json", out + "/manifest.csv", out + "/experiment.html"},
                args.has("--force"));

  std::vector<Pair> pairs;
  for (size_t scene_index = 0; scene_index < scenes.size(); ++scene_index) {
    const Scene& scene = scenes[scene_index];
    const std::string& path = args.positionals[scene_index];
    const std::string name = scene.name.empty() ? fs::path(path).stem().string() : scene.name;
    const bool moving = scene.frame_count > 1;
    Pair p;
    p.scene = name;
    p.kind = moving ? "animation" : "still";
    p.fps = scene.fps;
    const int first = moving ? std::min(range.first, scene.frame_count - 1) : 0;
    const int last = moving ? std::min(range.last, scene.frame_count - 1) : 0;
    for (int f = first; f <= last; ++f) p.frames.push_back(f);
    p.id = name + "-" + std::to_string(first) + (moving ? "-" + std::to_string(last) : "");
    // The order within the pair: a coin from the seed and the pair's name.
    uint32_t h = hash_u32(seed);
    for (unsigned char c : p.id) h = hash_combine(h, c);
    p.reference = (h & 1) ? 2 : 1;

    Tracer tracer(scene);
    TraceOptions options;
    options.max_depth = scene.settings.max_depth;
    saliency::Options model;
    model.fps = scene.fps;
    model.channel_maps = false;  // pairs write renders, not channel maps
    SelectivePipeline pipeline(scene, W, H, model, selective::AllocationOptions{});
    pipeline.start(first);
    double spp_sum = 0;
    for (int f : p.frames) {
      tracer.set_frame(scene.frame_view(f));
      SelectiveFrame sf;
      pipeline.frame(f, &sf);
      const VariantRender rr = render_variant(ref_variant, tracer, pipeline, sf, W, H, options);
      const VariantRender tr = render_variant(test_variant, tracer, pipeline, sf, W, H, options);
      const ImageRGB& reference = rr.image;
      const ImageRGB& selective = tr.image;
      p.reference_s += rr.seconds;
      p.selective_s += tr.seconds;
      spp_sum += tr.mean_spp;
      // The reference's own saliency weighs the errors (as in `bench`).
      p.errors.add(selective, reference, pipeline.judging_map(reference.pixels));
      char frame_name[32];
      std::snprintf(frame_name, sizeof frame_name, "%04d.png", f);
      for (int slot = 1; slot <= 2; ++slot) {
        const ImageRGB& image = slot == p.reference ? reference : selective;
        const std::string rel = moving ? p.id + "/" + std::to_string(slot) + "/" + frame_name
                                       : p.id + "/" + std::to_string(slot) + ".png";
        ensure_parent_dir(out + "/" + rel);
        write_png(out + "/" + rel, area_resample(image, DW, DH));
        (slot == 1 ? p.first : p.second).push_back(rel);
      }
      if (!quiet)
        std::fprintf(stderr, "%s: frame %d: reference (%s) %.2f s, test (%s) %.2f s (%.2f spp)\n",
                     name.c_str(), f, ref_variant.text.c_str(), rr.seconds,
                     test_variant.text.c_str(), tr.seconds, tr.mean_spp);
    }
    p.mean_spp = spp_sum / double(p.frames.size());
    pairs.push_back(p);
  }
  // The manifest and the page once every pair is there: an experiment is never run on a part.
  write_text_file_atomic(out + "/manifest.json",
                         manifest_json(pairs, seed, W, H, DW, DH, ref_variant, test_variant));
  write_text_file_atomic(out + "/manifest.csv", manifest_csv(pairs));
  std::string page = kExperimentPage;
  const size_t at = page.find("MANIFEST_JSON");
  page.replace(at, std::strlen("MANIFEST_JSON"),
               manifest_json(pairs, seed, W, H, DW, DH, ref_variant, test_variant));
  write_text_file_atomic(out + "/experiment.html", page);
  if (!quiet)
    std::fprintf(stderr, "selective pairs: %zu pairs -> %s/manifest.json\n", pairs.size(),
                 out.c_str());
  return kExitOk;
}

}  // namespace sel::app
