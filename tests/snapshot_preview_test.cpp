// The shaded preview on scenes whose answer is known in closed form, and the work it skips.
#include <gtest/gtest.h>

#include <cmath>

#include "core/shapes.h"
#include "snapshot/preview_lights.h"
#include "snapshot/snapshot.h"
#include "tracer_test_scenes.h"

namespace sel {
namespace {

constexpr int kW = 96, kH = 72;

// World position of pixel i from the depth buffer.
vec3 pixel_position(const SnapshotBuffers& b, const Camera& c, size_t i) {
  const CameraBasis basis(c, b.width, b.height);
  const vec3 d = basis.direction(float(i % size_t(b.width)) + 0.5f,
                                 float(i / size_t(b.width)) + 0.5f);
  return basis.eye + d * (b.depth[i] / glm::dot(d, basis.forward));
}

// Form factor from a point to a rectangle [0, X] x [0, Y] (in units of the height) parallel to
// it with a corner straight above (Howell's catalogue, configuration B-3), odd in X and Y so
// rectangles anywhere are sums of four of them.
double corner_factor(double x, double y) {
  if (x == 0 || y == 0) return 0;
  const double s = std::copysign(1.0, x) * std::copysign(1.0, y);
  x = std::abs(x), y = std::abs(y);
  const double a = std::sqrt(1 + x * x), b = std::sqrt(1 + y * y);
  return s / (2 * M_PI) * (x / a * std::atan(y / a) + y / b * std::atan(x / b));
}

// Exact irradiance on the floor at (x, 0, z) from plane_under_light's square emitter.
double exact_irradiance(const test::PlaneUnderLight& p, double x, double z) {
  const double h = p.light_height, a = p.light_half;
  const double x1 = (-a - x) / h, x2 = (a - x) / h, y1 = (-a - z) / h, y2 = (a - z) / h;
  const double f = corner_factor(x2, y2) - corner_factor(x1, y2) - corner_factor(x2, y1) +
                   corner_factor(x1, y1);
  return M_PI * p.radiance * f;
}

// Every pixel shaded: the closed forms below hold per pixel, not for the fill between pixels
// (HalfSizeShading checks that separately).
SnapshotOptions exact() {
  SnapshotOptions o;
  o.shading_step = 1;
  return o;
}

SnapshotOptions no_ambient() {
  SnapshotOptions o = exact();
  o.ambient_scale = 0.f;
  return o;
}

// A diffuse floor under a small square light: albedo / pi times the exact irradiance, within
// the 1 % the light's point approximation costs at this size (0.2 of its height), on every
// floor pixel: shadow-map acne or a wrong position would show as dark or shifted pixels.
TEST(SnapshotPreview, DiffuseFloorMatchesTheExactIrradiance) {
  const test::PlaneUnderLight p = test::plane_under_light(1.f);
  Snapshot snap(p.scene, no_ambient());
  const FrameView view = p.scene.frame_view(0);
  const SnapshotBuffers b = snap.render(view, kW, kH);
  ASSERT_EQ(b.colour.size(), size_t(kW * kH));
  size_t floor_pixels = 0;
  double worst = 0;
  for (size_t i = 0; i < b.colour.size(); ++i) {
    if (b.object_id[i] != 1) continue;
    ++floor_pixels;
    const vec3 q = pixel_position(b, view.camera, i);
    const double expected = p.albedo / M_PI * exact_irradiance(p, q.x, q.z);
    worst = std::max(worst, std::abs(double(b.colour[i].g) / expected - 1.0));
  }
  EXPECT_GT(floor_pixels, size_t(kW * kH / 2));
  EXPECT_LT(worst, 0.015);
}

// The floor and its light tilted together by 25 degrees in frame 1, after a frame 0 level:
// in the floor's own frame the closed form still holds, on every pixel, so the normals the
// shading uses must follow the object's transform from frame to frame (the deferred pass keeps
// world-space face normals, remade when a transform changes).
TEST(SnapshotPreview, TiltedFloorFollowsItsTransform) {
  test::PlaneUnderLight p = test::plane_under_light(1.f);
  Transform tilt;
  tilt.rotate = glm::angleAxis(glm::radians(25.f), vec3(1.f, 0.f, 0.f));
  for (Object& o : p.scene.objects) {
    o.track.keys.push_back({0.f, Transform{}});
    o.track.keys.push_back({1.f, tilt});
  }
  p.scene.frame_count = 2;
  Snapshot snap(p.scene, no_ambient());
  SnapshotBuffers b;
  snap.render(p.scene.frame_view(0), kW, kH, &b);
  const FrameView view = p.scene.frame_view(1);
  snap.render(view, kW, kH, &b);
  const mat4 to_floor = glm::inverse(view.object_to_world[0]);
  size_t floor_pixels = 0;
  double worst = 0;
  for (size_t i = 0; i < b.colour.size(); ++i) {
    if (b.object_id[i] != 1) continue;
    ++floor_pixels;
    const vec3 q = vec3(to_floor * glm::vec4(pixel_position(b, view.camera, i), 1.f));
    const double expected = p.albedo / M_PI * exact_irradiance(p, q.x, q.z);
    worst = std::max(worst, std::abs(double(b.colour[i].g) / expected - 1.0));
  }
  EXPECT_GT(floor_pixels, size_t(kW * kH / 3));
  EXPECT_LT(worst, 0.015);
}

// The floor with mesh normals tilted by 20 degrees (every vertex the same): the preview's
// point-light model then scales each pixel by cos(tilted normal, light) / cos(floor normal,
// light), the light's centre seen from the pixel. Checks that the G-buffer carries the mesh
// normal (octahedral, 2 x 16 bits) to the deferred pass, and that a mesh without normals in
// the same frame keeps its geometric one.
TEST(SnapshotPreview, MeshNormalsReachTheShading) {
  const test::PlaneUnderLight flat = test::plane_under_light(1.f);
  test::PlaneUnderLight tilted = test::plane_under_light(1.f);
  // Towards the camera, so that the viewer stays on the shading normal's front side.
  const vec3 n(0.f, std::cos(glm::radians(20.f)), -std::sin(glm::radians(20.f)));
  Mesh& floor = tilted.scene.objects[0].mesh;
  floor.normals.assign(floor.positions.size(), n);
  Snapshot a(flat.scene, no_ambient()), b(tilted.scene, no_ambient());
  const FrameView view = flat.scene.frame_view(0);
  const SnapshotBuffers fa = a.render(view, kW, kH), fb = b.render(view, kW, kH);
  const vec3 light(0.f, flat.light_height, 0.f);
  size_t checked = 0;
  double worst = 0;
  for (size_t i = 0; i < fa.colour.size(); ++i) {
    if (fa.object_id[i] != 1) continue;
    const vec3 q = pixel_position(fa, view.camera, i);
    const vec3 wi = glm::normalize(light - q);
    const double cos_tilted = glm::dot(n, wi), cos_flat = wi.y;
    if (cos_tilted < 0.2 || glm::dot(n, view.camera.eye - q) <= 0.f) continue;
    ++checked;
    worst = std::max(worst, std::abs(double(fb.colour[i].g) / (fa.colour[i].g * cos_tilted / cos_flat) - 1.0));
  }
  EXPECT_GT(checked, size_t(kW * kH / 3));
  EXPECT_LT(worst, 0.01);
  // The lamp (no normals) looks the same in both.
  for (size_t i = 0; i < fa.colour.size(); ++i) {
    if (fa.object_id[i] == 2) {
      EXPECT_EQ(fa.colour[i], fb.colour[i]) << i;
    }
  }
}

// The same floor with the ambient term: everything brighter by albedo times the ambient
// radiance of preview_lights.h, computed here from its formula.
TEST(SnapshotPreview, AmbientTermFollowsTheClosedRoomFormula) {
  const test::PlaneUnderLight p = test::plane_under_light(1.f);
  const FrameView view = p.scene.frame_view(0);
  Snapshot dark(p.scene, no_ambient()), lit(p.scene, exact());
  const SnapshotBuffers a = dark.render(view, kW, kH), b = lit.render(view, kW, kH);
  const double light_area = 4.0 * p.light_half * p.light_half;
  const double floor_area = 64.0, total = floor_area + light_area;
  const double power = light_area * M_PI * p.radiance;
  const double rho = p.albedo * floor_area / total;
  const double ambient = power * rho / ((1 - rho) * total) / M_PI;
  EXPECT_NEAR(LightModel(p.scene, 1.f, 0.01f).ambient().g, ambient, 1e-4 * ambient);
  for (size_t i = 0; i < a.colour.size(); i += 7) {
    if (a.object_id[i] != 1) continue;
    EXPECT_NEAR(b.colour[i].g - a.colour[i].g, p.albedo * ambient, 1e-3 * ambient) << i;
  }
}

// The same balance with the floor's colour and the light's emission from textures: the ambient
// term counts their mean colours (a white factor alone would count the floor as reflecting
// everything).
TEST(SnapshotPreview, AmbientTermCountsTexturesByTheirMeanColour) {
  test::PlaneUnderLight p = test::plane_under_light(1.f);
  Texture floor_tex;  // two texels, linear means 0.2 and 0.6 -> 0.4 (codes from the sRGB table)
  floor_tex.width = 2;
  floor_tex.height = 1;
  const float* lut = srgb8_to_linear_table();
  const auto code = [&](float linear) {
    int best = 0;
    for (int c = 0; c < 256; ++c)
      if (std::abs(lut[c] - linear) < std::abs(lut[best] - linear)) best = c;
    return uint8_t(best);
  };
  const uint8_t lo = code(0.2f), hi = code(0.6f);
  floor_tex.rgba = {lo, lo, lo, 255, hi, hi, hi, 255};
  Texture light_tex = floor_tex;
  p.scene.textures = {floor_tex, light_tex};
  const float floor_mean = 0.5f * (lut[lo] + lut[hi]);
  // A white diffuse floor times the texture, and the light's emission times the same texture.
  Material& floor = p.scene.materials[0];
  floor.colour = vec3(1.f);
  floor.colour_texture = 0;
  Material& lamp = p.scene.materials[1];
  lamp.emission_texture = 1;
  const double light_area = 4.0 * p.light_half * p.light_half;
  const double floor_area = 64.0, total = floor_area + light_area;
  const double power = light_area * M_PI * p.radiance * floor_mean;
  ASSERT_EQ(floor.specularity, 0.f);
  const double rho = double(floor_mean) * floor_area / total;
  const double ambient = power * rho / ((1 - rho) * total) / M_PI;
  EXPECT_NEAR(LightModel(p.scene, 1.f, 0.01f).ambient().g, ambient, 1e-4 * ambient);
}

// plane_under_light with a small opaque square halfway up, centred under the light.
test::PlaneUnderLight floor_with_blocker() {
  test::PlaneUnderLight p = test::plane_under_light(1.f);
  Material grey;
  grey.name = "grey";
  const uint32_t g = test::add_material(p.scene, grey);
  Mesh blocker;
  test::add_quad(blocker, {-0.05f, 0.5f, -0.05f}, {-0.05f, 0.5f, 0.05f}, {0.05f, 0.5f, 0.05f},
                 {0.05f, 0.5f, -0.05f}, g);
  p.scene.objects.push_back(test::make_object("blocker", std::move(blocker)));
  return p;
}

// The floor straight below the blocker is in the point light's umbra, a floor point well away
// from it is not.
TEST(SnapshotPreview, BlockerCastsAShadow) {
  test::PlaneUnderLight p = floor_with_blocker();
  Snapshot snap(p.scene, no_ambient());
  const FrameView view = p.scene.frame_view(0);
  const SnapshotBuffers b = snap.render(view, kW, kH);
  size_t in_umbra = 0, lit = 0;
  for (size_t i = 0; i < b.colour.size(); ++i) {
    if (b.object_id[i] != 1) continue;
    const vec3 q = pixel_position(b, view.camera, i);
    const double r = std::max(std::abs(q.x), std::abs(q.z));
    // The umbra of a point light at height 1 is the square |x|, |z| <= 0.1; stay a filter
    // width inside it and well outside.
    if (r < 0.07) {
      ++in_umbra;
      EXPECT_LT(b.colour[i].g, 1e-4f) << "at " << q.x << ", " << q.z;
    } else if (r > 0.2 && r < 0.8) {
      ++lit;
      EXPECT_NEAR(b.colour[i].g, p.albedo / M_PI * exact_irradiance(p, q.x, q.z),
                  0.015 * p.albedo / M_PI * exact_irradiance(p, q.x, q.z));
    }
  }
  EXPECT_GT(in_umbra, 4u);
  EXPECT_GT(lit, 100u);
}

void add_light(Scene& s, const char* name, vec3 centre, float half, bool facing_down, float le) {
  Material lamp;
  lamp.name = name;
  lamp.type = MaterialType::Light;
  lamp.emission = vec3(le);
  const uint32_t m = test::add_material(s, lamp);
  Mesh q;
  const vec3 a = centre + vec3(-half, 0, -half), b = centre + vec3(half, 0, -half),
             c = centre + vec3(half, 0, half), d = centre + vec3(-half, 0, half);
  if (facing_down)
    test::add_quad(q, a, b, c, d, m);
  else
    test::add_quad(q, a, d, c, b, m);
  s.objects.push_back(test::make_object(name, std::move(q)));
}

TEST(SnapshotPreview, NoCubeMapsWithoutGlassOrMirrors) {
  const test::PlaneUnderLight p = test::plane_under_light(1.f);
  Snapshot snap(p.scene);
  SnapshotStats st;
  snap.render(p.scene.frame_view(0), kW, kH, VisibilityMethod::kHistogram, &st);
  EXPECT_EQ(st.environment_maps, 0u);
  EXPECT_EQ(st.environment_triangles, 0u);
  EXPECT_EQ(st.planar_mirrors, 0u);
  EXPECT_EQ(st.lights, 1u);
  EXPECT_EQ(st.shadow_maps, 1u);
  // A one-sided panel facing down lights nothing above it: five faces at most.
  EXPECT_LE(st.shadow_faces, 5u);
  EXPECT_GT(st.shadow_faces, 0u);
}

// A light facing away from everything on screen and one beyond its range get no shadow pass
// and no shading; with K = 1 only one of two useful lights is used.
TEST(SnapshotPreview, LightsThatReachNothingOnScreenAreSkipped) {
  test::PlaneUnderLight p = test::plane_under_light(1.f);
  add_light(p.scene, "facing_up", {2.f, 1.f, 2.f}, 0.1f, false, 5.f);
  add_light(p.scene, "far_away", {0.f, 1e4f, 0.f}, 0.1f, true, 5.f);
  {
    Snapshot snap(p.scene);
    SnapshotStats st;
    snap.render(p.scene.frame_view(0), kW, kH, VisibilityMethod::kHistogram, &st);
    EXPECT_EQ(st.lights, 3u);
    EXPECT_EQ(st.lights_reaching_screen, 1u);
    EXPECT_EQ(st.lights_used, 1u);
    EXPECT_EQ(st.shadow_maps, 1u);
  }
  add_light(p.scene, "second", {1.f, 1.f, 0.f}, 0.1f, true, 1.f);
  SnapshotOptions one;
  one.max_lights = 1;
  Snapshot snap(p.scene, one);
  SnapshotStats st;
  snap.render(p.scene.frame_view(0), kW, kH, VisibilityMethod::kHistogram, &st);
  EXPECT_EQ(st.lights_reaching_screen, 2u);
  EXPECT_EQ(st.lights_used, 1u);
  EXPECT_EQ(st.shadow_maps, 1u);
}

// The most significant light is the one kept.
TEST(SnapshotPreview, SelectLightsRanksByIrradianceOnVisibleObjects) {
  std::vector<PreviewLight> lights(3);
  for (PreviewLight& l : lights) {
    l.area = 0.01f;
    l.radiance = vec3(1.f);
    l.normal = vec3(0, -1, 0);
    l.range = 100.f;
  }
  lights[0].position = vec3(0, 5, 0);   // far above the box
  lights[1].position = vec3(0, 1.5, 0); // just above it: the brightest on it
  lights[2].position = vec3(0, -3, 0);  // below it, facing down: lights nothing there
  Bounds box;
  box.extend(vec3(-1, 0, -1));
  box.extend(vec3(1, 1, 1));
  const std::vector<uint32_t> all = select_lights(lights, {box}, 8);
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0], 1u);
  EXPECT_EQ(all[1], 0u);
  EXPECT_EQ(select_lights(lights, {box}, 1), std::vector<uint32_t>{1u});
}

