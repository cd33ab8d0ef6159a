// The scene model shared by every module: materials, meshes, objects with keyframed transforms,
// a keyframed pinhole camera, and the per-frame view (FrameView) that snapshot/ and tracer/
// consume.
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

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "core/math.h"
#include "core/texture.h"

namespace sel {

// Materials after Radiance (see docs/scenes.md "Materials").
enum class MaterialType : uint8_t { Plastic, Metal, Glass, Mirror, Light };

const char* material_type_name(MaterialType t);

struct Material {
  std::string name;
  MaterialType type = MaterialType::Plastic;
  vec3 colour{0.5f};  // plastic/metal: reflectance; glass: transmission tint; mirror: reflectance
  float specularity = 0.f;  // plastic/metal: fraction of reflection that is specular, [0, 1]
  float roughness = 0.f;    // plastic/metal/glass: microfacet roughness alpha, [0, 1]; 0 = ideal
  float ior = 1.5f;         // glass: index of refraction
  vec3 emission{0.f};       // emitted radiance (W sr^-1 m^-2 per channel); any material may emit
  bool two_sided = false;   // emitters: emit from both faces
  // Index into Scene::textures, or -1. The texture's linear colour multiplies `colour` (the
  // reflectances of reflectances() scale with it) or `emission`, at the mesh's uv.
  int32_t colour_texture = -1;
  int32_t emission_texture = -1;
  // glTF's alphaMode MASK: a surface point whose alpha (`alpha` x the colour texture's alpha)
  // is below the cutoff is not there, for every ray and every pass. < 0: opaque, alpha unused.
  // A path tracer has no use for blending, so BLEND arrives here as MASK at 0.5 (gltf_load).
  float alpha_cutoff = -1.f;
  float alpha = 1.f;  // the base colour factor's alpha, [0, 1]
  // glTF's alphaMode BLEND: alpha (x the colour texture's) is the surface's coverage. The tracer
  // lets a ray through with probability 1 - alpha, decided per ray, which is unbiased
  // transparency; the snapshot cuts it as MASK at alpha_cutoff (0.5).
  bool alpha_blend = false;

  // glTF's metallic-roughness model, on plastic (its dielectric). `metallic` is the share of
  // metal in the blend: kd = colour (1 - s)(1 - metallic), ks = s (1 - metallic) + colour
  // metallic (reflectances()). `transmission` is the share of the dielectric rest that is glass
  // of `ior` and `roughness`, tinted by colour: the tracer makes a hit glass with probability
  // (1 - metallic) transmission, which renders the blend without bias. Both 0 for Radiance's
  // materials, which leaves them as they were.
  float metallic = 0.f;
  float transmission = 0.f;
  // Maps of linear data (Texture::linear), -1 for none, read per hit by the tracer at the
  // colour texture's uv (one uv set per material). Metallic-roughness: blue multiplies
  // `metallic`, green the perceptual roughness sqrt(roughness). Transmission: red multiplies
  // `transmission`. Normal: a tangent-space normal (x, y scaled by normal_scale) in the frame of
  // the mesh's tangents. The preview and meshes without uvs use the maps' means.
  int32_t metal_rough_texture = -1;
  int32_t transmission_texture = -1;
  int32_t normal_texture = -1;
  float normal_scale = 1.f;

  bool emissive() const { return emission.r > 0.f || emission.g > 0.f || emission.b > 0.f; }
  bool masked() const { return alpha_cutoff >= 0.f; }
  // The glTF blend is in use (a metallic share, transmission or a data map): the tracer then
  // works out the material per hit.
  bool blended() const {
    return metallic > 0.f || transmission > 0.f || metal_rough_texture >= 0 ||
           transmission_texture >= 0 || normal_texture >= 0;
  }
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

// The texture a material's index names in `textures`: null for -1, an index out of range or an
// empty image (which would otherwise turn the material black). The one rule for every module.
const Texture* material_texture(const std::vector<Texture>& textures, int32_t index);
// `m` as one of Radiance's materials, for code that needs a single type (the preview): the
// data maps' means folded into metallic, roughness and transmission, and glass when the glass
// share (1 - metallic) transmission is at least a half (then with the tint and no metal),
// metal when metallic is (its colour the specular reflectance), else plastic with its metallic
// share below a half. The
// colour and emission textures stay. Each call scans the data maps: call it once per scene.
Material single_material(const std::vector<Texture>& textures, const Material& m);
// single_material with its textures' mean colours folded into colour and emission as well:
// what it reflects and emits on average over its surface, the stand-in where a mesh has no uvs
// (and for the preview's ambient term and light groups). Call it once per scene.
Material mean_material(const std::vector<Texture>& textures, const Material& m);
// `m` with its colour and emission textures' means folded in (mean_material's last step, for a
// caller that has single_material's result already).
Material with_texture_means(const std::vector<Texture>& textures, Material m);

// An indexed triangle mesh in object space. Optional per-vertex shading normals.
struct Mesh {
  std::vector<vec3> positions;
  std::vector<vec3> normals;          // empty, or one per position
  std::vector<vec2> uvs;              // empty, or one per position (glTF convention, texture.h)
  // Empty, or one per position (with normals and uvs): the tangent along increasing u, and in
  // w the handedness, bitangent = w cross(normal, tangent), which points along decreasing v
  // (glTF's, and MikkTSpace's, convention). Normal maps are read in this frame.
  std::vector<glm::vec4> tangents;
  std::vector<glm::uvec3> triangles;  // counter-clockwise from the front
  std::vector<uint32_t> material;     // one index into Scene::materials per triangle

