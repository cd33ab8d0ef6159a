// Reading glTF 2.0 files (.gltf with its .bin files, .glb, or either with data URIs) into the
// project's scene model. tinygltf (Debian's libtinygltf-dev) parses the file; the mapping below
// (nodes, meshes, materials, cameras, animation) is the project's own and is described in
// docs/scene-format.md ("glTF 2.0"). Every problem is a SceneError "file: message"; nothing the
// file says is trusted before it is range-checked.
#pragma once

#include <string>
#include <vector>

#include "core/scene.h"

namespace sel {

struct GltfCamera {
  std::string name;  // the camera's name, else its node's name, else "camera<i>"
  std::string node_name;
  bool orthographic = false;  // listed so that choosing one can be refused by name
  CameraTrack track;          // world-space pinhole camera per frame (perspective only)
  float aspect = 0.f;         // aspectRatio, 0 when the file gives none
  float fov_deg = 0.f;        // vertical, from yfov
  float znear = 0.f;          // the near plane's distance (zfar is not used)
};

struct GltfModel {
  std::vector<Material> materials;    // Object meshes index into these
  std::vector<Object> objects;        // one per node that instances a mesh
  std::vector<GltfCamera> cameras;    // one per camera a node instances, in the cameras' order
  std::vector<Texture> textures;      // Material texture indices point here
  std::vector<PunctualLight> lights;  // one per node that instances a KHR_lights_punctual light
  int frame_count = 1;                // round(animation duration * fps) + 1
};

// What a KHR_lights_punctual intensity means. The specification's units are photometric: candela
// for point and spot lights, lux for directional ones. Blender's exporter, in its default
// (Standard) lighting mode, writes a lamp of P W as 683 P / (4 pi) cd and a sun of E W/m^2 as
// 683 E lux, and writes emission strengths as they are; its importer divides by the same 683
// lm/W. kPhotometric does the same, so lamps and emissive surfaces agree as they do in Blender.
// kUnitless takes the numbers as W/sr and W/m^2, for files exported in Unitless mode.
enum class GltfLightUnits { kPhotometric, kUnitless };

// The factor a light's colour x intensity is multiplied by to give the tracer's radiant
// intensity (W/sr) or irradiance (W/m^2): 1 / 683 or 1. The one place the conversion lives.
constexpr float kLumensPerWatt = 683.f;
inline float gltf_light_scale(GltfLightUnits units) {
  return units == GltfLightUnits::kPhotometric ? 1.f / kLumensPerWatt : 1.f;
}

struct GltfReadOptions {
  size_t max_triangles = size_t(1) << 27;
  float fps = 24.f;  // animation is sampled at every frame of this rate
  // Decodes the base-colour and emissive textures' images (core/image_io.h's decode_image).
  // Without one, textures are left out with a warning and materials keep their factors.
  ImageDecoder decode_image;
  GltfLightUnits light_units = GltfLightUnits::kPhotometric;
};

// Reads a .gltf or .glb file (chosen by the extension). Warnings (unused texture kinds, skins at
// rest, dropped triangles, ...) are appended as "file: ..." lines.
GltfModel read_gltf(const std::string& path, const GltfReadOptions& options,
                    std::vector<std::string>* warnings);

bool has_gltf_extension(const std::string& path);

}  // namespace sel