// An object of `material` at the origin and an emitting wall at z = wall_z facing the origin,
// seen from the camera on the z axis at camera_z: the two reflection tests' scene.
Scene object_and_wall(Material material, Mesh object, float wall_z, vec3 emission,
                      float camera_z, float fov) {
  Scene s;
  s.name = "object_and_wall";
  const uint32_t om = test::add_material(s, std::move(material));
  for (uint32_t& m : object.material) m = om;
  Material wall;
  wall.name = "wall";
  wall.type = MaterialType::Light;
  wall.emission = emission;
  const uint32_t wm = test::add_material(s, wall);
  const float a = 20.f;
  Mesh w;
  if (wall_z < 0.f)
    test::add_quad(w, {-a, -a, wall_z}, {a, -a, wall_z}, {a, a, wall_z}, {-a, a, wall_z}, wm);
  else
    test::add_quad(w, {-a, -a, wall_z}, {-a, a, wall_z}, {a, a, wall_z}, {a, -a, wall_z}, wm);
  s.objects.push_back(test::make_object("object", std::move(object)));
  s.objects.push_back(test::make_object("wall", std::move(w)));
  s.camera.keys.push_back(
      {0.f, Camera{vec3(0, 0, camera_z), vec3(0, 0, 0), vec3(0, 1, 0), fov}});
  return s;
}

