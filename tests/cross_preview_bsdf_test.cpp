// The preview's GLSL plastic and metal lobes against the tracer's bsdf_eval (whose sampling the
// tracer's chi-square tests check): a glossy floor under a light small enough to be a point.
#include <gtest/gtest.h>

#include <cmath>

#include "snapshot/snapshot.h"
#include "tracer/bsdf.h"
#include "tracer_test_scenes.h"

namespace sel {
namespace {

void check_floor(MaterialType type, vec3 colour, float specularity, float roughness) {
  test::PlaneUnderLight p = test::plane_under_light(1.f);
  Material& floor = p.scene.materials[0];
  floor.type = type;
  floor.colour = colour;
  floor.specularity = specularity;
  floor.roughness = roughness;
  // A 0.02-wide light at height 1: A / pi is 1e-4 of d^2, below the tolerance.
  for (vec3& v : p.scene.objects[1].mesh.positions) v.x *= 0.1f, v.z *= 0.1f;
  const float area = 4.f * p.light_half * p.light_half * 0.01f;
  const vec3 light(0.f, p.light_height, 0.f);
  const ShadingMaterial sm = make_shading_material(floor);
  SnapshotOptions o;
  o.ambient_scale = 0.f;
  o.shading_step = 1;  // every pixel shaded: the comparison is per pixel
  Snapshot snap(p.scene, o);
  const FrameView view = p.scene.frame_view(0);
  const int w = 96, h = 72;
  const SnapshotBuffers b = snap.render(view, w, h);
  const CameraBasis basis(view.camera, w, h);
  const LocalFrame frame(vec3(0, 1, 0));
  size_t checked = 0;
  double worst = 0;
  for (size_t i = 0; i < b.colour.size(); ++i) {
    if (b.object_id[i] != 1) continue;
    const vec3 d = basis.direction(float(i % w) + 0.5f, float(i / w) + 0.5f);
    const vec3 q = basis.eye + d * (b.depth[i] / glm::dot(d, basis.forward));
    const vec3 to_light = light - q;
    const float d2 = glm::dot(to_light, to_light);
    const vec3 wi = to_light / std::sqrt(d2), wo = -glm::normalize(d);
    const vec3 f = bsdf_eval(sm, frame.to_local(wo), frame.to_local(wi));
    const vec3 expected = f * p.radiance * area * wi.y / d2;  // cos at the light = wi.y
    for (int c = 0; c < 3; ++c) {
      if (expected[c] < 1e-6f) continue;
      worst = std::max(worst, std::abs(double(b.colour[i][c]) / expected[c] - 1.0));
      ++checked;
    }
  }
  EXPECT_GT(checked, size_t(w * h));
  EXPECT_LT(worst, 0.01) << material_type_name(type) << " s=" << specularity << " a=" << roughness;
}

TEST(CrossPreviewBsdf, GlossyPlasticMatchesTheTracersLobes) {
  check_floor(MaterialType::Plastic, vec3(0.6f, 0.3f, 0.2f), 0.3f, 0.2f);
}

TEST(CrossPreviewBsdf, RoughMetalMatchesTheTracersLobes) {
  check_floor(MaterialType::Metal, vec3(0.9f, 0.6f, 0.3f), 0.8f, 0.5f);
}

TEST(CrossPreviewBsdf, DiffusePlasticMatchesTheTracersLobes) {
  check_floor(MaterialType::Plastic, vec3(0.5f), 0.f, 0.f);
}

}  // namespace
}  // namespace sel
