// Scenes built in code for the tracer's analytic tests (no loader involved).
#pragma once

#include <algorithm>
#include <cmath>
#include <string>

#include "core/image.h"
#include "core/scene.h"
#include "core/shapes.h"

namespace sel::test {

inline uint32_t add_material(Scene& s, Material m) {
  s.materials.push_back(std::move(m));
  return uint32_t(s.materials.size() - 1);
}

// Adds quad a-b-c-d (counter-clockwise from the front) to `mesh`.
inline void add_quad(Mesh& mesh, vec3 a, vec3 b, vec3 c, vec3 d, uint32_t material) {
  const uint32_t base = uint32_t(mesh.positions.size());
  mesh.positions.insert(mesh.positions.end(), {a, b, c, d});
  mesh.triangles.push_back({base, base + 1, base + 2});
  mesh.triangles.push_back({base, base + 2, base + 3});
  mesh.material.insert(mesh.material.end(), {material, material});
}

inline Object make_object(std::string name, Mesh mesh) {
  Object o;
  o.name = std::move(name);
  o.mesh = std::move(mesh);
  o.track.keys.push_back({0.f, Transform{}});
  return o;
}

// Axis-aligned box [lo, hi] with faces pointing inwards (seen from inside, counter-clockwise).
inline Mesh inward_box(vec3 lo, vec3 hi, uint32_t material) {
  Mesh m;
  const vec3 p[8] = {{lo.x, lo.y, lo.z}, {hi.x, lo.y, lo.z}, {hi.x, hi.y, lo.z},
                     {lo.x, hi.y, lo.z}, {lo.x, lo.y, hi.z}, {hi.x, lo.y, hi.z},
                     {hi.x, hi.y, hi.z}, {lo.x, hi.y, hi.z}};
  add_quad(m, p[0], p[1], p[2], p[3], material);  // z = lo, normal +z
  add_quad(m, p[5], p[4], p[7], p[6], material);  // z = hi, normal -z
  add_quad(m, p[4], p[0], p[3], p[7], material);  // x = lo, normal +x
  add_quad(m, p[1], p[5], p[6], p[2], material);  // x = hi, normal -x
  add_quad(m, p[4], p[5], p[1], p[0], material);  // y = lo, normal +y
  add_quad(m, p[3], p[2], p[6], p[7], material);  // y = hi, normal -y
  return m;
}

// White furnace: a closed diffuse box of albedo `albedo` whose every surface emits `le`.
// Radiance everywhere is le / (1 - albedo) (truncated: le (1 - albedo^(D+1)) / (1 - albedo)).
inline Scene furnace_scene(float albedo, float le) {
  Scene s;
  s.name = "furnace";
  Material m;
  m.name = "furnace";
  m.type = MaterialType::Plastic;
  m.colour = vec3(albedo);
  m.emission = vec3(le);
  m.two_sided = true;
  const uint32_t mat = add_material(s, m);
  s.objects.push_back(make_object("box", inward_box(vec3(-1.f), vec3(1.f), mat)));
  s.camera.keys.push_back(
      {0.f, Camera{vec3(0.2f, -0.1f, 0.3f), vec3(0.5f, 0.3f, 1.f), vec3(0.f, 1.f, 0.f), 70.f}});
  return s;
}

struct PlaneUnderLight {
  Scene scene;
  float albedo;
  float light_half;  // light is the square |x|,|z| <= light_half at height h
  float light_height;
  float radiance;
};

// A diffuse floor (y = 0) under a small square emitter facing down, everything scaled by `scale`.
// The camera looks down at the floor from the side, so the light itself is out of view.
inline PlaneUnderLight plane_under_light(float scale) {
  PlaneUnderLight p;
  p.albedo = 0.6f;
  p.light_half = 0.1f * scale;
  p.light_height = 1.f * scale;
  p.radiance = 5.f;
  Scene& s = p.scene;
  s.name = "plane";
  Material floor;
  floor.name = "floor";
  floor.colour = vec3(p.albedo);
  Material lamp;
  lamp.name = "lamp";
  lamp.type = MaterialType::Light;
  lamp.emission = vec3(p.radiance);
  const uint32_t fm = add_material(s, floor), lm = add_material(s, lamp);
  const float f = 4.f * scale, a = p.light_half, h = p.light_height;
  Mesh plane;
  add_quad(plane, {-f, 0, -f}, {-f, 0, f}, {f, 0, f}, {f, 0, -f}, fm);  // normal +y
  Mesh light;
  add_quad(light, {-a, h, -a}, {a, h, -a}, {a, h, a}, {-a, h, a}, lm);  // normal -y
  s.objects.push_back(make_object("floor", std::move(plane)));
  s.objects.push_back(make_object("light", std::move(light)));
  s.camera.keys.push_back({0.f, Camera{vec3(0.f, 0.6f, -1.2f) * scale, vec3(0.f, 0.f, 0.f),
                                       vec3(0.f, 1.f, 0.f), 30.f}});
  return p;
}

// Radiance leaving a diffuse floor point (px, 0, pz) under the light, from the point-to-
// rectangle form factor of a parallel rectangle (sum of four corner rectangles).
inline double corner_form_factor(double a, double b, double h) {
  const double x = a / h, y = b / h;
  const double sx = std::sqrt(1 + x * x), sy = std::sqrt(1 + y * y);
  return (x / sx * std::atan(y / sx) + y / sy * std::atan(x / sy)) / (2 * M_PI);
}

inline double signed_corner(double u, double v, double h) {
  const double s = (u < 0 ? -1 : 1) * (v < 0 ? -1 : 1);
  return s * corner_form_factor(std::abs(u), std::abs(v), h);
}

inline double floor_radiance(const PlaneUnderLight& p, double px, double pz) {
  const double a = p.light_half, h = p.light_height;
  const double f = signed_corner(a - px, a - pz, h) - signed_corner(-a - px, a - pz, h) -
                   signed_corner(a - px, -a - pz, h) + signed_corner(-a - px, -a - pz, h);
  return p.albedo * p.radiance * f;  // (rho / pi) * E, E = pi L F
}

inline Material plastic(vec3 colour, float specularity = 0.f, float roughness = 0.f) {
  Material m;
  m.name = "plastic";
  m.colour = colour;
  m.specularity = specularity;
  m.roughness = roughness;
  return m;
}

inline Material light(vec3 radiance) {
  Material m;
  m.name = "light";
  m.type = MaterialType::Light;
  m.colour = vec3(0.f);
  m.emission = radiance;
  return m;
}

inline Material glass(float roughness = 0.f, float ior = 1.5f) {
  Material m;
  m.name = "glass";
  m.type = MaterialType::Glass;
  m.colour = vec3(1.f);
  m.roughness = roughness;
  m.ior = ior;
  return m;
}

// Two estimators of one image compared pixel by pixel in channel c: the mean over pixels of
// their difference and its standard error from the differences' spread (pixel means vary with
// the image content as well as with noise, so the difference is what has a known spread).
struct PairedDifference {
  double mean = 0, se = 0;
};
inline PairedDifference paired_difference(const ImageRGB& a, const ImageRGB& b, int c) {
  double s = 0, s2 = 0;
  const int n = int(a.size());
  for (int i = 0; i < n; ++i) {
    const double d = double(a.pixels[size_t(i)][c]) - double(b.pixels[size_t(i)][c]);
    s += d;
    s2 += d * d;
  }
  PairedDifference r;
  r.mean = s / n;
  r.se = std::sqrt((s2 / n - r.mean * r.mean) / (n - 1));
  return r;
}

inline Mesh transformed(Mesh m, float scale, vec3 offset) {
  for (vec3& p : m.positions) p = p * scale + offset;
  return m;
}

// A small room: floor, back wall, a box that casts a shadow, a glossy sphere and a ceiling
// light, every position multiplied by `scale` and moved by `offset` (emission is radiance, so
// the image does not depend on either).
inline Scene stress_room(float scale, vec3 offset) {
  Scene s;
  s.name = "stress";
  const uint32_t white = add_material(s, plastic(vec3(0.7f)));
  const uint32_t red = add_material(s, plastic(vec3(0.7f, 0.2f, 0.1f), 0.3f, 0.2f));
  const uint32_t lamp = add_material(s, light(vec3(8.f)));
  Mesh room;
  add_quad(room, {-2, 0, -2}, {-2, 0, 2}, {2, 0, 2}, {2, 0, -2}, white);  // floor, +y
  add_quad(room, {-2, 0, 2}, {-2, 2, 2}, {2, 2, 2}, {2, 0, 2}, white);    // back wall, -z
  Mesh lamp_mesh;
  add_quad(lamp_mesh, {-0.4f, 1.9f, -0.4f}, {0.4f, 1.9f, -0.4f}, {0.4f, 1.9f, 0.4f},
           {-0.4f, 1.9f, 0.4f}, lamp);  // faces down
  s.objects.push_back(make_object("room", transformed(room, scale, offset)));
  s.objects.push_back(make_object("lamp", transformed(lamp_mesh, scale, offset)));
  s.objects.push_back(make_object(
      "box", transformed(make_box(vec3(0.6f), vec3(-0.5f, 0.3f, 0.5f), white), scale, offset)));
  s.objects.push_back(make_object(
      "ball", transformed(make_sphere(0.35f, vec3(0.7f, 0.35f, 0.f), 24, 12, red), scale, offset)));
  s.camera.keys.push_back({0.f, Camera{vec3(0.f, 1.2f, -3.5f) * scale + offset,
                                       vec3(0.f, 0.6f, 0.5f) * scale + offset,
                                       vec3(0.f, 1.f, 0.f), 50.f}});
  return s;
}

// ---- alpha masks (glTF alphaMode MASK) ----------------------------------------------------------

// An n x n checker of alpha: texel (x, y) opaque (255) where x + y is even, else clear (0); the
// colour is white, nearest filtering, so the mask's edges are the texel edges.
inline Texture alpha_checker(int n) {
  Texture t;
  t.name = "alpha checker";
  t.width = t.height = n;
  t.nearest = true;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x)
      t.rgba.insert(t.rgba.end(), {255, 255, 255, uint8_t((x + y) % 2 == 0 ? 255 : 0)});
  return t;
}

