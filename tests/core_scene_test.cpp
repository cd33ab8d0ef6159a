// The conventions promised in core/scene.h, checked against hand-derived values.
#include "core/scene.h"

#include <gtest/gtest.h>

#include "core/shapes.h"

namespace sel {
namespace {

void expect_near(const vec3& a, const vec3& b, float tol = 1e-5f) {
  EXPECT_LT(glm::length(a - b), tol) << "(" << a.x << ", " << a.y << ", " << a.z << ") vs (" << b.x
                                     << ", " << b.y << ", " << b.z << ")";
}

// Quaternions q and -q are the same rotation.
float rotation_angle_between(const quat& a, const quat& b) {
  return 2.f * std::acos(std::min(1.f, std::abs(glm::dot(glm::normalize(a), glm::normalize(b)))));
}

TEST(Camera, LookingAlongPlusZWithUpYPutsPlusXOnTheLeft) {
  Camera c;  // eye at origin, looking at +z, up +y
  const CameraBasis b(c, 200, 100);
  expect_near(b.forward, vec3(0, 0, 1));
  expect_near(b.right, vec3(-1, 0, 0));
  expect_near(b.up, vec3(0, 1, 0));
  const vec2 px = b.project(vec3(1, 0, 5));
  EXPECT_LT(px.x, 100.f);
  EXPECT_FLOAT_EQ(px.y, 50.f);
  const vec2 py = b.project(vec3(0, 1, 5));
  EXPECT_LT(py.y, 50.f);  // up is towards row 0
  EXPECT_FLOAT_EQ(b.view_depth(vec3(3, 4, 5)), 5.f);
}

TEST(Camera, CentreOfImageIsTheViewAxisAndFovSpansTheHeight) {
  Camera c;
  c.fov_deg = 90.f;
  const CameraBasis b(c, 300, 100);
  expect_near(b.direction(150.f, 50.f), vec3(0, 0, 1));
  // Top edge of the image at 45 degrees above the axis for a 90 degree vertical fov.
  expect_near(b.direction(150.f, 0.f), vec3(0, 1, 1));
  // Horizontal extent scales by the aspect ratio; the left edge (x = 0) is +x.
  expect_near(b.direction(0.f, 50.f), vec3(3, 0, 1));
}

TEST(Camera, DirectionAndProjectAreInverseAtPixelCentres) {
  Camera c;
  c.eye = vec3(1, 2, 3);
  c.look_at = vec3(-4, 0, 9);
  c.up = vec3(0.2f, 1, 0);
  c.fov_deg = 35.f;
  const CameraBasis b(c, 64, 48);
  for (int y = 0; y < b.height; y += 7)
    for (int x = 0; x < b.width; x += 5) {
      const vec2 centre(float(x) + 0.5f, float(y) + 0.5f);
      const vec3 p = b.eye + 3.7f * b.direction(centre.x, centre.y);
      ASSERT_GT(b.view_depth(p), 0.f);
      const vec2 back = b.project(p);
      ASSERT_NEAR(back.x, centre.x, 1e-3f);
      ASSERT_NEAR(back.y, centre.y, 1e-3f);
    }
}

TEST(Transform, ScalesThenRotatesThenTranslates) {
  Transform t;
  t.scale = vec3(2.f);
  t.rotate = glm::angleAxis(glm::radians(90.f), vec3(0, 0, 1));
  t.translate = vec3(0, 0, 5);
  expect_near(vec3(t.matrix() * vec4(1, 0, 0, 1)), vec3(0, 2, 5));
}

TEST(TransformTrack, SlerpMidpointAndHeldEnds) {
  TransformTrack track;
  Transform a, b;
  a.translate = vec3(0, 0, 0);
  b.translate = vec3(10, 0, 0);
  b.scale = vec3(3.f);
  b.rotate = glm::angleAxis(glm::radians(90.f), vec3(0, 1, 0));
  track.keys = {{2.f, a}, {12.f, b}};
  EXPECT_TRUE(track.animated());

  const Transform mid = track.at(7.f);
  EXPECT_LT(rotation_angle_between(mid.rotate, glm::angleAxis(glm::radians(45.f), vec3(0, 1, 0))), 1e-3f);
  expect_near(mid.translate, vec3(5, 0, 0));
  expect_near(mid.scale, vec3(2.f));
  // 45 degrees about y takes +x to (cos 45, 0, -sin 45).
  expect_near(vec3(mid.matrix() * vec4(1, 0, 0, 0)), 2.f * vec3(std::sqrt(0.5f), 0, -std::sqrt(0.5f)));

  const Transform before = track.at(-100.f), after = track.at(1e6f);
  expect_near(before.translate, a.translate);
  EXPECT_LT(rotation_angle_between(before.rotate, a.rotate), 1e-4f);
  expect_near(after.translate, b.translate);
  expect_near(after.scale, b.scale);
  EXPECT_LT(rotation_angle_between(after.rotate, b.rotate), 1e-4f);

  TransformTrack still;
  still.keys = {{5.f, b}};
  EXPECT_FALSE(still.animated());
  expect_near(still.at(0.f).translate, b.translate);
  EXPECT_EQ(TransformTrack{}.at(3.f).matrix(), mat4(1.f));
}

TEST(CameraTrack, InterpolatesLinearlyAndHolds) {
  CameraTrack track;
  Camera a, b;
  a.eye = vec3(0, 0, -1);
  b.eye = vec3(4, 0, -1);
  b.fov_deg = 65.f;
  track.keys = {{0.f, a}, {4.f, b}};
  expect_near(track.at(1.f).eye, vec3(1, 0, -1));
  EXPECT_FLOAT_EQ(track.at(2.f).fov_deg, 55.f);
  expect_near(track.at(-1.f).eye, a.eye);
  expect_near(track.at(9.f).eye, b.eye);
}

Scene moving_scene() {
  Scene s;
  Material lamp;
  lamp.type = MaterialType::Light;
  lamp.emission = vec3(1.f);
  s.materials = {Material{}, lamp};
  Object box;
  box.name = "box";
  box.mesh = make_box(vec3(2.f), vec3(0.f), 0);
  Transform t0, t1;
  t1.translate = vec3(10, 0, 0);
  box.track.keys = {{0.f, t0}, {10.f, t1}};
  Object light;
  light.name = "light";
  light.mesh = make_quad({vec3(0, 5, 0), vec3(1, 5, 0), vec3(1, 5, 1), vec3(0, 5, 1)}, 1);
  light.track.keys = {{0.f, Transform{}}};
  s.objects = {box, light};
  Camera c0, c1;
  c0.eye = vec3(0, 0, -10);
  c1.eye = vec3(0, 5, -10);
  s.camera.keys = {{0.f, c0}, {5.f, c1}};
  s.fps = 25.f;
  s.frame_count = 11;
  return s;
}

TEST(Scene, FrameViewPairsEachFrameWithThePreviousOne) {
  const Scene s = moving_scene();
  EXPECT_TRUE(s.animated());
  const FrameView v0 = s.frame_view(0);
  EXPECT_EQ(v0.camera.eye, v0.prev_camera.eye);
  EXPECT_EQ(v0.object_to_world, v0.prev_object_to_world);
  EXPECT_FLOAT_EQ(v0.time_s, 0.f);

  const FrameView v3 = s.frame_view(3);
  EXPECT_EQ(v3.frame, 3);
  EXPECT_FLOAT_EQ(v3.time_s, 3.f / 25.f);
  expect_near(v3.camera.eye, vec3(0, 3, -10));
  expect_near(v3.prev_camera.eye, vec3(0, 2, -10));
  ASSERT_EQ(v3.object_to_world.size(), 2u);
  expect_near(vec3(v3.object_to_world[0][3]), vec3(3, 0, 0));
  expect_near(vec3(v3.prev_object_to_world[0][3]), vec3(2, 0, 0));
  EXPECT_EQ(v3.object_to_world[1], mat4(1.f));
}

TEST(Scene, CountsAndBounds) {
  const Scene s = moving_scene();
  EXPECT_EQ(s.triangle_count(), 14u);
  EXPECT_EQ(s.emissive_triangle_count(), 2u);
  const Bounds b0 = s.bounds(0), b10 = s.bounds(10);
  EXPECT_EQ(b0.lo, vec3(-1, -1, -1));
  EXPECT_EQ(b0.hi, vec3(1, 5, 1));
  EXPECT_EQ(b10.lo, vec3(0, -1, -1));
  EXPECT_EQ(b10.hi, vec3(11, 5, 1));
  EXPECT_STREQ(material_type_name(MaterialType::Glass), "glass");
}

}  // namespace
}  // namespace sel
