// The scene model shared by every module: materials, meshes, objects with keyframed transforms,
// a keyframed pinhole camera, and the per-frame view (FrameView) that snapshot/ and tracer/ consume.
//
// Conventions
// - Right-handed world. Camera follows OpenGL's look-at: image right = forward x up, so looking
//   along +z with +y up puts +x on the left of the image.
// - Pixel (x, y) covers [x, x+1) x [y, y+1) in raster space, row 0 at the top; its centre is
//   (x + 0.5, y + 0.5). The same mapping is used by every module so buffers line up.
// - Triangles are counter-clockwise seen from their front: the geometric normal is
//   normalize(cross(b - a, c - a)). Emitters emit from the front unless the material is two-sided.
// - Animation time is measured in frames (float); seconds = frame / fps.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/math.h"

namespace sel {

// Materials after Radiance (see README "Materials").
enum class MaterialType : uint8_t { Plastic, Metal, Glass, Mirror, Light };

const char* material_type_name(MaterialType t);

struct Material {
  std::string name;
  MaterialType type = MaterialType::Plastic;
  vec3 colour{0.5f};        // plastic/metal: reflectance; glass: transmission tint; mirror: reflectance
  float specularity = 0.f;  // plastic/metal: fraction of reflection that is specular, [0, 1]
  float roughness = 0.f;    // plastic/metal: microfacet roughness alpha, [0, 1]; 0 = ideal specular
  float ior = 1.5f;         // glass: index of refraction
  vec3 emission{0.f};       // emitted radiance (W sr^-1 m^-2 per channel); any material may emit
  bool two_sided = false;   // emitters: emit from both faces

  bool emissive() const { return emission.r > 0.f || emission.g > 0.f || emission.b > 0.f; }
};

// The reflectances a material's parameters mean, the one definition the tracer's BSDF and the
// snapshot's shading both use: plastic kd = colour (1 - s), ks = s (white); metal ks = colour s;
// mirror ks = colour; glass kt = colour. Colour and specularity clamped to [0, 1].
struct Reflectances {
  vec3 kd{0.f};  // diffuse
  vec3 ks{0.f};  // specular (plastic, metal, mirror)
  vec3 kt{1.f};  // glass transmission tint
};
Reflectances reflectances(const Material& m);

// An indexed triangle mesh in object space. Optional per-vertex shading normals.
struct Mesh {
  std::vector<vec3> positions;
  std::vector<vec3> normals;           // empty, or one per position
  std::vector<glm::uvec3> triangles;   // counter-clockwise from the front
  std::vector<uint32_t> material;      // one index into Scene::materials per triangle

  size_t triangle_count() const { return triangles.size(); }
  bool has_normals() const { return !normals.empty(); }
};

// Scale, then rotate, then translate.
struct Transform {
  vec3 translate{0.f};
  quat rotate{1.f, 0.f, 0.f, 0.f};  // (w, x, y, z)
  vec3 scale{1.f};

  mat4 matrix() const;
  // The translation, rotation and scale of an affine matrix (a mirror becomes a negative x
  // scale). Shear has no place in a Transform and is dropped; `shear`, when given, receives the
  // largest |cosine| between the matrix's normalised axes (0 without shear).
  static Transform from_matrix(const mat4& m, float* shear = nullptr);
};

struct TransformKey {
  float frame = 0.f;
  Transform transform;
};

// Keyframed transform: linear translation and scale, slerp rotation, held constant outside the
// keyed range. One key (or none) means static.
struct TransformTrack {
  std::vector<TransformKey> keys;  // sorted by frame, strictly increasing

  bool animated() const { return keys.size() > 1; }
  Transform at(float frame) const;
};

struct Camera {
  vec3 eye{0.f, 0.f, 0.f};
  vec3 look_at{0.f, 0.f, 1.f};
  vec3 up{0.f, 1.f, 0.f};
  float fov_deg = 45.f;  // vertical field of view
};

struct CameraKey {
  float frame = 0.f;
  Camera camera;
};

// Keyframed camera: eye, look-at, up and fov interpolated linearly.
struct CameraTrack {
  std::vector<CameraKey> keys;  // at least one; sorted by frame, strictly increasing

  bool animated() const { return keys.size() > 1; }
  Camera at(float frame) const;
};

// Orthonormal camera frame with the raster mapping both the rasterizer and the tracer use.
struct CameraBasis {
  vec3 eye;
  vec3 forward;  // unit, towards look-at
  vec3 right;    // unit, image right = forward x up
  vec3 up;       // unit, image up = right x forward
  float tan_half_fov = 1.f;
  float aspect = 1.f;  // width / height
  int width = 1;
  int height = 1;

  CameraBasis() = default;
  CameraBasis(const Camera& c, int width, int height);

  // Unnormalised direction through raster position (px, py), e.g. (x + 0.5, y + 0.5).
  vec3 direction(float px, float py) const {
    const float sx = (2.f * px / float(width) - 1.f) * tan_half_fov * aspect;
    const float sy = (1.f - 2.f * py / float(height)) * tan_half_fov;
    return forward + sx * right + sy * up;
  }
  // Raster position of a world point (valid when view_depth(p) > 0).
  vec2 project(const vec3& p) const;
  // Distance of p along the view axis (OpenGL's linear eye-space depth).
  float view_depth(const vec3& p) const { return glm::dot(p - eye, forward); }
};

struct Object {
  std::string name;
  Mesh mesh;              // object space
  TransformTrack track;   // object -> world
  bool studio = false;    // a panel of the studio look (scene_load.cpp), not from the file

  bool animated() const { return track.animated(); }
};

struct RenderSettings {
  int width = 512;
  int height = 512;
  int spp = 16;
  int max_depth = 8;
};

// Everything a module needs to render frame N and relate it to frame N-1.
struct FrameView {
  int frame = 0;
  float time_s = 0.f;
  Camera camera;
  Camera prev_camera;                  // frame N-1 (equal to camera at frame 0)
  std::vector<mat4> object_to_world;   // per object, frame N
  std::vector<mat4> prev_object_to_world;
};

struct Scene {
  std::string name;         // file stem, used for default output names
  std::string source_path;  // file it was loaded from
  std::vector<Material> materials;
  std::vector<Object> objects;
  CameraTrack camera;
  int frame_count = 1;
  float fps = 24.f;
  vec3 background{0.f};  // radiance of rays that leave the scene
  RenderSettings settings;

  size_t triangle_count() const;
  size_t emissive_triangle_count() const;
  bool animated() const;  // camera or any object moves
  Bounds bounds(int frame) const;  // world-space bounds at a frame
  FrameView frame_view(int frame) const;
};

}  // namespace sel
