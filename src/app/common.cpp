#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <iterator>
#include <filesystem>
#include <system_error>

#include "app/commands.h"
#include "core/image_io.h"

namespace fs = std::filesystem;

namespace sel::app {

namespace {

constexpr OptionSpec kCameraOptions[] = {
    {"--eye", "X,Y,Z", "camera position (default: the scene's camera; a bare OBJ is framed)"},
    {"--look-at", "X,Y,Z", "point the camera looks at"},
    {"--up", "X,Y,Z", "camera up direction (default 0,1,0 for a bare OBJ)"},
    {"--fov", "DEG", "vertical field of view in degrees, between 0 and 180"},
    {"--camera", "NAME", "a glTF scene's camera, by its name or its node's (default: the first)"},
    kGltfLightsOption,
    kStudioOption,
};

}  // namespace

std::span<const OptionSpec> camera_option_specs() { return kCameraOptions; }

std::vector<OptionSpec> with_camera_options(std::span<const OptionSpec> own) {
  std::vector<OptionSpec> o(own.begin(), own.end());
  o.insert(o.end(), std::begin(kCameraOptions), std::end(kCameraOptions));
  return o;
}

void check_image_size(int width, int height) {
  constexpr int64_t kMaxPixels = int64_t(1) << 26;  // as the scene format's render.width x height
  if (int64_t(width) * height > kMaxPixels)
    throw UsageError("--width/--height: " + std::to_string(width) + "x" + std::to_string(height) +
                     " is more than " + std::to_string(kMaxPixels) +
                     " pixels (2^26, 67 Mpixel: 8192x8192, or 16384x4096)");
}

CameraOverrides parse_camera_overrides(const ParsedArgs& args) {
  CameraOverrides c;
  if (auto v = args.get("--eye")) c.eye = parse_vec3("--eye", *v);
  if (auto v = args.get("--look-at")) c.look_at = parse_vec3("--look-at", *v);
  if (auto v = args.get("--up")) {
    c.up = parse_vec3("--up", *v);
    if (glm::dot(*c.up, *c.up) == 0.f)
      throw UsageError("--up: expected a non-zero direction, got \"" + *v + "\"");
  }
  if (auto v = args.get("--fov")) c.fov_deg = float(parse_number_open("--fov", *v, 0.0, 180.0));
  if (c.eye && c.look_at && *c.eye == *c.look_at)
    throw UsageError("--eye and --look-at must differ");
  if (auto v = args.get("--camera")) {
    if (v->empty()) throw UsageError("--camera: expected a camera name, got \"\"");
    c.name = *v;
  }
  return c;
}

ModelOptions parse_model_options(const ParsedArgs& args) {
  ModelOptions m;
  if (const auto v = args.get("--gltf-lights")) {
    if (*v == "unitless")
      m.lights = GltfLightUnits::kUnitless;
    else if (*v != "photometric")
      throw UsageError("--gltf-lights: expected photometric or unitless, got \"" + *v + "\"");
  }
  if (const auto v = args.get("--studio")) {
    if (*v == "on")
      m.studio = SceneLoadOptions::Studio::kOn;
    else if (*v == "off")
      m.studio = SceneLoadOptions::Studio::kOff;
    else if (*v != "auto")
      throw UsageError("--studio: expected auto, on or off, got \"" + *v + "\"");
  }
  return m;
}

FrameChoice parse_frame_choice(const ParsedArgs& args) {
  if (args.has("--frame") && args.has("--frames"))
    throw UsageError("--frame and --frames cannot be used together");
  FrameChoice c;
  c.frame = int_option(args, "--frame", 0, 1 << 30);
  if (auto v = args.get("--frames")) c.range = parse_frame_range("--frames", *v);
  return c;
}

FrameRange select_frames(const FrameChoice& choice, const ParsedArgs& args, const Scene& scene,
                         bool* several) {
  const int last = scene.frame_count - 1;
  const std::string available = "from 0 to " + std::to_string(last) + " (the scene has " +
                                std::to_string(scene.frame_count) +
                                (scene.frame_count == 1 ? " frame)" : " frames)");
  FrameRange frames{0, scene.animated() ? last : 0};
  // A frame of a scene with several frames always carries its number, however it was chosen,
  // so frames rendered one at a time never overwrite each other or pass for one another.
  bool range = scene.frame_count > 1;
  if (choice.frame) {
    if (*choice.frame > last)
      throw UsageError("--frame: expected a frame " + available + ", got \"" +
                       *args.get("--frame") + "\"");
    frames = {*choice.frame, *choice.frame};
  } else if (choice.range) {
    if (choice.range->last > last)
      throw UsageError("--frames: expected frames " + available + ", got \"" +
                       *args.get("--frames") + "\"");
    frames = *choice.range;
    range = true;
  }
  if (several) *several = range;
  return frames;
}

const std::string& scene_argument(const ParsedArgs& args) {
  if (args.positionals.empty()) throw UsageError("missing SCENE (a .json scene, an .obj file or a .gltf/.glb file)");
  if (args.positionals.size() > 1)
    throw UsageError("expected one SCENE, got \"" + args.positionals[0] + "\" and \"" +
                     args.positionals[1] + "\"");
  return args.positionals[0];
}

Scene load_scene_reporting(const std::string& path, const CameraOverrides& camera, int width,
                           int height, float gltf_fps, const ModelOptions& model) {
  SceneLoadOptions options;
  options.gltf_light_units = model.lights;
  options.studio = model.studio;
  options.gltf_fps = gltf_fps;
  options.camera = camera;
  options.width = width;
  options.height = height;
  options.decode_image = decode_image;
  std::vector<std::string> warnings;
  Scene scene = load_scene(path, options, &warnings);
  for (const std::string& w : warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  return scene;
}

std::optional<int> int_option(const ParsedArgs& args, std::string_view name, int64_t lo,
                              int64_t hi) {
  if (auto v = args.get(name)) return int(parse_integer(name, *v, lo, hi));
  return std::nullopt;
}

std::string folder_option(const ParsedArgs& args, std::string_view command,
                          std::string_view fallback) {
  const std::optional<std::string> given = args.get("--out");
  if (!given) {
    if (fallback.empty()) throw UsageError("--out DIR is required");
    return std::string(fallback);
  }
  const std::string& out = *given;
  if (out.empty()) throw UsageError("--out: expected a folder, got \"\"");
  std::error_code ec;
  if (fs::is_directory(out, ec)) return out;
  const fs::path last = fs::path(out).filename();
  std::string ext = last.extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  static constexpr std::string_view kTextFiles[] = {".json", ".csv", ".md", ".svg", ".html", ".txt"};
  const bool file_like =
      is_image_extension(ext) ||
      std::find(std::begin(kTextFiles), std::end(kTextFiles), ext) != std::end(kTextFiles);
  if (file_like || last.string().find('#') != std::string::npos)
    throw UsageError("--out: names the folder " + std::string(command) +
                     " writes its files into (only render and farm take a file name or a # "
                     "pattern), got \"" + out + "\"");
  return out;
}

ImageRGB read_input_rgb(const std::string& path) {
  try {
    return read_rgb(path);
  } catch (const IoError& e) {
    throw UsageError(e.what());
  }
}

ImageF read_input_grey(const std::string& path) {
  try {
    return read_grey(path);
  } catch (const IoError& e) {
    throw UsageError(e.what());
  }
}

namespace {

// Whether a file can be created in `dir` (an existing folder), by creating and removing one.
bool folder_writable(const std::string& dir, std::string* why) {
  const std::string probe = dir + "/.selective-probe-" + std::to_string(::getpid());
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) {
    *why = std::strerror(errno);
    return false;
  }
  ::close(fd);
  ::unlink(probe.c_str());
  return true;
}

}  // namespace

void check_output_file(std::string_view option, const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  const std::string dir = parent.empty() ? "." : parent.string();
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw UsageError(std::string(option) + ": the folder \"" + dir + "\" of \"" + path +
                     "\" does not exist");
  std::string why;
  if (!folder_writable(dir, &why))
    throw UsageError(std::string(option) + ": cannot write to the folder \"" + dir + "\": " + why);
}

// Creates the output folder and a probe file in it, so that a read-only or full location is
// reported before minutes of rendering rather than after.
void check_output_folder(const std::string& folder) {
  const std::string dir = folder.empty() ? "." : folder;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec)
    throw UsageError("cannot create the output folder \"" + dir + "\": " + ec.message() +
                     " (choose another with --out)");
  if (!fs::is_directory(dir, ec))
    throw UsageError("the output folder \"" + dir +
                     "\" is not a folder (choose another with --out)");
  std::string why;
  if (!folder_writable(dir, &why))
    throw UsageError("cannot write to the output folder \"" + dir + "\": " + why +
                     " (choose another with --out)");
}

bool frame_complete(const OutputPattern& pattern, int frame) {
  const FramePaths p = pattern.paths(frame);
  std::error_code ec;
  return fs::exists(p.stats_json, ec) && fs::exists(p.exr, ec) && fs::exists(p.png, ec) &&
         fs::exists(p.spp_png, ec);
}

void claim_outputs(const std::vector<std::string>& outputs, bool overwrite,
                   const std::string& hint) {
  set_overwrite_allowed(overwrite);
  if (overwrite) return;
  std::error_code ec;
  const std::string* first = nullptr;
  size_t count = 0;
  for (const std::string& p : outputs)
    if (fs::exists(p, ec)) {
      if (!first) first = &p;
      ++count;
    }
  if (!first) return;
  std::string msg = "\"" + *first + "\" exists";
  if (count > 1) msg += " (and " + std::to_string(count - 1) + " more of this command's outputs)";
  throw UsageError(msg + "; --force overwrites" + hint);
}

}  // namespace sel::app