// The checker written out again, independently of Texture: whether uv (glTF's, in [0, 1]) is on
// an opaque texel, and its distance (in uv) to the nearest texel edge or the square's border.
struct CheckerMask {
  int n = 4;
  bool opaque(double u, double v) const {
    const int x = std::min(int(std::floor(u * n)), n - 1),
              y = std::min(int(std::floor(v * n)), n - 1);
    return (x + y) % 2 == 0;
  }
  double edge_distance(double u, double v) const {
    const auto d = [&](double t) {
      const double f = t * n - std::floor(t * n);
      return std::min(f, 1.0 - f) / n;
    };
    return std::min(d(u), d(v));
  }
};

inline Material masked_white(int32_t texture, float cutoff = 0.5f) {
  Material m = plastic(vec3(0.8f));
  m.name = "masked";
  m.colour_texture = texture;
  m.alpha_cutoff = cutoff;
  return m;
}

// Looking along +z from the origin (fov 60): a grey wall at z = 2 behind a quad at z = 1 that
// covers |x|, |y| <= 0.5 with uv = (x + 0.5, 0.5 - y) and the material `quad_material` (object 1;
// the wall is object 0). Animated: the quad gets two equal keys, so the tracer instances it.
inline Scene wall_behind_quad(const Material& quad_material, const Texture& texture,
                              bool animated = false) {
  Scene s;
  s.name = "masked quad";
  s.textures.push_back(texture);
  const uint32_t grey = add_material(s, plastic(vec3(0.5f)));
  const uint32_t q = add_material(s, quad_material);
  Mesh wall, quad;
  add_quad(wall, {4, -4, 2}, {-4, -4, 2}, {-4, 4, 2}, {4, 4, 2}, grey);  // faces -z, the camera
  add_quad(quad, {0.5f, -0.5f, 1}, {-0.5f, -0.5f, 1}, {-0.5f, 0.5f, 1}, {0.5f, 0.5f, 1}, q);
  quad.uvs = {{1, 1}, {0, 1}, {0, 0}, {1, 0}};
  s.objects.push_back(make_object("wall", std::move(wall)));
  s.objects.push_back(make_object("quad", std::move(quad)));
  if (animated) {
    s.objects[1].track.keys.push_back({1.f, Transform{}});
    s.frame_count = 2;
  }
  s.camera.keys = {{0.f, Camera{vec3(0.f), vec3(0.f, 0.f, 1.f), vec3(0.f, 1.f, 0.f), 60.f}}};
  return s;
}