// Seen head-on, a planar mirror of reflectance 0.8 shows 0.8 times the emitter behind the
// camera: the mirrored pass (reflected camera, turned-over winding, clip plane) is drawn
// instead of an environment map.
// A planar mirror of reflectance 0.8 facing the camera, an emitting wall behind the camera.
Scene mirror_facing_the_camera() {
  Material mirror;
  mirror.name = "mirror";
  mirror.type = MaterialType::Mirror;
  mirror.colour = vec3(0.8f);
  Mesh m;
  test::add_quad(m, {-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}, 0);  // faces +z
  return object_and_wall(mirror, std::move(m), 3.f, vec3(1.f, 0.5f, 0.25f), 2.f, 30.f);
}

TEST(SnapshotPreview, PlanarMirrorShowsWhatIsInFrontOfIt) {
  const Scene s = mirror_facing_the_camera();
  Snapshot snap(s);
  SnapshotStats st;
  const SnapshotBuffers b = snap.render(s.frame_view(0), kW, kH, VisibilityMethod::kHistogram, &st);
  EXPECT_EQ(st.planar_mirrors, 1u);
  EXPECT_EQ(st.environment_maps, 0u);
  const size_t centre = size_t(kH / 2) * kW + kW / 2;
  ASSERT_EQ(b.object_id[centre], 1u);
  EXPECT_NEAR(b.colour[centre].r, 0.8f, 0.8f * 1e-3f);
  EXPECT_NEAR(b.colour[centre].g, 0.4f, 0.4f * 1e-3f);
  EXPECT_NEAR(b.colour[centre].b, 0.2f, 0.2f * 1e-3f);
}

