// The snapshot under the tracer's stress scenes (issue 8): the same room at scales 1e-3 to 1e5
// and 1e5 from the origin. The preview stays finite, its ids and depth line up with the
// tracer's primary rays as on the bundled scenes, and its mean luminance is the same at every
// scale (near and far planes, shadow and depth ranges must follow the scene, not fixed
// constants).
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "snapshot/snapshot.h"
#include "tracer/tracer.h"
#include "tracer_test_scenes.h"

namespace sel {
namespace {

struct Look {
  double mean_luminance = 0;
  double id_agreement = 0;
  int depth_bad = 0, compared = 0;
};

Look look(float scale, vec3 offset) {
  const Scene scene = test::stress_room(scale, offset);
  constexpr int kW = 96, kH = 72;
  const FrameView view = scene.frame_view(0);
  Tracer tracer(scene);
  const std::vector<Tracer::PrimaryHit> hits = tracer.primary_hits(kW, kH);
  Snapshot snap(scene);
  const SnapshotBuffers b = snap.render(view, kW, kH);
  const CameraBasis cam(view.camera, kW, kH);
  Look l;
  int agree = 0;
  for (size_t i = 0; i < hits.size(); ++i) {
    const vec3 c = b.colour[i];
    for (int k = 0; k < 3; ++k) {
      EXPECT_TRUE(std::isfinite(c[k]) && c[k] >= 0.f) << "pixel " << i << ": " << c[k];
    }
    l.mean_luminance += (0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z) / double(hits.size());
    const Tracer::PrimaryHit& h = hits[i];
    const uint32_t expected = h.object < 0 ? 0u : uint32_t(h.object) + 1;
    if (b.object_id[i] != expected) continue;
    ++agree;
    if (h.object < 0) continue;
    ++l.compared;
    const float depth = h.t * glm::dot(h.dir, cam.forward);
    if (!(std::abs(b.depth[i] - depth) <= 1e-3f * depth)) ++l.depth_bad;
  }
  l.id_agreement = double(agree) / double(hits.size());
  return l;
}

TEST(SnapshotStress, SameRoomAtEveryScaleAndFarFromTheOrigin) {
  const Look base = look(1.f, vec3(0.f));
  ASSERT_GT(base.mean_luminance, 0.0);
  const struct {
    float scale;
    vec3 offset;
  } cases[] = {{1e-3f, vec3(0.f)}, {1e3f, vec3(0.f)}, {1e5f, vec3(0.f)},
               {1.f, vec3(1e5f, 1e5f, -1e5f)}};
  for (const auto& c : {cases[0], cases[1], cases[2], cases[3]}) {
    SCOPED_TRACE("scale " + std::to_string(c.scale) + ", offset " + std::to_string(c.offset.x));
    const Look l = look(c.scale, c.offset);
    EXPECT_GE(l.id_agreement, 0.995);
    EXPECT_LE(l.depth_bad, l.compared / 1000 + 1) << "of " << l.compared;
    EXPECT_NEAR(l.mean_luminance, base.mean_luminance, 0.01 * base.mean_luminance);
  }
}

// The preview of the tracer's degenerate cases stays finite and non-negative: the camera inside
// the box, needle and zero-area triangles, and emitters 1e-6 and 1e6 across of radiance 1e38.
TEST(SnapshotStress, DegenerateScenesGiveAFinitePreview) {
  std::vector<std::pair<std::string, Scene>> cases;
  {
    Scene s = test::stress_room(1.f, vec3(0.f));
    s.camera.keys[0].camera.eye = vec3(-0.5f, 0.3f, 0.5f);
    s.camera.keys[0].camera.look_at = vec3(0.f, 0.3f, 2.f);
    cases.emplace_back("camera inside the box", std::move(s));
  }
  {
    Scene s = test::stress_room(1.f, vec3(0.f));
    Mesh bad;
    bad.positions = {{-1, 0.5f, 0}, {1, 0.5f, 0}, {0, 0.5f + 1e-7f, 0}, {0, 1, 0}, {0, 1, 0}, {0, 1, 0}};
    bad.triangles = {{0, 1, 2}, {3, 4, 5}};
    bad.material.assign(2, 0);
    s.objects.push_back(test::make_object("bad", std::move(bad)));
    cases.emplace_back("needle and zero-area triangles", std::move(s));
  }
  for (float size : {1e-6f, 1e6f}) {
    Scene s = test::stress_room(1.f, vec3(0.f));
    const uint32_t lamp = test::add_material(s, test::light(vec3(1e38f)));
    const float a = 0.5f * size, y = size > 1.f ? 1e3f : 1.5f;
    Mesh m;
    test::add_quad(m, {-a, y, -a}, {a, y, -a}, {a, y, a}, {-a, y, a}, lamp);
    s.objects.push_back(test::make_object("extreme light", std::move(m)));
    cases.emplace_back("emitter " + std::to_string(size) + " across at 1e38", std::move(s));
  }
  for (const auto& [name, scene] : cases) {
    SCOPED_TRACE(name);
    Snapshot snap(scene);
    const SnapshotBuffers b = snap.render(scene.frame_view(0), 64, 48);
    for (size_t i = 0; i < b.colour.size(); ++i)
      for (int k = 0; k < 3; ++k)
        ASSERT_TRUE(std::isfinite(b.colour[i][k]) && b.colour[i][k] >= 0.f)
            << "pixel " << i << ": " << b.colour[i][k];
    for (size_t i = 0; i < b.depth.size(); ++i)
      ASSERT_TRUE(b.depth[i] > 0.f) << "pixel " << i << ": " << b.depth[i];  // +inf on background
  }
}

}  // namespace
}  // namespace sel
