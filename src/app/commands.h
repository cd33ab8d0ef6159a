// The selective subcommands and what they share: exit codes, error reporting, scene loading with
// the camera options. Each command is a function of its arguments (after the command name) that
// returns the exit code, so tests can call it without a process.
#pragma once

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "app/cli.h"
#include "app/output_paths.h"
#include "core/image.h"
#include "core/scene_load.h"

namespace sel::app {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;  // the command line was fine but the work failed (I/O, ...)
inline constexpr int kExitUsage = 2;    // bad command line or bad scene: the user must change it

// `selective ARGS...`: dispatches to a command and turns every error into one line on stderr.
int run(int argc, const char* const* argv);

int cmd_render(std::span<const std::string> args);
int cmd_info(std::span<const std::string> args);
int cmd_snapshot(std::span<const std::string> args);
int cmd_saliency(std::span<const std::string> args);
int cmd_compare(std::span<const std::string> args);
int cmd_bench(std::span<const std::string> args);
int cmd_analyze(std::span<const std::string> args);
int cmd_pairs(std::span<const std::string> args);
int cmd_farm(std::span<const std::string> args);

// The render command's option table (its own, the saliency model's and the camera's).
std::span<const OptionSpec> render_option_specs();

// What `selective render ARGS` would render, found by every check it makes before the first
// sample (the same UsageError and SceneError on a bad option, scene, frame or output folder),
// without rendering: the farm checks a job this way before submitting it.
struct RenderPlan {
  std::string scene_name;
  FrameRange frames;
  bool frame_range = false;  // output names carry frame numbers
  OutputPattern pattern;
  bool selective = true;
  int width = 0, height = 0, spp = 0;  // spp: uniform's count, selective's --max-spp
  // Per frame from frames.first, with --resume: complete, with these settings (what a task's
  // --resume will skip). All false without --resume.
  std::vector<bool> complete;
};
void check_render(std::span<const std::string> args, RenderPlan* plan);

// --eye, --look-at, --up, --fov: shared by every command that loads a scene.
std::span<const OptionSpec> camera_option_specs();
CameraOverrides parse_camera_overrides(const ParsedArgs& args);

// --gltf-lights photometric|unitless (core/gltf_load.h) and --studio auto|on|off: in the camera
// options' table, and in bench's and pairs'.
inline constexpr OptionSpec kGltfLightsOption = {
    "--gltf-lights", "U",
    "glTF light intensities: photometric (default: candela and lux, as the specification and "
    "Blender's default export write them, divided by 683 lm/W) or unitless (W/sr and W/m^2, "
    "Blender's Unitless export)"};
inline constexpr OptionSpec kStudioOption = {
    "--studio", "S",
    "a bare OBJ or glTF model's studio look (two soft panels and a sky): auto (default: when "
    "the model brings no punctual light and its emitters give it under a tenth of the look's "
    "light), on or off"};
// What --gltf-lights and --studio say about reading a bare model.
struct ModelOptions {
  GltfLightUnits lights = GltfLightUnits::kPhotometric;
  SceneLoadOptions::Studio studio = SceneLoadOptions::Studio::kAuto;
};
ModelOptions parse_model_options(const ParsedArgs& args);

// A command's own options followed by the camera options (its option table, made once).
std::vector<OptionSpec> with_camera_options(std::span<const OptionSpec> own);

// UsageError naming --width/--height when width x height is over the scene format's limit of
// 2^26 pixels.
void check_image_size(int width, int height);

// --frame N or --frames A-B (not both), parsed before the scene is loaded.
struct FrameChoice {
  std::optional<int> frame;
  std::optional<FrameRange> range;
};
FrameChoice parse_frame_choice(const ParsedArgs& args);
// The frames to work on: the choice checked against the scene, or by default frame 0 of a still
// and every frame of an animation. *several: the names carry frame numbers, because the scene
// has more than one frame or a range was asked for.
FrameRange select_frames(const FrameChoice& choice, const ParsedArgs& args, const Scene& scene,
                         bool* several = nullptr);

// The single SCENE positional, or UsageError.
const std::string& scene_argument(const ParsedArgs& args);

// load_scene(), printing its warnings as "warning: ..." lines. SceneError propagates.
// Loads a scene, printing its warnings; width and height (when > 0) are the image size a bare
// OBJ is framed for; gltf_fps (when > 0, from --fps) the rate a glTF animation is sampled at.
Scene load_scene_reporting(const std::string& path, const CameraOverrides& camera, int width = 0,
                           int height = 0, float gltf_fps = 0.f, const ModelOptions& model = {});

// An integer option in [lo, hi], if given (UsageError naming the option otherwise).
std::optional<int> int_option(const ParsedArgs& args, std::string_view name, int64_t lo,
                              int64_t hi);

// The --out of a command that writes a set of files into a folder (snapshot, saliency, bench,
// pairs, analyze): its value, or `fallback` when not given (empty: --out is required). A value
// that looks like a file (an image, JSON, CSV, Markdown, SVG or HTML extension, or a run of #)
// is refused with a UsageError, unless it is an existing folder: render and farm take file
// patterns, these commands do not, and a folder named x.exr is never what was meant.
std::string folder_option(const ParsedArgs& args, std::string_view command,
                          std::string_view fallback);

// An input picture: read_rgb/read_grey with a file that is missing, empty, not an image or cut
// short turned into a UsageError ("cannot read "a.exr": ..."), bad input rather than failed work.
ImageRGB read_input_rgb(const std::string& path);
ImageF read_input_grey(const std::string& path);

// An output file named by `option` (e.g. --json): its folder must exist and be writable, checked
// before the work so that the results are not computed and then lost.
void check_output_file(std::string_view option, const std::string& path);

// Creates the output folder and a probe file in it, so that a read-only or full location is
// reported before the work rather than after (UsageError pointing at --out).
void check_output_folder(const std::string& folder);

// --width and --height of the commands that take a scene's image size (render, snapshot,
// saliency): the side's range and the scene format's pixel cap (check_image_size).
inline constexpr OptionSpec kWidthOption = {
    "--width", "W",
    "image width in pixels, 1 to 16384, with width x height at most 2^26 (67 Mpixel; default: "
    "the scene's render.width)"};
inline constexpr OptionSpec kHeightOption = {
    "--height", "H",
    "image height in pixels, 1 to 16384, with width x height at most 2^26 (67 Mpixel; default: "
    "the scene's render.height)"};

// The --force option of every command that writes files.
inline constexpr OptionSpec kForceOption = {
    "--force", "", "replace existing output files (without it the command stops if one exists)"};

// Sets whether this command's writers may replace existing files (--force, --resume), and when
// they may not, stops it before any work with a UsageError naming the first of `outputs` that
// exists. `hint` is appended to the message (e.g. "; --resume skips complete frames").
// A frame is complete when its four files are there (render writes the stats file last, each file
// by temporary and rename, so none is ever half-written): what --resume skips.
bool frame_complete(const OutputPattern& pattern, int frame);

void claim_outputs(const std::vector<std::string>& outputs, bool overwrite,
                   const std::string& hint = "");

}  // namespace sel::app