// The mirrored pass discards a masked object's clear texels too: behind the camera, between it
// and the emitting wall, hangs a green-emitting square (|x|, |y| <= 0.3 at z = 2.5, uv from x
// and y) with a 2x2 alpha checker. Unfolding the reflection, the pixel's ray reaches the plane
// z = 2.5 at (x, y) = d.xy 4.5 / -d.z: there the mirror shows 0.8 times green where the texel
// is opaque and 0.8 times the wall where it is clear.
TEST(SnapshotPreview, PlanarMirrorSeesThroughAMaskedObject) {
  Scene s = mirror_facing_the_camera();
  s.textures.push_back(test::alpha_checker(2));
  Material green;
  green.name = "green";
  green.type = MaterialType::Light;
  green.emission = vec3(0.f, 1.f, 0.f);
  green.two_sided = true;
  green.colour_texture = 0;
  green.alpha_cutoff = 0.5f;
  const uint32_t g = test::add_material(s, green);
  Mesh square;
  const float h = 0.3f;
  test::add_quad(square, {-h, -h, 2.5f}, {h, -h, 2.5f}, {h, h, 2.5f}, {-h, h, 2.5f}, g);
  square.uvs = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};  // u = (x + h) / 2h, v = (h - y) / 2h
  s.objects.push_back(test::make_object("masked square", std::move(square)));
  Snapshot snap(s);
  SnapshotStats st;
  const SnapshotBuffers b = snap.render(s.frame_view(0), kW, kH, VisibilityMethod::kHistogram, &st);
  ASSERT_EQ(st.planar_mirrors, 1u);
  const CameraBasis basis(s.camera.at(0.f), kW, kH);
  const test::CheckerMask mask{2};
  int green_px = 0, wall_px = 0, wrong = 0;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const vec3 d = glm::normalize(basis.direction(float(x) + 0.5f, float(y) + 0.5f));
      const double px = d.x * 4.5 / -d.z, py = d.y * 4.5 / -d.z;
      const double u = (px + h) / (2 * h), v = (h - py) / (2 * h);
      const double margin = 0.05;  // a pixel is 0.02 of the square's uv here
      if (std::abs(u - 0.5) < margin || std::abs(v - 0.5) < margin || std::abs(u) < margin ||
          std::abs(v) < margin || std::abs(u - 1) < margin || std::abs(v - 1) < margin)
        continue;
      const bool on_square = u > 0 && u < 1 && v > 0 && v < 1;
      const bool opaque = on_square && mask.opaque(u, v);
      const vec3 c = b.colour[size_t(y) * kW + size_t(x)];
      const bool ok = opaque ? c.r < 0.01f && std::abs(c.g - 0.8f) < 0.01f
                             : std::abs(c.r - 0.8f) < 0.01f && std::abs(c.g - 0.4f) < 0.01f;
      (opaque ? green_px : wall_px) += on_square;
      if (!ok && ++wrong <= 5)
        ADD_FAILURE() << "pixel (" << x << ", " << y << "): (" << c.r << ", " << c.g
                      << "), expected " << (opaque ? "green" : "the wall");
    }
  EXPECT_EQ(wrong, 0);
  EXPECT_GT(green_px, 50);
  EXPECT_GT(wall_px, 50);
}

// A glass cube in front of an emitting wall, seen head-on: the environment map (centred on the
// cube, which it leaves out) gives the wall through the cube, times (1 - F) and the tint, with
// F = ((1.5 - 1) / (1.5 + 1))^2 = 0.04 at normal incidence.
TEST(SnapshotPreview, GlassShowsTheEnvironmentThroughIt) {
  Material glass;
  glass.name = "glass";
  glass.type = MaterialType::Glass;
  glass.colour = vec3(0.9f, 0.8f, 0.7f);
  const Scene s = object_and_wall(glass, make_box(vec3(1.f)), -3.f, vec3(2.f), 3.f, 20.f);
  Snapshot snap(s);
  SnapshotStats st;
  const SnapshotBuffers b = snap.render(s.frame_view(0), kW, kH, VisibilityMethod::kHistogram, &st);
  EXPECT_EQ(st.environment_maps, 1u);
  EXPECT_EQ(st.planar_mirrors, 0u);
  const size_t centre = size_t(kH / 2) * kW + kW / 2;
  ASSERT_EQ(b.object_id[centre], 1u);
  const vec3 expected = 0.96f * glass.colour * 2.f;
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(b.colour[centre][c], expected[c], 0.01f * expected[c]);
}

// Shading one pixel in four: those pixels are the full shading's to the last bit; the others,
// filled from them, are within 1.5 % on 99 % of the floor (the fill is linear, the far floor's
// light is not: up to 3 % at the image's top row, where the fill can only copy) and within 5 %
// everywhere. (Across a hard shadow edge the fill blends lit and shadowed neighbours: the edge
// is a pixel softer than in the full shading.)
TEST(SnapshotPreview, HalfSizeShadingFillsSmoothLightClosely) {
  const test::PlaneUnderLight p = test::plane_under_light(1.f);
  const int w = 192, h = 144;
  SnapshotOptions half_size;
  half_size.shading_step = 2;
  Snapshot full(p.scene, exact()), quarter(p.scene, half_size);
  const FrameView view = p.scene.frame_view(0);
  SnapshotStats sf, sq;
  const SnapshotBuffers a = full.render(view, w, h, VisibilityMethod::kHistogram, &sf);
  const SnapshotBuffers b = quarter.render(view, w, h, VisibilityMethod::kHistogram, &sq);
  EXPECT_EQ(sf.pixels_shaded, uint64_t(w * h));
  EXPECT_LT(sq.pixels_shaded, uint64_t(w * h / 3));
  size_t filled = 0, close = 0;
  for (size_t i = 0; i < a.colour.size(); ++i) {
    const size_t x = i % w, y = i / w;
    // GL's rows run bottom-up: the shaded pixels are even in x and in GL's row h - 1 - y.
    if (x % 2 == 0 && (h - 1 - y) % 2 == 0) {
      EXPECT_EQ(b.colour[i], a.colour[i]) << x << ", " << y;
    } else if (a.object_id[i] == 1) {
      const float error = std::abs(b.colour[i].g / a.colour[i].g - 1.f);
      EXPECT_LT(error, 0.05f) << x << ", " << y;
      ++filled;
      close += error < 0.015f;
    }
  }
  EXPECT_GT(double(close), 0.99 * double(filled));
}

