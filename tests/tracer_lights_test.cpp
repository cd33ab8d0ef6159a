// Light selection: lights are picked in proportion to their power, and the number that picked a
// light comes back uniform on [0, 1) for choosing the point on it.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "tracer/integrator.h"
#include "tracer/lights.h"
#include "tracer_test_scenes.h"

namespace sel {
namespace {

// One object of `n` unit emissive quads (two triangles each), quad i emitting radiance i + 1.
struct LightScene {
  Scene scene;
  std::vector<ObjectGeometry> objects;
  std::vector<ShadingMaterial> materials;
  LightTable table;
};

void make_lights(int n, LightScene* ls) {
  Scene& s = ls->scene;
  Mesh mesh;
  for (int i = 0; i < n; ++i) {
    Material m;
    m.name = "light";
    m.name += std::to_string(i);
    m.type = MaterialType::Light;
    m.emission = vec3(float(i + 1));
    const uint32_t mat = test::add_material(s, m);
    const float x = 2.f * float(i);
    test::add_quad(mesh, {x, 0, 0}, {x + 1, 0, 0}, {x + 1, 0, 1}, {x, 0, 1}, mat);
  }
  s.objects.push_back(test::make_object("lights", std::move(mesh)));
  ls->objects.resize(1);
  ObjectGeometry& og = ls->objects[0];
  og.positions = s.objects[0].mesh.positions.data();
  og.triangles = s.objects[0].mesh.triangles.data();
  og.material = s.objects[0].mesh.material.data();
  for (const Material& m : s.materials) ls->materials.push_back(make_shading_material(m));
  ls->table.build_object_maps(s);
  ls->table.update(s, ls->materials, ls->objects);
}

class LightSelection : public ::testing::TestWithParam<int> {};

TEST_P(LightSelection, FrequenciesFollowPowerAndTheRemainderIsUniform) {
  const int quads = GetParam();
  LightScene ls;
  make_lights(quads, &ls);
  const LightTable& t = ls.table;
  ASSERT_EQ(t.size(), size_t(2 * quads));
  // Power of triangle k: area 0.5 times luminance of emission (k / 2 + 1).
  double total = 0;
  for (int k = 0; k < 2 * quads; ++k) total += 0.5 * double(k / 2 + 1);

  // Evenly spaced numbers: each light's count is its probability times N, up to one.
  constexpr int kN = 1 << 20;
  std::vector<int> count(t.size(), 0);
  std::vector<double> rest_sum(t.size(), 0.0);
  for (int i = 0; i < kN; ++i) {
    float u = (float(i) + 0.5f) / float(kN);
    const uint32_t li = t.select(&u);
    ASSERT_LT(li, t.size());
    ASSERT_GE(u, 0.f);
    ASSERT_LT(u, 1.f);
    ++count[li];
    rest_sum[li] += u;
  }
  for (size_t k = 0; k < t.size(); ++k) {
    const double p = 0.5 * double(k / 2 + 1) / total;
    EXPECT_NEAR(t.select_pdf(uint32_t(k)), p, 1e-6) << k;
    EXPECT_NEAR(double(count[k]), p * kN, 2.0) << "light " << k << " of " << t.size();
    // The remainders of an evenly spaced run are evenly spaced on [0, 1): mean 1/2.
    EXPECT_NEAR(rest_sum[k] / count[k], 0.5, 1.0 / count[k] + 1e-4) << k;
  }
}

// Punctual lights join the triangles, selected by power: a point light 4 pi lum(I), a spot
// 2 pi (1 - cos_outer) lum(I), a directional light lum(E) pi r^2 with r the radius of the
// scene's bounding sphere (half the diagonal of its box).
TEST(LightSelection, PunctualLightsArePickedByTheirPower) {
  LightScene ls;
  make_lights(1, &ls);  // two triangles of area 0.5 and radiance 1: power 0.5 each
  Scene& s = ls.scene;
  const auto add = [&](PunctualType type, vec3 intensity, float outer) {
    PunctualLight l;
    l.type = type;
    l.intensity = intensity;
    l.outer_cone = outer;
    l.track.keys.push_back({0.f, Transform{}});
    s.lights.push_back(l);
  };
  add(PunctualType::kPoint, vec3(0.1f), 0.f);
  add(PunctualType::kSpot, vec3(0.2f), 1.f);
  add(PunctualType::kDirectional, vec3(0.05f), 0.f);
  ls.table.build_object_maps(s);
  ls.table.update(s, ls.materials, ls.objects, s.frame_view(0).lights);
  const LightTable& t = ls.table;
  ASSERT_EQ(t.size(), 5u);
  ASSERT_EQ(t.triangle_count(), 2u);
  ASSERT_TRUE(t.has_punctual());
  // The unit quad at y = 0: its box is 1 x 0 x 1, so r^2 = 2 / 4.
  const double pi = M_PI;
  const double power[5] = {0.5, 0.5, 4 * pi * 0.1, 2 * pi * (1 - std::cos(1.0)) * 0.2,
                           0.05 * pi * 0.5};
  double total = 0;
  for (double p : power) total += p;
  for (uint32_t i = 0; i < 5; ++i) EXPECT_NEAR(t.select_pdf(i), power[i] / total, 1e-6) << i;
  // A light that moves rebuilds the table with its new place; one that stays does not need to.
  Transform moved;
  moved.translate = vec3(3.f, 4.f, 5.f);
  s.lights[0].track.keys.push_back({1.f, moved});
  ls.table.update(s, ls.materials, ls.objects, s.frame_view(1).lights);
  EXPECT_EQ(t.light(2).p0, vec3(3.f, 4.f, 5.f));
  EXPECT_EQ(t.light(2).delta_w, 1.f);
  EXPECT_EQ(t.light(4).directional_w, 1.f);
}

// 3 quads (6 lights) take the branch-free count, 12 quads (24 lights) the binary search.
INSTANTIATE_TEST_SUITE_P(Sizes, LightSelection, ::testing::Values(1, 3, 12));

}  // namespace
}  // namespace sel
