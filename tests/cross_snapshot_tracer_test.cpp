// The snapshot's model-space buffers against the tracer's primary rays through the same pixel
// centres, on every bundled scene: object ids, depth and motion must line up pixel for pixel.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/scene_load.h"
#include "snapshot/snapshot.h"
#include "tracer/tracer.h"

namespace sel {
namespace {

struct Case {
  const char* scene;
  int frame;  // -1: the middle of the animation
};

class SnapshotAgainstTracer : public ::testing::TestWithParam<Case> {};

TEST_P(SnapshotAgainstTracer, IdsDepthAndMotionLineUp) {
  const Case c = GetParam();
  const Scene scene =
      load_scene(std::string(SELECTIVE_SOURCE_DIR) + "/scenes/" + c.scene + ".json");
  const int frame = c.frame >= 0 ? c.frame : scene.frame_count / 2;
  const FrameView view = scene.frame_view(frame);
  constexpr int kW = 160, kH = 120;
  Tracer tracer(scene);
  tracer.set_frame(view);
  const std::vector<Tracer::PrimaryHit> hits = tracer.primary_hits(kW, kH);
  Snapshot snap(scene);
  const SnapshotBuffers b = snap.render(view, kW, kH);

  const CameraBasis now(view.camera, kW, kH), prev(view.prev_camera, kW, kH);
  // Both sample the exact pixel centre, so they can differ only where an edge passes within
  // rounding error of a centre, or two surfaces tie. Ids: every pixel counts, edge pixels
  // included. Depth: on the pixels whose ids agree; those off by more than 1e-3 relative are
  // edges between two faces of one object and may be at most 0.1 % of them. Motion: on the
  // pixels whose depth agrees.
  int agree = 0, depth_bad = 0, motion_bad = 0, compared = 0;
  double worst_motion = 0;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const size_t i = size_t(y) * kW + size_t(x);
      const Tracer::PrimaryHit& h = hits[i];
      const uint32_t expected = h.object < 0 ? 0u : uint32_t(h.object) + 1;
      if (b.object_id[i] != expected) continue;
      ++agree;
      if (h.object < 0) continue;
      ++compared;
      const float depth = h.t * glm::dot(h.dir, now.forward);  // linear view depth
      // Same object but another of its faces: an edge inside the object (a table's rim against
      // its top, seen at a pixel centre within rounding of the edge). Counted, then skipped.
      if (!(std::abs(b.depth[i] - depth) <= 1e-3f * depth)) {
        ++depth_bad;
        continue;
      }
      // Analytic reprojection: the hit point in object space, placed by the previous frame's
      // transform and seen by the previous frame's camera.
      const vec3 q = vec3(glm::inverse(view.object_to_world[size_t(h.object)]) * vec4(h.p, 1.f));
      const vec3 p_prev = vec3(view.prev_object_to_world[size_t(h.object)] * vec4(q, 1.f));
      const vec2 ref = vec2(float(x) + 0.5f, float(y) + 0.5f) - prev.project(p_prev);
      const double err = glm::length(b.motion[i] - ref);
      worst_motion = std::max(worst_motion, err);
      if (!(err <= 0.05)) ++motion_bad;
    }
  const double agreement = double(agree) / double(kW * kH);
  EXPECT_GE(agreement, 0.995) << c.scene << " frame " << frame;
  EXPECT_LE(depth_bad, compared / 1000) << "of " << compared << " pixels";
  EXPECT_EQ(motion_bad, 0) << "of " << compared << " pixels; worst " << worst_motion << " px";
  std::printf(
      "%s frame %d: ids agree on %.3f %% of pixels, %d face-edge pixels, worst motion "
      "error %.2e px\n",
      c.scene, frame, 100.0 * agreement, depth_bad, worst_motion);
}

INSTANTIATE_TEST_SUITE_P(Scenes, SnapshotAgainstTracer,
                         ::testing::Values(Case{"cornell", 0}, Case{"test_room", -1},
                                           Case{"corridor", -1}, Case{"tables", -1},
                                           Case{"kitchen", 0}),
                         [](const ::testing::TestParamInfo<Case>& i) {
                           return std::string(i.param.scene);
                         });

}  // namespace
}  // namespace sel