// One-pixel-wide strips a pixel apart, so that one of them falls on the columns the half-size
// shading skips: their pixels, with no shaded pixel of their own object next to them, are
// shaded by the fix-up pass rather than filled with the floor's colour.
TEST(SnapshotPreview, HalfSizeShadingShadesThinFeaturesItself) {
  test::PlaneUnderLight p = test::plane_under_light(1.f);
  Material strip;
  strip.name = "strip";
  strip.type = MaterialType::Light;
  strip.emission = vec3(3.f, 0.f, 0.f);
  strip.two_sided = true;
  const uint32_t sm = test::add_material(p.scene, strip);
  const float half = 0.0018f;  // about half a pixel at 192x144 and this distance
  for (float x : {0.f, 2.f * half}) {
    Mesh m;
    test::add_quad(m, {x - half, 0.f, -0.3f}, {x + half, 0.f, -0.3f}, {x + half, 0.3f, -0.3f},
                   {x - half, 0.3f, -0.3f}, sm);
    p.scene.objects.push_back(test::make_object("strip", std::move(m)));
  }
  SnapshotOptions half_size;
  half_size.shading_step = 2;
  Snapshot snap(p.scene, half_size);
  SnapshotStats st;
  const int w = 192, h = 144;
  const SnapshotBuffers b = snap.render(p.scene.frame_view(0), w, h, VisibilityMethod::kHistogram, &st);
  EXPECT_GT(st.pixels_shaded, uint64_t(w * h / 4));
  size_t strip_pixels = 0;
  for (size_t i = 0; i < b.colour.size(); ++i) {
    if (b.object_id[i] < 3) continue;
    ++strip_pixels;
    EXPECT_EQ(b.colour[i], vec3(3.f, 0.f, 0.f)) << i % w << ", " << i / w;
  }
  EXPECT_GT(strip_pixels, 20u);
}

// A floor, a blocker and a camera that moves: the scene with its objects still.
test::PlaneUnderLight moving_camera_scene() {
  test::PlaneUnderLight p = floor_with_blocker();
  Camera c = p.scene.camera.keys[0].camera;
  c.eye = vec3(1.2f, 0.8f, 0.3f);
  p.scene.camera.keys.push_back({3.f, c});
  p.scene.frame_count = 4;
  return p;
}

// Shadow faces kept from earlier frames give the same frame, to the bit, as faces made for it.
TEST(SnapshotPreview, KeptShadowFacesGiveTheSameFrame) {
  const test::PlaneUnderLight p = moving_camera_scene();
  Snapshot kept(p.scene);
  SnapshotStats st;
  SnapshotBuffers b;
  for (int f = 0; f < 4; ++f) kept.render(p.scene.frame_view(f), kW, kH, &b, VisibilityMethod::kHistogram, &st);
  EXPECT_GT(st.shadow_faces_reused, 0u);
  EXPECT_EQ(st.shadow_faces, 0u);  // the light's five faces were made by earlier frames
  SnapshotOptions fresh_options;
  fresh_options.reuse_shadow_maps = false;
  Snapshot fresh(p.scene, fresh_options);
  SnapshotStats fs;
  const SnapshotBuffers a =
      fresh.render(p.scene.frame_view(3), kW, kH, VisibilityMethod::kHistogram, &fs);
  EXPECT_EQ(fs.shadow_faces_reused, 0u);
  EXPECT_GT(fs.shadow_faces, 0u);
  EXPECT_EQ(a.colour, b.colour);
}

// When an object moves, its shadows move: nothing is kept.
TEST(SnapshotPreview, NoShadowFacesKeptWhenObjectsMove) {
  test::PlaneUnderLight p = moving_camera_scene();
  Transform moved;
  moved.translate = vec3(0.2f, 0.f, 0.f);
  p.scene.objects.back().track.keys.push_back({3.f, moved});
  Snapshot snap(p.scene);
  SnapshotStats st;
  SnapshotBuffers b;
  for (int f = 0; f < 3; ++f) {
    snap.render(p.scene.frame_view(f), kW, kH, &b, VisibilityMethod::kHistogram, &st);
    EXPECT_EQ(st.shadow_faces_reused, 0u);
    EXPECT_GT(st.shadow_faces, 0u);
  }
}

TEST(SnapshotPreview, ShadeOffLeavesTheColourEmpty) {
  const test::PlaneUnderLight p = test::plane_under_light(1.f);
  SnapshotOptions o;
  o.shade = false;
  Snapshot snap(p.scene, o);
  SnapshotStats st;
  const SnapshotBuffers b = snap.render(p.scene.frame_view(0), kW, kH,
                                        VisibilityMethod::kHistogram, &st);
  EXPECT_TRUE(b.colour.empty());
  EXPECT_EQ(st.shadow_maps, 0u);
  EXPECT_FALSE(b.object_id.empty());
}

// ---- Textures -----------------------------------------------------------------------------

// A w x h texture of deterministic, well-spread sRGB colours (an LCG), or a one-texel checker.
Texture test_texture(int w, int h, bool checker = false) {
  Texture t;
  t.name = checker ? "checker" : "colours";
  t.width = w;
  t.height = h;
  uint32_t state = 12345u;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 4; ++c) {
        state = state * 1664525u + 1013904223u;
        const uint8_t v =
            checker ? uint8_t((x + y) % 2 ? 255 : 0) : uint8_t(40 + (state >> 24) % 216);
        t.rgba.push_back(c == 3 ? 255 : v);
      }
  return t;
}

// The floor's uv at a world point: `repeats` copies of the texture across its 8 units.
vec2 floor_uv(vec3 q, float repeats) { return vec2(q.x + 4.f, q.z + 4.f) * (repeats / 8.f); }

// plane_under_light with its floor textured (uvs from floor_uv) by `t`.
test::PlaneUnderLight textured_floor(Texture t, float repeats, bool uvs = true) {
  test::PlaneUnderLight p = test::plane_under_light(1.f);
  p.scene.textures.push_back(std::move(t));
  p.scene.materials[0].colour_texture = 0;
  Mesh& floor = p.scene.objects[0].mesh;
  if (uvs)
    for (const vec3& v : floor.positions) floor.uvs.push_back(floor_uv(v, repeats));
  return p;
}

// The pixel's floor point from its camera ray (not from the depth buffer): the uv the texture
// is compared at is independent of the G-buffer.
vec3 floor_hit(const CameraBasis& basis, size_t i) {
  const vec3 d =
      basis.direction(float(i % size_t(basis.width)) + 0.5f, float(i / size_t(basis.width)) + 0.5f);
  return basis.eye + d * (-basis.eye.y / d.y);
}

