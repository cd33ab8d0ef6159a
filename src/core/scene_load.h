// Loading scenes: the project's JSON scene format, bare OBJ files and glTF 2.0 files (see
// docs/scene-format.md).
// Every problem found in a file is reported as a SceneError whose message starts with
// "file:line:col: " (or "file: " when no position applies), ready to print as is.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "core/gltf_load.h"
#include "core/scene.h"

namespace sel {

class SceneError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Camera overrides from the command line (--eye, --look-at, --up, --fov). For a bare OBJ file,
// what is not given is chosen so that the model's bounds fill the view.
struct CameraOverrides {
  std::optional<vec3> eye;
  std::optional<vec3> look_at;
  std::optional<vec3> up;
  std::optional<float> fov_deg;
  // --camera NAME: which of a glTF file's cameras to use (its name or its node's name); not an
  // override of the fields, so any() leaves it out. Other scenes have one camera and refuse it.
  std::optional<std::string> name;
  bool any() const { return eye || look_at || up || fov_deg; }
};

struct SceneLoadOptions {
  CameraOverrides camera;
  // The image size a bare OBJ is framed for and rendered at by default (0: 512).
  int width = 0;
  int height = 0;
  // Triangles the whole scene may have after `repeat` (2^27, ~3 GB of mesh data, keeps every
  // index below 2^32). Checked before a shape is generated or an OBJ is expanded, so a small
  // file cannot claim gigabytes; the fuzz targets lower it.
  size_t max_triangles = size_t(1) << 27;
  // Frames per second a bare glTF file's animation is sampled at, which becomes the scene's fps
  // (0: 24). A glTF file included by a JSON scene uses that scene's animation.fps.
  float gltf_fps = 0.f;
  // Decodes glTF textures' images (core/image_io.h's decode_image; the commands pass it). Without
  // one a glTF file's textures are left out with a warning.
  ImageDecoder decode_image;
  // The units of glTF files' KHR_lights_punctual intensities (gltf_load.h): photometric, as the
  // specification and Blender's default export have them, unless told otherwise.
  GltfLightUnits gltf_light_units = GltfLightUnits::kPhotometric;
  // The studio look for a bare OBJ or glTF model (scene_load.cpp, wants_studio_look): kAuto when
  // the file brings no punctual light and its emitters give the model under a tenth of the
  // studio look's irradiance (a display's glow, a mostly black emissive map); or forced.
  enum class Studio { kAuto, kOn, kOff } studio = Studio::kAuto;
};

// `s` in double quotes, as the loaders' messages name things.
std::string in_quotes(std::string_view s);

// The whole of a scene file (JSON, or a glTF's JSON): SceneError "PATH: file not found or not a
// regular file" or "PATH: cannot read file".
std::string read_scene_file(const std::string& path);

// Warnings (dropped degenerate triangles, a scene without emitters, ...) are appended to
// `warnings` when given, each a full "file: ..." line.
Scene load_scene(const std::string& path, const SceneLoadOptions& options = {},
                 std::vector<std::string>* warnings = nullptr);

// The JSON scene format from a string; `path` names the file in messages and anchors relative
// mesh paths.
Scene parse_scene_json(std::string_view text, const std::string& path,
                       const SceneLoadOptions& options = {},
                       std::vector<std::string>* warnings = nullptr);

}  // namespace sel
