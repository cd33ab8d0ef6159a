#include "core/shapes.h"

#include <gtest/gtest.h>

#include <map>

namespace sel {
namespace {

vec3 geometric_normal(const Mesh& m, size_t t) {
  const glm::uvec3 i = m.triangles[t];
  return glm::normalize(glm::cross(m.positions[i.y] - m.positions[i.x], m.positions[i.z] - m.positions[i.x]));
}

vec3 centroid(const Mesh& m, size_t t) {
  const glm::uvec3 i = m.triangles[t];
  return (m.positions[i.x] + m.positions[i.y] + m.positions[i.z]) / 3.f;
}

// For a convex shape, every face normal points away from an interior point.
void expect_outward(const Mesh& m, const vec3& inside) {
  for (size_t t = 0; t < m.triangle_count(); ++t)
    ASSERT_GT(glm::dot(geometric_normal(m, t), centroid(m, t) - inside), 0.f) << "triangle " << t;
}

// Watertight and consistently oriented: every directed edge appears once, with its reverse.
void expect_closed_manifold(const Mesh& m) {
  std::map<std::pair<uint32_t, uint32_t>, int> edges;
  for (const glm::uvec3& t : m.triangles)
    for (int k = 0; k < 3; ++k) ++edges[{t[k], t[(k + 1) % 3]}];
  for (const auto& [e, n] : edges) {
    ASSERT_EQ(n, 1) << e.first << "->" << e.second;
    ASSERT_EQ(edges.count({e.second, e.first}), 1u) << "open edge " << e.first << "->" << e.second;
  }
}

void expect_valid(const Mesh& m) {
  ASSERT_EQ(m.material.size(), m.triangles.size());
  if (m.has_normals()) {
    ASSERT_EQ(m.normals.size(), m.positions.size());
  }
  for (const glm::uvec3& t : m.triangles)
    for (int k = 0; k < 3; ++k) ASSERT_LT(t[k], m.positions.size());
}

TEST(Shapes, QuadIsTwoCounterClockwiseTriangles) {
  const Mesh m = make_quad({vec3(0, 0, 0), vec3(1, 0, 0), vec3(1, 1, 0), vec3(0, 1, 0)}, 7);
  expect_valid(m);
  ASSERT_EQ(m.triangle_count(), 2u);
  EXPECT_EQ(m.triangles[0], glm::uvec3(0, 1, 2));
  EXPECT_EQ(m.triangles[1], glm::uvec3(0, 2, 3));
  EXPECT_EQ(geometric_normal(m, 0), vec3(0, 0, 1));
  EXPECT_EQ(geometric_normal(m, 1), vec3(0, 0, 1));
  EXPECT_EQ(m.material, std::vector<uint32_t>({7, 7}));
  EXPECT_DOUBLE_EQ(surface_area(m), 1.0);
}

TEST(Shapes, PolygonMeshFanTriangulatesAndKeepsTheArea) {
  // A convex pentagon; its area by the shoelace formula is an independent oracle.
  const std::vector<vec3> p = {{0, 0, 0}, {2, 0, 0}, {3, 1, 0}, {1, 2, 0}, {-1, 1, 0}};
  double shoelace = 0.0;
  for (size_t i = 0; i < p.size(); ++i) {
    const vec3 &a = p[i], &b = p[(i + 1) % p.size()];
    shoelace += 0.5 * (double(a.x) * b.y - double(b.x) * a.y);
  }
  const std::vector<uint32_t> indices = {0, 1, 2, 3, 4, 4, 3, 2};
  const std::vector<uint32_t> sizes = {5, 3};
  const Mesh m = make_polygon_mesh(p, indices, sizes, 2);
  expect_valid(m);
  ASSERT_EQ(m.triangle_count(), 4u);
  EXPECT_EQ(m.triangles[0], glm::uvec3(0, 1, 2));
  EXPECT_EQ(m.triangles[2], glm::uvec3(0, 3, 4));
  EXPECT_EQ(m.triangles[3], glm::uvec3(4, 3, 2));
  for (size_t t = 0; t < 3; ++t) EXPECT_EQ(geometric_normal(m, t), vec3(0, 0, 1));
  EXPECT_EQ(geometric_normal(m, 3), vec3(0, 0, -1));
  Mesh pentagon = m;
  pentagon.triangles.resize(3);
  EXPECT_NEAR(surface_area(pentagon), shoelace, 1e-9);

  const std::vector<uint32_t> bad = {0, 1, 5};
  const std::vector<uint32_t> three = {3};
  EXPECT_THROW(make_polygon_mesh(p, bad, three), std::invalid_argument);
  const std::vector<uint32_t> two = {2};
  EXPECT_THROW(make_polygon_mesh(p, indices, two), std::invalid_argument);
}

TEST(Shapes, BoxIsClosedOutwardAndExact) {
  const vec3 size(1, 2, 3), centre(4, -1, 2);
  const Mesh m = make_box(size, centre, 3);
  expect_valid(m);
  EXPECT_EQ(m.triangle_count(), 12u);
  EXPECT_FALSE(m.has_normals());  // flat
  expect_closed_manifold(m);
  expect_outward(m, centre);
  EXPECT_NEAR(signed_volume(m), 6.0, 1e-5);
  EXPECT_NEAR(surface_area(m), 2.0 * (2 + 6 + 3), 1e-5);
  Bounds b;
  for (const vec3& p : m.positions) b.extend(p);
  EXPECT_EQ(b.lo, centre - 0.5f * size);
  EXPECT_EQ(b.hi, centre + 0.5f * size);
}

TEST(Shapes, SphereIsClosedOutwardSmoothAndConverges) {
  const float r = 2.f;
  const vec3 c(1, 2, 3);
  const Mesh m = make_sphere(r, c, 64, 32, 1);
  expect_valid(m);
  EXPECT_EQ(m.triangle_count(), size_t(2 * 64 * 31));
  EXPECT_EQ(m.positions.size(), size_t(31 * 64 + 2));
  expect_closed_manifold(m);
  expect_outward(m, c);
  Mesh copy = m;
  EXPECT_EQ(drop_degenerate_triangles(copy), 0u);  // poles are fans, not collapsed quads
  ASSERT_TRUE(m.has_normals());
  for (size_t i = 0; i < m.positions.size(); ++i) {
    EXPECT_NEAR(glm::length(m.positions[i] - c), r, 1e-5f);
    EXPECT_NEAR(glm::length(m.normals[i]), 1.f, 1e-5f);
    EXPECT_LT(glm::length(m.normals[i] - (m.positions[i] - c) / r), 1e-5f);
  }
  // An inscribed polyhedron: volume and area fall short of the sphere's by O(h^2), so doubling
  // the resolution must cut the error by about 4.
  const double volume = 4.0 / 3.0 * M_PI * r * r * r, area = 4.0 * M_PI * r * r;
  const double v_err = volume - signed_volume(m);
  const double v_err_fine = volume - signed_volume(make_sphere(r, c, 128, 64));
  EXPECT_GT(v_err, 0.0);
  EXPECT_LT(v_err / volume, 0.01);
  EXPECT_NEAR(v_err / v_err_fine, 4.0, 0.2);
  const double a_err = area - surface_area(m);
  EXPECT_GT(a_err, 0.0);
  EXPECT_LT(a_err / area, 0.01);
}

TEST(Shapes, CoarsestSphereIsStillClosed) {
  const Mesh m = make_sphere(1.f, vec3(0.f), 3, 2);
  EXPECT_EQ(m.triangle_count(), 6u);  // a triangular bipyramid
  expect_closed_manifold(m);
  expect_outward(m, vec3(0.f));
  EXPECT_GT(signed_volume(m), 0.0);
}

TEST(Shapes, CylinderMatchesThePrismExactly) {
  const float r = 0.5f, h = 3.f;
  const vec3 base(1, -1, 2);
  const int n = 24;
  const Mesh m = make_cylinder(r, h, base, n, true, 5);
  expect_valid(m);
  EXPECT_EQ(m.triangle_count(), size_t(4 * n));
  // Side and caps do not share vertices, so that caps can shade flat.
  EXPECT_EQ(m.positions.size(), size_t(2 * n + 2 * (n + 1)));
  expect_outward(m, base + vec3(0, h / 2, 0));
  // The tessellation is a regular n-gon prism: its volume and area are known exactly.
  const double polygon = 0.5 * n * r * r * std::sin(2.0 * M_PI / n);
  const double side = n * 2.0 * r * std::sin(M_PI / n) * h;
  EXPECT_NEAR(signed_volume(m), polygon * h, 1e-5);
  EXPECT_NEAR(surface_area(m), side + 2.0 * polygon, 1e-5);
  ASSERT_TRUE(m.has_normals());
  size_t up = 0, down = 0, radial = 0;
  for (size_t i = 0; i < m.positions.size(); ++i) {
    const vec3 n_i = m.normals[i];
    const vec3 d = m.positions[i] - base;
    if (n_i == vec3(0, 1, 0)) {
      ++up;
      EXPECT_NEAR(d.y, h, 1e-6f);
    } else if (n_i == vec3(0, -1, 0)) {
      ++down;
      EXPECT_NEAR(d.y, 0.f, 1e-6f);
    } else {
      ++radial;
      EXPECT_NEAR(n_i.y, 0.f, 1e-6f);
      EXPECT_LT(glm::length(n_i - vec3(d.x, 0, d.z) / r), 1e-5f);
    }
  }
  EXPECT_EQ(up, size_t(n + 1));
  EXPECT_EQ(down, size_t(n + 1));
  EXPECT_EQ(radial, size_t(2 * n));

  const Mesh open = make_cylinder(r, h, base, n, false);
  EXPECT_EQ(open.triangle_count(), size_t(2 * n));
  EXPECT_EQ(open.positions.size(), size_t(2 * n));
  EXPECT_NEAR(surface_area(open), side, 1e-5);
}

TEST(Shapes, RepeatMergesOffsetCopies) {
  const Mesh box = make_box(vec3(1.f), vec3(0.f), 4);
  const Mesh m = repeat(box, glm::uvec3(2, 1, 3), vec3(2, 0, 5));
  expect_valid(m);
  EXPECT_EQ(m.triangle_count(), 6 * box.triangle_count());
  EXPECT_EQ(m.positions.size(), 6 * box.positions.size());
  expect_closed_manifold(m);
  EXPECT_NEAR(signed_volume(m), 6.0, 1e-5);
  Bounds b;
  for (const vec3& p : m.positions) b.extend(p);
  EXPECT_EQ(b.lo, vec3(-0.5f));
  EXPECT_EQ(b.hi, vec3(2.5f, 0.5f, 10.5f));
  const Mesh s = repeat(make_sphere(1.f, vec3(0.f), 8, 4), glm::uvec3(3, 1, 1), vec3(3, 0, 0));
  EXPECT_EQ(s.normals.size(), s.positions.size());
}

TEST(Shapes, DropDegenerateTrianglesKeepsMaterialsAligned) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {2, 0, 0}, {NAN, 0, 0}};
  m.triangles = {{0, 1, 2}, {0, 1, 3}, {0, 1, 1}, {0, 1, 4}, {2, 1, 0}};
  m.material = {10, 11, 12, 13, 14};
  EXPECT_EQ(drop_degenerate_triangles(m), 3u);  // collinear, repeated index, NaN vertex
  EXPECT_EQ(m.triangles, std::vector<glm::uvec3>({{0, 1, 2}, {2, 1, 0}}));
  EXPECT_EQ(m.material, std::vector<uint32_t>({10, 14}));
  // Large but valid coordinates must not overflow the area test.
  Mesh big;
  big.positions = {{0, 0, 0}, {1e15f, 0, 0}, {0, 1e15f, 0}};  // |n|^2 = 1e60 overflows a float
  big.triangles = {{0, 1, 2}};
  big.material = {0};
  EXPECT_EQ(drop_degenerate_triangles(big), 0u);
}

}  // namespace
}  // namespace sel