// A diffuse floor textured with 8x8 random colours (a texel 1/8 unit, 12 pixels near the
// centre) under the small light: each pixel is Texture::sample at its ray's uv times albedo /
// pi times the exact irradiance, within the 1.5 % of the light's point model, on every floor
// pixel where a texel covers more than two pixels (magnified: the level GL samples is the image
// itself). Bilinear in linear light on both sides, so no texel edges need excluding.
TEST(SnapshotPreview, TexturedFloorIsTheTextureTimesTheIrradiance) {
  const float repeats = 8.f;
  const test::PlaneUnderLight p = textured_floor(test_texture(8, 8), repeats);
  Snapshot snap(p.scene, no_ambient());
  const FrameView view = p.scene.frame_view(0);
  const SnapshotBuffers b = snap.render(view, kW, kH);
  const CameraBasis basis(view.camera, kW, kH);
  const Texture& tex = p.scene.textures[0];
  size_t checked = 0;
  double worst = 0;
  for (size_t i = 0; i + kW + 1 < b.colour.size(); ++i) {
    if (b.object_id[i] != 1) continue;
    const vec3 q = floor_hit(basis, i);
    const vec2 uv = floor_uv(q, repeats);
    const vec2 footprint = glm::abs(floor_uv(floor_hit(basis, i + kW + 1), repeats) - uv);
    if (std::max(footprint.x, footprint.y) * 8.f > 0.5f) continue;
    ++checked;
    const vec3 expected = float(p.albedo / M_PI * exact_irradiance(p, q.x, q.z)) * tex.sample(uv);
    for (int c = 0; c < 3; ++c)
      worst = std::max(worst, std::abs(double(b.colour[i][c]) / expected[c] - 1.0));
  }
  EXPECT_GT(checked, size_t(kW * kH / 3));
  EXPECT_LT(worst, 0.02);
}

// Without uvs the floor takes the texture's mean colour, as the tracer does.
TEST(SnapshotPreview, TexturedMaterialWithoutUvsUsesTheMeanColour) {
  const test::PlaneUnderLight p = textured_floor(test_texture(8, 8), 8.f, false);
  Snapshot snap(p.scene, no_ambient());
  const FrameView view = p.scene.frame_view(0);
  const SnapshotBuffers b = snap.render(view, kW, kH);
  const vec3 mean = p.scene.textures[0].mean();
  size_t checked = 0;
  double worst = 0;
  for (size_t i = 0; i < b.colour.size(); ++i) {
    if (b.object_id[i] != 1) continue;
    ++checked;
    const vec3 q = pixel_position(b, view.camera, i);
    const vec3 expected = float(p.albedo / M_PI * exact_irradiance(p, q.x, q.z)) * mean;
    for (int c = 0; c < 3; ++c)
      worst = std::max(worst, std::abs(double(b.colour[i][c]) / expected[c] - 1.0));
  }
  EXPECT_GT(checked, size_t(kW * kH / 2));
  EXPECT_LT(worst, 0.015);
}

// A far, minified checker of one-texel squares (64 repeats of 256^2 across the floor: 40 to
// 400 texels a pixel): with the mip chain each pixel is near the checker's mean (0.5 in linear
// light), where bilinear lookups of level 0 alone alias to anything from 0 to 1 (measured: RMS
// error 1.3 % with mipmaps, 31 % without).
TEST(SnapshotPreview, MinifiedTexturesAreFilteredByTheirMipChain) {
  const test::PlaneUnderLight p = textured_floor(test_texture(256, 256, true), 64.f);
  Snapshot snap(p.scene, no_ambient());
  const FrameView view = p.scene.frame_view(0);
  const SnapshotBuffers b = snap.render(view, kW, kH);
  const CameraBasis basis(view.camera, kW, kH);
  size_t checked = 0;
  double sum_sq = 0;
  for (size_t i = 0; i + kW + 1 < b.colour.size(); ++i) {
    if (b.object_id[i] != 1) continue;
    const vec3 q = floor_hit(basis, i);
    const vec2 uv = floor_uv(q, 64.f);
    const vec2 footprint = glm::abs(floor_uv(floor_hit(basis, i + kW + 1), 64.f) - uv);
    if (std::max(footprint.x, footprint.y) * 256.f < 8.f) continue;  // minified 8x or more
    ++checked;
    const double expected = 0.5 * p.albedo / M_PI * exact_irradiance(p, q.x, q.z);
    const double e = double(b.colour[i].g) / expected - 1.0;
    sum_sq += e * e;
  }
  ASSERT_GT(checked, size_t(kW * kH / 4));
  EXPECT_LT(std::sqrt(sum_sq / double(checked)), 0.1);
}

// An emitter with an emission map shows emission times the map, Texture::sample at the ray's
// uv, within 1.5 %: llvmpipe's filtering is not float-exact (worst 0.76 % measured here, where
// the half floats the G-buffer keeps the colours in add 0.05 %).
TEST(SnapshotPreview, EmissionTextureScalesTheEmission) {
  test::PlaneUnderLight p = textured_floor(test_texture(8, 8), 8.f);
  Material& floor = p.scene.materials[0];
  floor.type = MaterialType::Light;
  floor.emission = vec3(2.f);
  floor.colour_texture = -1;
  floor.emission_texture = 0;
  Snapshot snap(p.scene, no_ambient());
  const FrameView view = p.scene.frame_view(0);
  const SnapshotBuffers b = snap.render(view, kW, kH);
  const CameraBasis basis(view.camera, kW, kH);
  size_t checked = 0;
  double worst = 0;
  for (size_t i = 0; i + kW + 1 < b.colour.size(); ++i) {
    if (b.object_id[i] != 1) continue;
    const vec2 uv = floor_uv(floor_hit(basis, i), 8.f);
    const vec2 footprint = glm::abs(floor_uv(floor_hit(basis, i + kW + 1), 8.f) - uv);
    if (std::max(footprint.x, footprint.y) * 8.f > 0.5f) continue;
    ++checked;
    const vec3 expected = 2.f * p.scene.textures[0].sample(uv);
    for (int c = 0; c < 3; ++c)
      worst = std::max(worst, std::abs(double(b.colour[i][c]) / expected[c] - 1.0));
  }
  EXPECT_GT(checked, size_t(kW * kH / 3));
  EXPECT_LT(worst, 0.015);
}

// ---- Punctual lights ----------------------------------------------------------------------

// A punctual light at `position` shining along unit `travel` (spot axis, sun rays).
PunctualLight punctual(PunctualType type, vec3 position, vec3 travel, float intensity,
                       float inner_deg = 0.f, float outer_deg = 45.f) {
  PunctualLight l;
  l.name = punctual_type_name(type);
  l.type = type;
  l.intensity = vec3(intensity);
  l.inner_cone = glm::radians(inner_deg);
  l.outer_cone = glm::radians(outer_deg);
  Transform t;
  t.translate = position;
  t.rotate = glm::quat(vec3(0.f, 0.f, -1.f), glm::normalize(travel));
  l.track.keys.push_back({0.f, t});
  return l;
}