  size_t triangle_count() const { return triangles.size(); }
  bool has_normals() const { return !normals.empty(); }
  bool has_uvs() const { return !uvs.empty(); }
  bool has_tangents() const { return !tangents.empty(); }
};

// Per-vertex tangents for a mesh with normals and uvs, as MikkTSpace builds them for a mesh
// whose uv seams already split its vertices (glTF's): each face's tangent and bitangent from
// its uv gradients, normalised, summed at its corners weighted by the corner's angle, then made
// orthogonal to the vertex normal. A corner whose uvs have no area gets a tangent from the
// normal alone. Leaves `tangents` empty when the mesh has no normals or uvs.
void compute_tangents(Mesh* mesh);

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
  // Nothing nearer than this, along the view axis, is seen (glTF's znear); 0: no near plane.
  float znear = 0.f;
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
  float znear = 0.f;   // Camera::znear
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
  Mesh mesh;             // object space
  TransformTrack track;  // object -> world
  bool studio = false;   // a panel of the studio look (scene_load.cpp), not from the file

  bool animated() const { return track.animated(); }
};

// A light with no area (KHR_lights_punctual): it sits at its transform's origin and shines
// along the transform's -z axis (spot and directional). Units are the scene's radiometric ones,
// which for glTF are its photometric numbers taken as they are (docs/scenes.md, "Your own scenes").
enum class PunctualType : uint8_t { kPoint, kSpot, kDirectional };

const char* punctual_type_name(PunctualType t);

struct PunctualLight {
  std::string name;
  PunctualType type = PunctualType::kPoint;
  // Point and spot: radiant intensity on the axis, W/sr per channel (radiance times m^2).
  // Directional: irradiance on a surface facing the light, W/m^2 per channel.
  vec3 intensity{1.f};
  float inner_cone = 0.f;        // spot: radians from the axis where the falloff starts
  float outer_cone = kPi / 4.f;  // spot: radians from the axis where it reaches zero
  TransformTrack track;          // light -> world (scale is ignored)

  bool animated() const { return track.animated(); }
};

// A spot's cone as Blender (Cycles 3.4) shapes it, measured there: the cosine to the axis times
// smoothstep(0, 1, (cos - cos_outer) / (cos_full - cos_outer)), 0 outside the outer cone.
// cos_full - cos_outer is Blender's spot_smooth, (1 - cos_outer) blend, with blend = 1 - inner
// / outer, as Blender's glTF importer turns glTF's cones into its blend (frame_view computes
// cos_full). glTF recommends t^2 over the cosines between its cones, but leaves the curve to the
// renderer: files come from Blender, and should look as they did there (docs/scenes.md).
// A cos_outer below -1 marks a light without a cone: 1 everywhere.
inline float spot_falloff(float cos_angle, float cos_full, float cos_outer) {
  const float span = cos_full - cos_outer;
  const float t =
      span > 1e-6f ? (cos_angle - cos_outer) / span : (cos_angle >= cos_outer ? 1.f : 0.f);
  const float c = t < 0.f ? 0.f : (t > 1.f ? 1.f : t);
  const float cone = c * c * (3.f - 2.f * c) * cos_angle;
  return cos_outer < -1.5f ? 1.f : cone;
}

// The cosine where a spot of these cone half-angles (radians) reaches its full intensity.
inline float spot_cos_full(float inner, float outer) {
  const float cos_outer = std::cos(outer);
  const float blend = outer > 0.f ? 1.f - std::clamp(inner / outer, 0.f, 1.f) : 0.f;
  return cos_outer + (1.f - cos_outer) * blend;
}

// A punctual light placed for one frame, in world space.
struct PunctualLightView {
  PunctualType type = PunctualType::kPoint;
  vec3 position{0.f};
  vec3 direction{0.f, 0.f, -1.f};  // unit, the way the light travels (spot axis, sun rays)
  vec3 intensity{0.f};
  float cos_inner = 1.f;  // spot: spot_cos_full of its cones (spot_falloff's cos_full)
  float cos_outer = 0.f;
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
  Camera prev_camera;                 // frame N-1 (equal to camera at frame 0)
  std::vector<mat4> object_to_world;  // per object, frame N
  std::vector<mat4> prev_object_to_world;
  std::vector<PunctualLightView> lights;  // per Scene::lights, frame N
};

struct Scene {
  std::string name;         // file stem, used for default output names
  std::string source_path;  // file it was loaded from
  std::vector<Material> materials;
  std::vector<Object> objects;
  std::vector<Texture> textures;      // Material::colour_texture and emission_texture index these
  std::vector<PunctualLight> lights;  // lights without area, besides the emissive triangles
  CameraTrack camera;
  // The cameras the file offers (glTF; --camera NAME picks one), and the one in use (empty when
  // the scene has only its own).
  std::vector<std::string> camera_choices;
  std::string camera_name;
  int frame_count = 1;
  float fps = 24.f;
  vec3 background{0.f};  // radiance of rays that leave the scene
  RenderSettings settings;

  size_t triangle_count() const;
  size_t emissive_triangle_count() const;
  bool has_lights() const { return emissive_triangle_count() > 0 || !lights.empty(); }
  bool animated() const;           // camera or any object moves
  // World-space bounds at a frame; without the studio look's panels when with_studio is false
  // (the geometry the file brought, as `info` reports it).
  Bounds bounds(int frame, bool with_studio = true) const;
  // The power its emissive triangles send out at a frame: pi x area x the luminance of the
  // emission (its texture's mean folded in) per emitting side. One number for how much light
  // the emitters bring (info prints it; the studio look's rule weighs it).
  double emitted_power(int frame) const;
  FrameView frame_view(int frame) const;
};

}  // namespace sel
