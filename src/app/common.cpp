#include <cstdio>

#include "app/commands.h"

namespace sel::app {

namespace {

constexpr OptionSpec kCameraOptions[] = {
    {"--eye", "X,Y,Z", "camera position (default: the scene's camera; a bare OBJ is framed)"},
    {"--look-at", "X,Y,Z", "point the camera looks at"},
    {"--up", "X,Y,Z", "camera up direction (default 0,1,0 for a bare OBJ)"},
    {"--fov", "DEG", "vertical field of view in degrees, between 0 and 180"},
};

}  // namespace

std::span<const OptionSpec> camera_option_specs() { return kCameraOptions; }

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
  return c;
}

const std::string& scene_argument(const ParsedArgs& args) {
  if (args.positionals.empty()) throw UsageError("missing SCENE (a .json scene or an .obj file)");
  if (args.positionals.size() > 1)
    throw UsageError("expected one SCENE, got \"" + args.positionals[0] + "\" and \"" +
                     args.positionals[1] + "\"");
  return args.positionals[0];
}

Scene load_scene_reporting(const std::string& path, const CameraOverrides& camera, int width,
                           int height) {
  SceneLoadOptions options;
  options.camera = camera;
  options.width = width;
  options.height = height;
  std::vector<std::string> warnings;
  Scene scene = load_scene(path, options, &warnings);
  for (const std::string& w : warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  return scene;
}

}  // namespace sel::app