// plane_under_light's floor (with the blocker when asked) without its emitter, lit by `light`.
test::PlaneUnderLight floor_lit_by(const PunctualLight& light, bool blocker = false) {
  test::PlaneUnderLight p = blocker ? floor_with_blocker() : test::plane_under_light(1.f);
  p.scene.objects.erase(p.scene.objects.begin() + 1);  // the emitter
  p.scene.lights.push_back(light);
  return p;
}

// The floor's radiance under a point light of intensity I at height h, I cos / d^2 (cos = h /
// d) times albedo / pi, on every floor pixel within float and shadow-lookup rounding.
TEST(SnapshotPreview, PointLightGivesTheInverseSquareIrradiance) {
  const float intensity = 2.f;
  const test::PlaneUnderLight p =
      floor_lit_by(punctual(PunctualType::kPoint, {0.f, 1.f, 0.f}, {0.f, -1.f, 0.f}, intensity));
  Snapshot snap(p.scene, no_ambient());
  const FrameView view = p.scene.frame_view(0);
  SnapshotStats st;
  const SnapshotBuffers b = snap.render(view, kW, kH, VisibilityMethod::kHistogram, &st);
  EXPECT_EQ(st.lights, 1u);
  EXPECT_EQ(st.lights_used, 1u);
  EXPECT_EQ(st.shadow_maps, 1u);
  size_t checked = 0;
  double worst = 0;
  for (size_t i = 0; i < b.colour.size(); ++i) {
    if (b.object_id[i] != 1) continue;
    ++checked;
    const vec3 q = pixel_position(b, view.camera, i);
    const double d2 = q.x * q.x + 1.0 + q.z * q.z;
    const double expected = p.albedo / M_PI * intensity / d2 / std::sqrt(d2);
    worst = std::max(worst, std::abs(double(b.colour[i].g) / expected - 1.0));
  }
  EXPECT_GT(checked, size_t(kW * kH / 2));
  EXPECT_LT(worst, 0.005);
}

// A spot straight down, cones 20 and 30 degrees: I spot_falloff(cos) cos / d^2, so full
// inside Blender's full cone (spot_cos_full), black outside 30 and its ramp between. Its
// cone meets one cube face only, the one looking down: the others are not drawn.
TEST(SnapshotPreview, SpotLightsItsConeWithBlendersFalloff) {
  const float intensity = 2.f;
  const test::PlaneUnderLight p = floor_lit_by(
      punctual(PunctualType::kSpot, {0.f, 1.f, 0.f}, {0.f, -1.f, 0.f}, intensity, 20.f, 30.f));
  Snapshot snap(p.scene, no_ambient());
  const FrameView view = p.scene.frame_view(0);
  SnapshotStats st;
  const SnapshotBuffers b = snap.render(view, kW, kH, VisibilityMethod::kHistogram, &st);
  EXPECT_EQ(st.shadow_faces, 1u);
  const float cos_inner = spot_cos_full(glm::radians(20.f), glm::radians(30.f));
  const float cos_outer = std::cos(glm::radians(30.f));
  const double peak = p.albedo / M_PI * intensity;
  size_t inside = 0, ramp = 0, outside = 0;
  for (size_t i = 0; i < b.colour.size(); ++i) {
    if (b.object_id[i] != 1) continue;
    const vec3 q = pixel_position(b, view.camera, i);
    const double d2 = q.x * q.x + 1.0 + q.z * q.z, cos = 1.0 / std::sqrt(d2);
    const double expected = peak * spot_falloff(float(cos), cos_inner, cos_outer) * cos / d2;
    const double angle = glm::degrees(std::acos(cos));
    if (angle < 20.f)
      ++inside;
    else if (angle > 30.f)
      ++outside;
    else
      ++ramp;
    EXPECT_NEAR(b.colour[i].g, expected, 0.005 * peak) << "at " << angle << " degrees";
    if (angle > 30.5) {
      EXPECT_EQ(b.colour[i].g, 0.f);
    }
  }
  EXPECT_GT(inside, 100u);
  EXPECT_GT(ramp, 100u);
  EXPECT_GT(outside, 100u);
}

// A directional light of irradiance E (on a surface facing it) gives the floor E cos, the same
// everywhere: no distance falloff, no range.
TEST(SnapshotPreview, DirectionalLightGivesECos) {
  const float e = 3.f;
  const vec3 travel = glm::normalize(vec3(0.3f, -1.f, 0.2f));
  const test::PlaneUnderLight p =
      floor_lit_by(punctual(PunctualType::kDirectional, {0.f, 5.f, 0.f}, travel, e));
  Snapshot snap(p.scene, no_ambient());
  SnapshotStats st;
  const SnapshotBuffers b =
      snap.render(p.scene.frame_view(0), kW, kH, VisibilityMethod::kHistogram, &st);
  EXPECT_EQ(st.sun_maps, 1u);
  EXPECT_EQ(st.shadow_maps, 0u);
  const double expected = p.albedo / M_PI * e * -travel.y;
  size_t checked = 0;
  for (size_t i = 0; i < b.colour.size(); ++i) {
    if (b.object_id[i] != 1) continue;
    ++checked;
    EXPECT_NEAR(b.colour[i].g, expected, 1e-3 * expected) << i;
  }
  EXPECT_GT(checked, size_t(kW * kH / 2));
}

// floor_with_blocker's square (|x|, |z| <= 0.05 at height 0.5) under a punctual light: the
// floor is black inside the shadow (a filter width in from its edge) and has the closed form
// well outside it. `shadow` gives a floor point's distance from the shadow's centre.
template <class Centre>
void expect_blocker_shadow(const PunctualLight& light, double half_shadow, Centre centre,
                           double (*irradiance)(vec3)) {
  const test::PlaneUnderLight p = floor_lit_by(light, true);
  Snapshot snap(p.scene, no_ambient());
  const FrameView view = p.scene.frame_view(0);
  const SnapshotBuffers b = snap.render(view, kW, kH);
  size_t in_shadow = 0, lit = 0;
  for (size_t i = 0; i < b.colour.size(); ++i) {
    if (b.object_id[i] != 1) continue;
    const vec3 q = pixel_position(b, view.camera, i);
    const vec2 c = centre(q);
    const double r = std::max(std::abs(c.x), std::abs(c.y));
    const double expected = p.albedo / M_PI * irradiance(q);
    if (r < half_shadow - 0.03) {
      ++in_shadow;
      EXPECT_LT(b.colour[i].g, 1e-3 * expected) << "at " << q.x << ", " << q.z;
    } else if (r > half_shadow + 0.1 && r < 0.8) {
      ++lit;
      EXPECT_NEAR(b.colour[i].g, expected, 0.005 * expected) << "at " << q.x << ", " << q.z;
    }
  }
  EXPECT_GT(in_shadow, 4u);
  EXPECT_GT(lit, 100u);
}

