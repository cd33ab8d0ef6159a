// selective saliency SCENE [--frame N | --frames A-B] [--out DIR] [--channels LIST] ...
// selective saliency --image PATH [PATH...] [--fixations FILE.csv] [--out DIR] ...
//
// The saliency map of frames of a scene (from the snapshot's preview and buffers, with the
// habituation history of the frames before) or of pictures (image-space channels only): every
// channel computed and the composite, as float EXR and grey PNG, with the statistics; with
// --fixations, each picture's maps scored against where people looked (eval/fixation_report.h).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <filesystem>
#include <set>
#include <unistd.h>
#include <vector>

#include "app/commands.h"
#include "eval/fixation_report.h"
#include "app/output_paths.h"
#include "app/progress.h"
#include "app/saliency_options.h"
#include "app/stats_json.h"
#include "core/colour.h"
#include "core/image_io.h"
#include "core/timing.h"
#include "saliency/saliency.h"
#include "selective/frame_saliency.h"
#include "selective/pipeline.h"
#include "snapshot/gl_context.h"
#include "snapshot/snapshot.h"

namespace sel::app {

using namespace sel::selective;  // the method (src/selective)
using eval::FixationScorer;
using eval::FixationScoringOptions;
using eval::ScoredPicture;

namespace {

namespace sal = sel::saliency;

constexpr OptionSpec kOwnOptions[] = {
    {"--image", "PATH", "analyse pictures (EXR, HDR: linear; PNG, JPEG: sRGB) instead of a "
                        "scene: a file or a folder (its .jpg, .jpeg, .png, .exr, .hdr files); "
                        "more files or folders may follow as arguments; image-space channels "
                        "only"},
    {"--frame", "N", "frame to analyse (default: frame 0 of a still, every frame of an animation)"},
    {"--frames", "A-B", "frames A to B inclusive"},
    {"--out", "DIR", "output folder (default out)"},
    kWidthOption,
    kHeightOption,
    {"--fixations", "FILE", "with --image: score each picture's maps against FILE.csv's "
                            "fixations (columns image,subject,index,x,y,duration_ms in any "
                            "order; image = file stem; one outside its picture counts at the "
                            "edge, with a warning); writes <out>/fixations.json and fixations.md"},
    {"--maps", "M", "with --image: maps to write: all, saliency (the composite only) or none "
                    "(default all; none with --fixations)"},
    {"--stems", "LIST", "with --image: only the pictures with these stems, e.g. 1351-1500 "
                        "(numbers) or a,b,1001-1010"},
    {"--skip-first-fixation", "", "with --fixations: drop each scanpath's first fixation "
                                  "(default: kept)"},
    {"--fixation-sigma", "PX", "with --fixations: the density's blur (default 24 px x long "
                               "side / 800, one degree in OSIE)"},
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
    "       selective saliency --image PATH [PATH...] [--fixations FILE.csv] [options]\n\n"
    "Computes the saliency map of frames of SCENE (from the rasterized snapshot: colour,\n"
    "depth, motion, object ids, and each object's time on screen over the frames before)\n"
    "or of a picture, and writes in the output folder, per frame, for each channel computed\n"
    "and for the composite (\"saliency\"): <base>.<name>.exr (float) and <base>.<name>.png\n"
    "(grey, 0 black to 1 white), and <base>.saliency.json (what was computed or skipped and\n"
    "why, stage times, non-finite inputs). <base> is <scene>.<frame> or the picture's name.\n"
    "A still (one frame, or nothing moves) has no motion or habituation channel.\n"
    "With --fixations, every map of each picture is scored against the fixations on it\n"
    "(AUC-Judd, sAUC, NSS, CC, KL, SIM, f, gain), beside a centred Gaussian (floor) and each\n"
    "observer predicted from the others (ceiling): a table on stdout, <out>/fixations.json\n"
    "and <out>/fixations.md.\n\noptions:\n";

std::string fixed_seconds(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", s);
  return b;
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

enum class MapsToWrite { kAll, kSaliency, kNone };

// Every file a frame could write (which channels are computed is only known afterwards): any
// that exists stops the command before the work, unless --force.
std::vector<std::string> possible_outputs(const std::string& base,
                                          MapsToWrite maps = MapsToWrite::kAll) {
  if (maps == MapsToWrite::kNone) return {};
  std::vector<std::string> out = {base + ".saliency.json"};
  std::vector<std::string_view> names;
  if (maps == MapsToWrite::kAll) names.assign(sal::kChannelNames.begin(), sal::kChannelNames.end());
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

bool is_picture_extension(std::string ext) {
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".jpg" || ext == ".jpeg" || ext == ".png" || ext == ".exr" || ext == ".hdr";
}

// --image's value and the arguments after it: files as given, folders as their pictures,
// sorted by name.
std::vector<std::string> picture_paths(const std::string& first,
                                       const std::vector<std::string>& rest) {
  std::vector<std::string> args = {first};
  args.insert(args.end(), rest.begin(), rest.end());
  for (const std::string& a : rest) {
    const std::string ext = std::filesystem::path(a).extension().string();
    if (ext == ".json" || ext == ".obj") throw UsageError("give a SCENE or --image FILE, not both");
  }
  std::vector<std::string> files;
  for (const std::string& a : args) {
    if (a.empty()) throw UsageError("--image: expected a file or a folder, got \"\"");
    std::error_code ec;
    if (std::filesystem::is_directory(a, ec)) {
      std::vector<std::string> found;
      for (const auto& e : std::filesystem::directory_iterator(a, ec))
        if (e.is_regular_file(ec) && is_picture_extension(e.path().extension().string()))
          found.push_back(e.path().string());
      if (ec) throw IoError("cannot read the folder \"" + a + "\": " + ec.message());
      if (found.empty())
        throw UsageError("--image: no .jpg, .jpeg, .png, .exr or .hdr files in the folder \"" +
                         a + "\"");
      std::sort(found.begin(), found.end());
      files.insert(files.end(), found.begin(), found.end());
      continue;
    }
    if (!std::filesystem::exists(a, ec)) throw UsageError("--image: " + a + ": no such file");
    files.push_back(a);
  }
  return files;
}

// --stems: names, and ranges A-B of numeric names (at most 18 digits each), parsed once.
struct StemFilter {
  std::set<std::string> names;
  std::vector<std::pair<long long, long long>> ranges;

  static bool is_number(std::string_view s) {
    return !s.empty() && s.size() <= 18 &&
           std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
  }

  explicit StemFilter(std::string_view list) {
    size_t start = 0;
    while (start <= list.size()) {
      size_t comma = list.find(',', start);
      if (comma == std::string_view::npos) comma = list.size();
      const std::string item(list.substr(start, comma - start));
      if (item.empty())
        throw UsageError("--stems: expected names or ranges A-B separated by commas, got \"" +
                         std::string(list) + "\"");
      const size_t dash = item.find('-');
      const bool range_like =
          dash != std::string::npos && dash > 0 && dash + 1 < item.size() &&
          std::all_of(item.begin(), item.end(), [](char c) { return c == '-' || std::isdigit(c); });
      if (range_like) {
        const std::string a = item.substr(0, dash), b = item.substr(dash + 1);
        if (!is_number(a) || !is_number(b)) throw UsageError("--stems: bad range \"" + item + "\"");
        ranges.emplace_back(std::stoll(a), std::stoll(b));
        if (ranges.back().first > ranges.back().second)
          throw UsageError("--stems: range \"" + item + "\" ends before it starts");
      } else {
        names.insert(item);
      }
      start = comma + 1;
    }
  }

  bool matches(const std::string& stem) const {
    if (names.count(stem)) return true;
    if (!is_number(stem)) return false;
    const long long v = std::stoll(stem);
    for (const auto& [a, b] : ranges)
      if (v >= a && v <= b) return true;
    return false;
  }
};

// The pictures --image names (files and folders), narrowed by --stems, and their stems, which
// must differ (their outputs and fixations would be mixed up).
std::vector<std::string> select_pictures(const ParsedArgs& args, const std::string& first,
                                         std::vector<std::string>* stems) {
  const std::optional<std::string> stems_list = args.get("--stems");
  std::optional<StemFilter> stem_filter;
  if (stems_list) stem_filter.emplace(*stems_list);

  std::vector<std::string> files = picture_paths(first, args.positionals);
  if (stems_list) {
    const size_t given = files.size();
    std::erase_if(files, [&](const std::string& f) {
      return !stem_filter->matches(std::filesystem::path(f).stem().string());
    });
    if (files.empty())
      throw UsageError("--stems " + *stems_list + ": none of the " + std::to_string(given) +
                       " pictures has such a name");
  }
  {
    std::map<std::string, std::string> seen;
    for (const std::string& f : files) {
      const std::string stem = std::filesystem::path(f).stem().string();
      if (auto it = seen.find(stem); it != seen.end())
        throw UsageError("--image: \"" + it->second + "\" and \"" + f + "\" have the same name " +
                         stem + " (their outputs and fixations would be mixed up)");
      seen.emplace(stem, f);
      stems->push_back(stem);
    }
  }
  return files;
}

// Every picture decodes, before any output is made: a missing, empty, foreign or cut-short file
// stops the command with all such files named. Each picture is decoded twice (here and for its
// maps), a small cost beside its maps; in exchange a bad file never leaves a batch half done.
void check_pictures(const std::vector<std::string>& files) {
  std::vector<std::string> bad;
  for (const std::string& f : files) {
    try {
      read_rgb(f);
    } catch (const IoError& e) {
      bad.push_back(e.what());
    }
  }
  if (bad.empty()) return;
  std::string msg = "--image: " + std::to_string(bad.size()) + " of " +
                    std::to_string(files.size()) + " pictures cannot be read, nothing was written:";
  for (size_t i = 0; i < std::min<size_t>(bad.size(), 3); ++i) msg += (i ? " | " : " ") + bad[i];
  if (bad.size() > 3) msg += " | and " + std::to_string(bad.size() - 3) + " more";
  throw UsageError(msg);
}

// The fixation scorer of --fixations FILE.csv for these pictures; refused when the file has no
// fixations on any of them.
FixationScorer make_scorer(const ParsedArgs& args, const std::string& fixations_path,
                           double sigma_px, const std::vector<std::string>& files,
                           const std::vector<std::string>& stems) {
  std::vector<ScoredPicture> pictures;
  for (size_t i = 0; i < files.size(); ++i) {
    const ImageSize size = read_image_size(files[i]);
    pictures.push_back({stems[i], size.width, size.height, files[i]});
  }
  FixationScoringOptions so;
  so.csv_path = fixations_path;
  so.skip_first = args.has("--skip-first-fixation");
  so.sigma_px = sigma_px;
  std::optional<FixationScorer> scorer;
  try {
    scorer.emplace(so, std::move(pictures));
  } catch (const FixationError& e) {
    throw UsageError(e.what());
  }
  const std::vector<std::string> missing = scorer->stems_without_fixations();
  if (missing.size() == files.size())
    throw UsageError("--fixations " + fixations_path + " has no fixations on any of the " +
                     std::to_string(files.size()) + " pictures (its image column names file "
                     "stems, e.g. \"" + stems[0] + "\")");
  return std::move(*scorer);
}

int run_images(const ParsedArgs& args, const std::string& first, const std::string& out_dir,
               sal::Options o, bool colormap, bool quiet) {
  const auto t_start = std::chrono::steady_clock::now();
  for (const char* scene_only : {"--frame", "--frames", "--width", "--height", "--eye",
                                 "--look-at", "--up", "--fov", "--camera"})
    if (args.has(scene_only))
      throw UsageError(std::string(scene_only) + " applies to scenes, not to --image");
  const std::optional<std::string> fixations_path = args.get("--fixations");
  for (const char* needs_fixations : {"--skip-first-fixation", "--fixation-sigma"})
    if (args.has(needs_fixations) && !fixations_path)
      throw UsageError(std::string(needs_fixations) + " needs --fixations FILE.csv");
  if (fixations_path && fixations_path->empty())
    throw UsageError("--fixations: expected a file, got \"\"");
  MapsToWrite maps_mode = fixations_path ? MapsToWrite::kNone : MapsToWrite::kAll;
  if (auto m = args.get("--maps")) {
    if (*m == "all") maps_mode = MapsToWrite::kAll;
    else if (*m == "saliency") maps_mode = MapsToWrite::kSaliency;
    else if (*m == "none") maps_mode = MapsToWrite::kNone;
    else throw UsageError("--maps: expected all, saliency or none, got \"" + *m + "\"");
  }
  if (maps_mode == MapsToWrite::kNone && !fixations_path)
    throw UsageError("--maps none writes nothing without --fixations FILE.csv");
  double sigma_px = 0;
  if (auto s = args.get("--fixation-sigma"))
    sigma_px = parse_number_open("--fixation-sigma", *s, 0, 1000);
  std::vector<std::string> stems;
  const std::vector<std::string> files = select_pictures(args, first, &stems);
  check_pictures(files);
  std::optional<FixationScorer> scorer;
  if (fixations_path) scorer = make_scorer(args, *fixations_path, sigma_px, files, stems);

  check_output_folder(out_dir);
  {
    std::vector<std::string> outputs;
    for (const std::string& stem : stems) {
      const std::vector<std::string> p = possible_outputs(out_dir + "/" + stem, maps_mode);
      outputs.insert(outputs.end(), p.begin(), p.end());
    }
    if (scorer) {
      outputs.push_back(out_dir + "/fixations.json");
      outputs.push_back(out_dir + "/fixations.md");
    }
    claim_outputs(outputs, args.has("--force"));
  }
  if (scorer && !quiet)
    for (const std::string& stem : scorer->stems_without_fixations())
      std::fprintf(stderr, "warning: %s: no fixations in %s (not scored)\n", stem.c_str(),
                   fixations_path->c_str());
  if (scorer && !quiet)
    for (const std::string& w : scorer->outside_warnings())
      std::fprintf(stderr, "warning: %s\n", w.c_str());

  if (o.fps <= 0.f) o.fps = 24.f;
  const bool several = files.size() > 1;
  const bool interactive = !quiet && several && ::isatty(STDERR_FILENO);
  ProgressThrottle throttle;
  bool drawn = false;
  sal::Engine engine;  // one for all pictures: its buffers are kept across images of one size
  sal::Maps maps;
  sal::Stats st;
  for (size_t i = 0; i < files.size(); ++i) {
    const std::string& file = files[i];
    const ImageRGB image = read_rgb(file);  // decoded once already (check_pictures)
    const std::string base = out_dir + "/" + stems[i];
    sal::Input in;
    in.width = image.width;
    in.height = image.height;
    in.rgb = image.pixels;
    in.still = true;
    engine.compute(in, o, &maps, &st);
    if (!quiet) {
      if (drawn) std::fprintf(stderr, "\r\033[K");
      drawn = false;
      warn_nonfinite(st, file);
    }
    if (maps_mode == MapsToWrite::kAll)
      for (int c = 0; c < sal::kChannelCount; ++c)
        if (st.state[size_t(c)] == sal::ChannelState::kComputed)
          write_map(base, sal::kChannelNames[size_t(c)], maps.channel[size_t(c)], colormap);
    if (maps_mode != MapsToWrite::kNone) {
      write_map(base, "saliency", maps.composite, colormap);
      write_stats(base + ".saliency.json", file, -1, true, o, st, image.width, image.height, -1);
    }
    if (scorer && scorer->has_fixations(stems[i])) {
      std::vector<std::pair<std::string, const ImageF*>> scored = {{"saliency", &maps.composite}};
      for (int c = 0; c < sal::kChannelCount; ++c)
        if (st.state[size_t(c)] == sal::ChannelState::kComputed)
          scored.emplace_back(std::string(sal::kChannelNames[size_t(c)]),
                              &maps.channel[size_t(c)]);
      scorer->score(i, scored);
    }
    if (interactive) {
      const double elapsed = seconds_since(t_start);
      if (throttle.due(elapsed) || i + 1 == files.size()) {
        const double eta = elapsed / double(i + 1) * double(files.size() - i - 1);
        std::fprintf(stderr, "\rselective saliency: %zu/%zu pictures  %s  ETA %s", i + 1,
                     files.size(), stems[i].c_str(), format_duration(eta).c_str());
        drawn = true;
      }
    } else if (!quiet) {
      std::string where = maps_mode == MapsToWrite::kNone ? "" : " -> " + base + ".*";
      std::string count = several ? " (" + std::to_string(i + 1) + "/" +
                                        std::to_string(files.size()) + ")"
                                  : "";
      std::fprintf(stderr, "selective saliency: %s%s, %dx%d, %s; %.1f ms%s\n", file.c_str(),
                   count.c_str(), image.width, image.height, channel_summary(st).c_str(),
                   1e3 * st.total_s, where.c_str());
    }
  }
  if (drawn) std::fprintf(stderr, "\r\033[K");
  if (scorer) {
    write_text_file_atomic(out_dir + "/fixations.json", scorer->json());
    write_text_file_atomic(out_dir + "/fixations.md", scorer->markdown());
    std::fputs(scorer->table().c_str(), stdout);
  }
  if (!quiet && (several || scorer)) {
    std::string scoring;
    if (scorer)
      scoring = " (scoring " + fixed_seconds(scorer->scoring_s()) + ") -> " + out_dir +
                "/fixations.json, fixations.md";
    std::fprintf(stderr, "selective saliency: %zu pictures in %s s%s\n", files.size(),
                 fixed_seconds(seconds_since(t_start)).c_str(), scoring.c_str());
  }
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
  const std::string out_dir = folder_option(args, "saliency", "out");
  const bool quiet = args.has("--quiet");
  if (auto file = args.get("--image")) return run_images(args, *file, out_dir, o, colormap, quiet);
  for (const char* image_only :
       {"--fixations", "--maps", "--stems", "--skip-first-fixation", "--fixation-sigma"})
    if (args.has(image_only))
      throw UsageError(std::string(image_only) + " applies to --image, not to scenes");

  if (args.positionals.empty())
    throw UsageError("missing SCENE (a .json scene, an .obj file or a .gltf/.glb file) or --image FILE");
  const std::string& scene_path = scene_argument(args);
  const FrameChoice frame_choice = parse_frame_choice(args);
  const std::optional<int> width_opt = int_option(args, "--width", 1, 16384);
  const std::optional<int> height_opt = int_option(args, "--height", 1, 16384);
  const CameraOverrides camera = parse_camera_overrides(args);
  const Scene scene =
      load_scene_reporting(scene_path, camera, width_opt.value_or(0), height_opt.value_or(0), o.fps,
                           parse_model_options(args));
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
    SelectivePipeline pipeline(scene, width, height, o, selective::AllocationOptions{});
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