// What the ray from the origin along `dir` (z > 0) hits first in wall_behind_quad with the
// checker mask: 1 the quad, 0 the wall, -1 too close to an edge to say (within `margin` in uv).
inline int wall_behind_quad_expected(const CheckerMask& mask, const vec3& dir, double margin) {
  const double x = double(dir.x) / dir.z, y = double(dir.y) / dir.z;
  if (std::abs(std::abs(x) - 0.5) < margin || std::abs(std::abs(y) - 0.5) < margin) return -1;
  if (std::abs(x) > 0.5 || std::abs(y) > 0.5) return 0;
  const double u = x + 0.5, v = 0.5 - y;
  if (mask.edge_distance(u, v) < margin) return -1;
  return mask.opaque(u, v) ? 1 : 0;
}

// A point light at (0, 4, 0) over a masked square at y = 2 (|x|, |z| <= 0.5, uv = (x + 0.5,
// z + 0.5)) over a grey floor at y = 0; the camera looks straight down from y = 1.5, under the
// square, at |x|, |z| <= 1.2 of the floor. The floor point (X, Z) sees the light through the
// square's point (X / 2, Z / 2).
inline Scene light_through_mask(const Texture& texture, bool animated = false) {
  Scene s;
  s.name = "light through a mask";
  s.textures.push_back(texture);
  const uint32_t grey = add_material(s, plastic(vec3(0.5f)));
  const uint32_t q = add_material(s, masked_white(0));
  Mesh floor, square;
  add_quad(floor, {-3, 0, -3}, {-3, 0, 3}, {3, 0, 3}, {3, 0, -3}, grey);  // +y
  add_quad(square, {-0.5f, 2, -0.5f}, {0.5f, 2, -0.5f}, {0.5f, 2, 0.5f}, {-0.5f, 2, 0.5f}, q);
  square.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  s.objects.push_back(make_object("floor", std::move(floor)));
  s.objects.push_back(make_object("square", std::move(square)));
  if (animated) {
    s.objects[1].track.keys.push_back({1.f, Transform{}});
    s.frame_count = 2;
  }
  PunctualLight l;
  l.name = "bulb";
  l.type = PunctualType::kPoint;
  l.intensity = vec3(8.f);
  Transform t;
  t.translate = vec3(0.f, 4.f, 0.f);
  l.track.keys.push_back({0.f, t});
  s.lights.push_back(l);
  const float fov = 2.f * std::atan(1.2f / 1.5f) * 180.f / kPi;
  s.camera.keys = {{0.f, Camera{vec3(0.f, 1.5f, 0.f), vec3(0.f), vec3(0.f, 0.f, 1.f), fov}}};
  return s;
}

// Whether floor point (X, Z) of light_through_mask is lit: 1 lit, 0 in the square's shadow,
// -1 within `margin` (floor units) of a shadow edge.
inline int light_through_mask_lit(const CheckerMask& mask, double x, double z, double margin) {
  int seen = -2;
  for (int c = 0; c < 4; ++c) {
    const double qx = (x + ((c & 1) ? margin : -margin)) / 2,
                 qz = (z + ((c & 2) ? margin : -margin)) / 2;
    const bool inside = std::abs(qx) < 0.5 && std::abs(qz) < 0.5;
    const int lit = !inside || !mask.opaque(qx + 0.5, qz + 0.5) ? 1 : 0;
    if (seen != -2 && seen != lit) return -1;
    seen = lit;
  }
  return seen;
}

}  // namespace sel::test