// From a point light at height 1 the blocker's shadow is the square |x|, |z| <= 0.1.
TEST(SnapshotPreview, BlockerShadowsAPointLight) {
  expect_blocker_shadow(
      punctual(PunctualType::kPoint, {0.f, 1.f, 0.f}, {0.f, -1.f, 0.f}, 2.f), 0.1,
      [](vec3 q) { return vec2(q.x, q.z); },
      [](vec3 q) {
        const double d2 = q.x * q.x + 1.0 + q.z * q.z;
        return 2.0 / d2 / std::sqrt(d2);
      });
}

// Slanting sun rays (x drift 0.5 per unit of fall) move the blocker's shadow 0.25 along x and
// keep its size (|x - 0.25|, |z| <= 0.05).
TEST(SnapshotPreview, BlockerShadowsADirectionalLight) {
  const vec3 travel = glm::normalize(vec3(0.5f, -1.f, 0.f));
  expect_blocker_shadow(
      punctual(PunctualType::kDirectional, {0.f, 3.f, 0.f}, travel, 3.f), 0.05,
      [](vec3 q) { return vec2(q.x - 0.25f, q.z); }, [](vec3) { return 3.0 / std::sqrt(1.25); });
}

// A scene lit only by a point light is not black: direct light, and an ambient term from the
// light's power 4 pi I (preview_lights.h), whose closed-room formula the ambient follows. A
// spot's power is 2 pi (1 - cos_outer) I, a directional light's E times the floor's
// cross-section (8 x 8 times the cosine).
TEST(SnapshotPreview, PunctualLightsAloneLightTheSceneAndItsAmbient) {
  const float intensity = 2.f;
  const test::PlaneUnderLight p =
      floor_lit_by(punctual(PunctualType::kPoint, {0.f, 1.f, 0.f}, {0.f, -1.f, 0.f}, intensity));
  Snapshot snap(p.scene);
  const SnapshotBuffers b = snap.render(p.scene.frame_view(0), kW, kH);
  size_t floor_pixels = 0;
  for (size_t i = 0; i < b.colour.size(); ++i) {
    if (b.object_id[i] != 1) continue;
    ++floor_pixels;
    EXPECT_GT(b.colour[i].g, 0.f) << i;
  }
  EXPECT_GT(floor_pixels, size_t(kW * kH / 2));
  const double area = 64.0, rho = p.albedo;
  const auto ambient = [&](double power) { return power * rho / ((1 - rho) * area) / M_PI; };
  EXPECT_NEAR(LightModel(p.scene, 1.f, 0.01f).ambient().g, ambient(4 * M_PI * intensity),
              1e-4 * ambient(4 * M_PI * intensity));
  const test::PlaneUnderLight spot = floor_lit_by(
      punctual(PunctualType::kSpot, {0.f, 1.f, 0.f}, {0.f, -1.f, 0.f}, intensity, 20.f, 30.f));
  const double spot_power = 2 * M_PI * (1 - std::cos(glm::radians(30.0))) * intensity;
  EXPECT_NEAR(LightModel(spot.scene, 1.f, 0.01f).ambient().g, ambient(spot_power),
              1e-4 * ambient(spot_power));
  const vec3 travel = glm::normalize(vec3(0.5f, -1.f, 0.f));
  const test::PlaneUnderLight sun =
      floor_lit_by(punctual(PunctualType::kDirectional, {0.f, 3.f, 0.f}, travel, 3.f));
  const double sun_power = 3.0 * area * -travel.y;
  EXPECT_NEAR(LightModel(sun.scene, 1.f, 0.01f).ambient().g, ambient(sun_power),
              1e-4 * ambient(sun_power));
}

// Punctual lights ranked by their peak irradiance on the box: a point light 0.5 above it
// (I / 0.25 = 4) before the sun (E = 2) before a point light 4.5 above (I / 20.25); a spot
// whose cone points away from the box, and a point light beyond its range, reach nothing.
TEST(SnapshotPreview, SelectLightsRanksPunctualLights) {
  std::vector<PreviewLight> lights(5);
  for (PreviewLight& l : lights) {
    l.kind = PreviewLightKind::kPoint;
    l.planar = false;
    l.radiance = vec3(1.f);
    l.normal = vec3(0, -1, 0);
    l.range = 100.f;
  }
  lights[0].position = vec3(0, 5.5, 0);
  lights[1].kind = PreviewLightKind::kDirectional;
  lights[1].radiance = vec3(2.f);
  lights[1].range = INFINITY;
  lights[2].position = vec3(0, 1.5, 0);
  lights[3].position = vec3(0, 1.5, 0);  // a 30-degree spot pointing up
  lights[3].normal = vec3(0, 1, 0);
  lights[3].cos_inner = std::cos(glm::radians(20.f));
  lights[3].cos_outer = std::cos(glm::radians(30.f));
  lights[4].position = vec3(0, 3, 0);
  lights[4].range = 1.f;
  Bounds box;
  box.extend(vec3(-1, 0, -1));
  box.extend(vec3(1, 1, 1));
  EXPECT_EQ(select_lights(lights, {box}, 8), (std::vector<uint32_t>{2u, 1u, 0u}));
  EXPECT_EQ(select_lights(lights, {box}, 1), std::vector<uint32_t>{2u});
}

TEST(SnapshotPreview, RejectsImpossibleOptions) {
  const test::PlaneUnderLight p = test::plane_under_light(1.f);
  SnapshotOptions o;
  o.max_lights = 0;
  EXPECT_THROW(Snapshot(p.scene, o), std::invalid_argument);
  o.max_lights = SnapshotOptions::kMaxLights + 1;
  EXPECT_THROW(Snapshot(p.scene, o), std::invalid_argument);
  o = {};
  o.shadow_resolution = 4;
  EXPECT_THROW(Snapshot(p.scene, o), std::invalid_argument);
  o = {};
  o.shading_step = 3;
  EXPECT_THROW(Snapshot(p.scene, o), std::invalid_argument);
}

}  // namespace
}  // namespace sel
