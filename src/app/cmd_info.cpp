// selective info SCENE [--eye X,Y,Z --look-at X,Y,Z --up X,Y,Z --fov DEG]
//
// Prints what a scene holds, to stdout: triangles, objects (triangles, static or animated),
// emitters and an estimate of their total emitted power, materials, frames, render settings and
// the world bounds at frame 0. Useful to check a scene file before a long render; its exit code
// and messages are those of `render`, so `selective info` also validates a file.
#include <algorithm>
#include <cstdio>
#include <vector>

#include "app/commands.h"

namespace sel::app {

namespace {

const std::string kHelp =
    "usage: selective info SCENE [options]\n\n"
    "Describes SCENE (a .json scene, an .obj, or a .gltf/.glb file): triangles, objects,\n"
    "lights, materials, textures, cameras, frames, resolution and bounds at frame 0.\n\noptions:\n";

std::string fmt_vec(const vec3& v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%g, %g, %g)", double(v.x), double(v.y), double(v.z));
  return buf;
}

}  // namespace

int cmd_info(std::span<const std::string> argv) {
  const std::span<const OptionSpec> specs = camera_option_specs();
  const ParsedArgs args = parse_args(argv, specs);
  if (args.help) {
    std::printf("%s%s", kHelp.c_str(), format_options(specs).c_str());
    return kExitOk;
  }
  const std::string& path = scene_argument(args);
  const CameraOverrides camera = parse_camera_overrides(args);
  const Scene scene = load_scene_reporting(path, camera, 0, 0, 0.f, parse_model_options(args));

  std::printf("scene       %s (%s)\n", scene.name.c_str(), scene.source_path.c_str());
  std::printf("triangles   %zu\n", scene.triangle_count());

  size_t name_width = 4;
  for (const Object& o : scene.objects) name_width = std::max(name_width, o.name.size());
  for (const Material& m : scene.materials) name_width = std::max(name_width, m.name.size());
  const int w = int(name_width);

  size_t animated_objects = 0;
  for (const Object& o : scene.objects) animated_objects += o.animated() ? 1 : 0;
  std::printf("objects     %zu (%zu animated)\n", scene.objects.size(), animated_objects);
  for (const Object& o : scene.objects)
    std::printf("  %-*s  %9zu triangles  %s\n", w, o.name.c_str(), o.mesh.triangle_count(),
                o.animated() ? "animated" : "static");

  std::printf(
      "lights      %zu emissive triangles, emitted power %.6g "
      "(sum of area * pi * luminance(emission), x2 if two-sided)\n",
      scene.emissive_triangle_count(), scene.emitted_power(0));
  if (!scene.lights.empty()) {
    std::printf(
        "            %zu punctual (intensity: W/sr for point and spot, W/m^2 for "
        "directional)\n",
        scene.lights.size());
    size_t lw = 4;
    for (const PunctualLight& l : scene.lights) lw = std::max(lw, l.name.size());
    const FrameView view = scene.frame_view(0);
    for (size_t i = 0; i < scene.lights.size(); ++i) {
      const PunctualLight& l = scene.lights[i];
      const PunctualLightView& v = view.lights[i];
      std::printf("  %-*s  %-11s intensity %s", int(lw), l.name.c_str(), punctual_type_name(l.type),
                  fmt_vec(l.intensity).c_str());
      if (l.type != PunctualType::kDirectional) std::printf("  at %s", fmt_vec(v.position).c_str());
      if (l.type != PunctualType::kPoint) std::printf("  towards %s", fmt_vec(v.direction).c_str());
      if (l.type == PunctualType::kSpot)
        std::printf("  cone %g-%g deg", double(l.inner_cone * 180.f / kPi),
                    double(l.outer_cone * 180.f / kPi));
      std::printf("%s\n", l.animated() ? "  animated" : "");
    }
  }

  std::printf("materials   %zu\n", scene.materials.size());
  for (const Material& m : scene.materials) {
    std::printf("  %-*s  %s", w, m.name.c_str(), material_type_name(m.type));
    if (m.emissive())
      std::printf("  emission %s%s", fmt_vec(m.emission).c_str(), m.two_sided ? " two-sided" : "");
    if (m.colour_texture >= 0)
      std::printf("  colour texture %s", scene.textures[size_t(m.colour_texture)].name.c_str());
    if (m.emission_texture >= 0)
      std::printf("  emission texture %s", scene.textures[size_t(m.emission_texture)].name.c_str());
    if (m.blended()) {
      // glTF's blend, worked out per hit: its shares and the data maps that vary them.
      std::printf("  metallic %g transmission %g", double(m.metallic), double(m.transmission));
      const auto map = [&](int32_t t, const char* what) {
        if (t >= 0) std::printf("  %s map %s", what, scene.textures[size_t(t)].name.c_str());
      };
      map(m.metal_rough_texture, "metallic-roughness");
      map(m.normal_texture, "normal");
      map(m.transmission_texture, "transmission");
    }
    if (m.type == MaterialType::Glass && m.roughness > 0.f)
      std::printf("  roughness %g", double(m.roughness));
    std::printf("\n");
  }
  if (!scene.textures.empty()) {
    std::printf("textures    %zu\n", scene.textures.size());
    for (const Texture& t : scene.textures)
      std::printf("  %s  %dx%d%s%s\n", t.name.c_str(), t.width, t.height,
                  t.nearest ? ", nearest" : "", t.linear ? ", data (linear)" : "");
  }
  if (!scene.camera_choices.empty()) {
    std::printf("cameras     %zu (in use: %s; --camera NAME picks another)\n",
                scene.camera_choices.size(),
                scene.camera_name.empty() ? "framed to the bounds" : scene.camera_name.c_str());
    for (const std::string& c : scene.camera_choices) std::printf("  %s\n", c.c_str());
  }

  if (scene.frame_count == 1)
    std::printf("frames      1 (still)\n");
  else
    std::printf("frames      %d at %g fps (%.3g s)%s\n", scene.frame_count, double(scene.fps),
                double(scene.frame_count) / double(scene.fps),
                scene.camera.animated() ? ", camera animated" : "");
  std::printf("resolution  %dx%d, %d spp, max depth %d\n", scene.settings.width,
              scene.settings.height, scene.settings.spp, scene.settings.max_depth);
  std::printf("background  %s\n", fmt_vec(scene.background).c_str());
  // The geometry's own bounds: the studio look's panels are lighting, not the model.
  const Bounds b = scene.bounds(0, false);
  bool studio = false;
  for (const Object& o : scene.objects) studio = studio || o.studio;
  if (b.empty())
    std::printf("bounds      empty at frame 0\n");
  else
    std::printf("bounds      %s to %s at frame 0, size %s%s\n", fmt_vec(b.lo).c_str(),
                fmt_vec(b.hi).c_str(), fmt_vec(b.extent()).c_str(),
                studio ? " (the studio look's panels not counted)" : "");

  // A closed or full stdout (`selective info x.json > /dev/full`) must not look like success.
  if (std::fflush(stdout) != 0 || std::ferror(stdout)) {
    std::fprintf(stderr, "selective info: cannot write to standard output\n");
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace sel::app
