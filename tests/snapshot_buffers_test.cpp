// The snapshot's model-space buffers on scenes whose answer is known without a tracer.
#include <gtest/gtest.h>

#include <cmath>

#include "core/scene_load.h"
#include "core/shapes.h"
#include "snapshot/snapshot.h"
#include "tracer_test_scenes.h"

namespace sel {
namespace {

// A unit quad at z = 0 facing +z, seen from z = 2 (it fills the middle of the image).
Scene quad_scene(bool animated) {
  Scene s;
  s.name = "quad";
  Material m;
  m.name = "grey";
  const uint32_t mat = test::add_material(s, m);
  Mesh mesh;
  test::add_quad(mesh, {-0.5f, -0.5f, 0}, {0.5f, -0.5f, 0}, {0.5f, 0.5f, 0}, {-0.5f, 0.5f, 0}, mat);
  Object o = test::make_object("quad", std::move(mesh));
  if (animated) {
    Transform moved;
    moved.translate = vec3(0.1f, 0.f, 0.f);
    o.track.keys.push_back({1.f, moved});
  }
  s.objects.push_back(std::move(o));
  s.camera.keys.push_back({0.f, Camera{vec3(0, 0, 2), vec3(0, 0, 0), vec3(0, 1, 0), 45.f}});
  s.frame_count = 2;
  return s;
}

TEST(SnapshotBuffers, QuadIdDepthAndBackground) {
  const Scene s = quad_scene(false);
  Snapshot snap(s);
  SnapshotStats stats;
  const SnapshotBuffers b =
      snap.render(s.frame_view(0), 64, 48, VisibilityMethod::kHistogram, &stats);
  ASSERT_EQ(b.object_id.size(), size_t(64 * 48));
  // Centre pixel: the quad at view depth 2; corner: background.
  const size_t centre = size_t(24) * 64 + 32, corner = 0;
  EXPECT_EQ(b.object_id[centre], 1u);
  EXPECT_NEAR(b.depth[centre], 2.f, 1e-5f);
  EXPECT_EQ(b.object_id[corner], 0u);
  EXPECT_TRUE(std::isinf(b.depth[corner]));
  // Nothing moves: no motion pass, and no motion anywhere.
  EXPECT_FALSE(stats.moving);
  for (const vec2& m : b.motion) ASSERT_EQ(m, vec2(0.f));
  // The quad spans [-0.5, 0.5]^2 at distance 2 under a 45 degree fov: tan(22.5) * 2 = 0.828
  // half-height, so it covers 0.5 / 0.828 of the half-height: rows 24 +- 14.5.
  uint64_t covered = 0;
  for (uint32_t id : b.object_id) covered += id == 1;
  EXPECT_EQ(b.visible_pixels[0], covered);
  const double half_h = std::tan(glm::radians(22.5)) * 2.0;
  const double rows = 48.0 * 0.5 / half_h, cols = rows;  // square pixels
  EXPECT_NEAR(double(covered), rows * cols, 2.0 * (rows + cols));
  EXPECT_EQ(stats.objects_drawn, 1u);
}

// Frame 1 moves the quad +0.1 in x. Looking along -z with +y up, image right = forward x up = +x,
// so its pixels moved right by 0.1 units at 24 / (2 tan 22.5) pixels per unit.
TEST(SnapshotBuffers, MotionOfATranslatedQuad) {
  const Scene s = quad_scene(true);
  Snapshot snap(s);
  SnapshotStats stats;
  const SnapshotBuffers b =
      snap.render(s.frame_view(1), 64, 48, VisibilityMethod::kHistogram, &stats);
  EXPECT_TRUE(stats.moving);
  const double px_per_unit = 24.0 / (std::tan(glm::radians(22.5)) * 2.0);
  const size_t centre = size_t(24) * 64 + 32;
  ASSERT_EQ(b.object_id[centre], 1u);
  EXPECT_NEAR(b.motion[centre].x, 0.1 * px_per_unit, 1e-3);
  EXPECT_NEAR(b.motion[centre].y, 0.0, 1e-4);
}

// Objects whose boxes lie outside the view pyramid (behind the eye, off to the side) are not
// drawn; one across the image's edge still is, with the pixels it covers, by either visibility
// method.
TEST(SnapshotBuffers, ObjectsOutsideTheViewAreCulled) {
  Scene s = quad_scene(false);
  const auto add = [&](const char* name, vec3 offset) {
    Mesh mesh;
    test::add_quad(mesh, offset + vec3(-0.5f, -0.5f, 0), offset + vec3(0.5f, -0.5f, 0),
                   offset + vec3(0.5f, 0.5f, 0), offset + vec3(-0.5f, 0.5f, 0), 0);
    s.objects.push_back(test::make_object(name, std::move(mesh)));
  };
  add("behind", vec3(0, 0, 3));    // the eye is at z = 2, looking down -z
  add("left", vec3(-3, 0, 0));     // the view's half-width at z = 0 is 1.1
  add("on the edge", vec3(1.3f, 0, 0));
  Snapshot snap(s);
  for (VisibilityMethod v : {VisibilityMethod::kHistogram, VisibilityMethod::kQueries}) {
    SnapshotStats stats;
    const SnapshotBuffers b = snap.render(s.frame_view(0), 64, 48, v, &stats);
    EXPECT_EQ(stats.objects_culled, 2u);
    EXPECT_EQ(stats.objects_drawn, 2u);
    uint64_t edge = 0;
    for (uint32_t id : b.object_id) edge += id == 4;
    EXPECT_GT(edge, 0u);
    EXPECT_EQ(b.visible_pixels[3], edge);
    EXPECT_EQ(b.visible_pixels[1], 0u);
    EXPECT_EQ(b.visible_pixels[2], 0u);
  }
}

TEST(SnapshotBuffers, QueriesCountLikeTheHistogram) {
  const Scene s = test::furnace_scene(0.5f, 1.f);  // six faces of a box seen from inside
  Snapshot snap(s);
  SnapshotStats qs;
  const SnapshotBuffers h = snap.render(s.frame_view(0), 80, 60);
  const SnapshotBuffers q = snap.render(s.frame_view(0), 80, 60, VisibilityMethod::kQueries, &qs);
  EXPECT_EQ(qs.occlusion_queries, uint32_t(s.objects.size()));
  EXPECT_EQ(h.visible_pixels, q.visible_pixels);
  EXPECT_EQ(h.object_id, q.object_id);
}

// The visibility pass that habituation's history uses counts what the full frame counts, on
// every frame of the bundled animated test room (moving objects, a moving camera).
TEST(SnapshotBuffers, CountVisibleEqualsTheFramesCounts) {
  const Scene s = load_scene(SELECTIVE_SOURCE_DIR "/scenes/test_room.json");
  ASSERT_GT(s.frame_count, 1);
  SnapshotOptions buffers_only;
  buffers_only.shade = false;
  Snapshot snap(s, buffers_only);
  SnapshotBuffers b;
  std::vector<uint64_t> counts;
  int checked = 0;
  for (int f = 0; f < s.frame_count; f += std::max(1, s.frame_count / 12)) {
    snap.render(s.frame_view(f), 96, 72, &b);
    snap.count_visible(s.frame_view(f), 96, 72, &counts);
    EXPECT_EQ(counts, b.visible_pixels) << "frame " << f;
    ++checked;
  }
  EXPECT_GE(checked, 10);
  // And after a shaded frame, whose passes leave other state bound.
  Snapshot shaded(s);
  const SnapshotBuffers full = shaded.render(s.frame_view(5), 96, 72);
  shaded.count_visible(s.frame_view(5), 96, 72, &counts);
  EXPECT_EQ(counts, full.visible_pixels);
}

// Culling the back faces of closed solids changes nothing: a sphere seen from outside (culled),
// one cut by the near plane, one turned inside out by a mirroring transform, one around the
// camera (none of these three may be culled: each shows back faces), all before a planar
// mirror that reflects them, by either visibility method. Each case that must not be culled
// breaks the equality when it is (tried).
TEST(SnapshotBuffers, CullingClosedSolidsChangesNothing) {
  Scene s;
  s.name = "cull";
  Material grey, mirror;
  grey.name = "grey";
  grey.emission = vec3(0.2f);  // the preview's colour then has something to compare
  mirror.name = "mirror";
  mirror.type = MaterialType::Mirror;
  const uint32_t g = test::add_material(s, grey), m = test::add_material(s, mirror);
  Mesh wall;
  test::add_quad(wall, {-3, -3, -2}, {3, -3, -2}, {3, 3, -2}, {-3, 3, -2}, m);
  s.objects.push_back(test::make_object("mirror", std::move(wall)));
  const auto sphere = [&](const char* name, vec3 centre, float r, vec3 scale) {
    Object o = test::make_object(name, make_sphere(r, vec3(0.f), 48, 24, g));
    o.track.keys[0].transform.translate = centre;
    o.track.keys[0].transform.scale = scale;
    s.objects.push_back(std::move(o));
  };
  sphere("outside", vec3(0.6f, 0.f, -0.5f), 0.4f, vec3(1.f));
  sphere("cut by the near plane", vec3(-0.35f, 0.f, 1.55f), 0.3f, vec3(1.f));
  sphere("mirrored", vec3(-0.6f, -0.3f, -0.6f), 0.3f, vec3(-1.f, 1.f, 1.f));
  sphere("around", vec3(0.f), 6.f, vec3(1.f));
  Camera c{vec3(0, 0, 2), vec3(0, 0, 0), vec3(0, 1, 0), 60.f};
  c.znear = 0.5f;
  s.camera.keys.push_back({0.f, c});
  s.frame_count = 1;
  for (const VisibilityMethod method : {VisibilityMethod::kHistogram, VisibilityMethod::kQueries}) {
    SnapshotOptions on, off;
    off.cull_closed = false;
    Snapshot culled(s, on), drawn(s, off);
    SnapshotStats st_on, st_off;
    const SnapshotBuffers a = culled.render(s.frame_view(0), 96, 72, method, &st_on);
    const SnapshotBuffers b = drawn.render(s.frame_view(0), 96, 72, method, &st_off);
    EXPECT_EQ(st_on.back_faces_culled, 1u);  // the sphere outside only
    EXPECT_EQ(st_off.back_faces_culled, 0u);
    EXPECT_EQ(st_on.planar_mirrors, 1u);
    // The cut sphere shows its inside at the near plane, the mirrored one is seen at all.
    uint64_t cut = 0, mirrored = 0;
    for (uint32_t id : b.object_id) {
      cut += id == 3;
      mirrored += id == 4;
    }
    EXPECT_GT(cut, 0u);
    EXPECT_GT(mirrored, 0u);
    EXPECT_EQ(a.object_id, b.object_id);
    EXPECT_EQ(a.depth, b.depth);
    EXPECT_EQ(a.visible_pixels, b.visible_pixels);
    ASSERT_EQ(a.colour.size(), b.colour.size());
    for (size_t i = 0; i < a.colour.size(); ++i) ASSERT_EQ(a.colour[i], b.colour[i]) << i;
  }
}

}  // namespace
}  // namespace sel
