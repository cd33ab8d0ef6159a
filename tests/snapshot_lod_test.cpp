// Vertex clustering for the shadow and environment maps' coarse meshes, and the closed-solid
// test that lets the primary passes cull back faces.
#include <gtest/gtest.h>

#include <cmath>

#include "core/shapes.h"
#include "snapshot/lod.h"

namespace sel {
namespace {

TEST(SnapshotLod, ClusteredSphereStaysOnTheSphere) {
  Mesh sphere = make_sphere(1.f, vec3(0.f), 128, 64, 3);
  const int cells = 8;
  const Mesh coarse = cluster_vertices(sphere, cells);
  EXPECT_LT(coarse.triangles.size(), sphere.triangles.size() / 10);
  EXPECT_GT(coarse.triangles.size(), 100u);
  EXPECT_TRUE(coarse.normals.empty());
  ASSERT_EQ(coarse.material.size(), coarse.triangles.size());
  for (uint32_t m : coarse.material) EXPECT_EQ(m, 3u);
  // Each vertex is the mean of sphere points in one cell of side 2 / 8: inside the cell, so
  // within a cell's diagonal of the sphere (means of points on a curved patch sit inside it).
  const float diagonal = std::sqrt(3.f) * 2.f / float(cells);
  for (const vec3& p : coarse.positions) {
    EXPECT_LE(glm::length(p), 1.f + 1e-5f);
    EXPECT_GE(glm::length(p), 1.f - diagonal);
  }
  for (const glm::uvec3& t : coarse.triangles) {
    EXPECT_NE(t.x, t.y);
    EXPECT_NE(t.y, t.z);
    EXPECT_NE(t.x, t.z);
    ASSERT_LT(std::max({t.x, t.y, t.z}), coarse.positions.size());
  }
}

TEST(SnapshotLod, FinerGridsKeepMore) {
  const Mesh sphere = make_sphere(1.f, vec3(0.f), 128, 64);
  EXPECT_LT(cluster_vertices(sphere, 4).triangles.size(),
            cluster_vertices(sphere, 16).triangles.size());
  // A grid finer than the tessellation merges nothing.
  EXPECT_EQ(cluster_vertices(sphere, 100000).triangles.size(), sphere.triangles.size());
}

TEST(SnapshotLod, DegenerateInputComesBackUnchanged) {
  const Mesh sphere = make_sphere(1.f, vec3(0.f), 16, 8);
  EXPECT_EQ(cluster_vertices(sphere, 0).triangles, sphere.triangles);
  Mesh point;
  point.positions = {vec3(1.f), vec3(1.f), vec3(1.f)};
  point.triangles = {{0, 1, 2}};
  point.material = {0};
  EXPECT_EQ(cluster_vertices(point, 8).triangles, point.triangles);
}

TEST(ClosedOutward, SolidsWithOutwardFacesPassAndOthersDoNot) {
  // The generated solids: a sphere (seam and pole vertices repeated), a box, a cylinder.
  EXPECT_TRUE(closed_outward(make_sphere(1.f, vec3(0.3f), 64, 32)));
  EXPECT_TRUE(closed_outward(make_box(vec3(1.f, 2.f, 3.f), vec3(-1.f))));
  EXPECT_TRUE(closed_outward(make_cylinder(0.5f, 2.f)));  // caps repeat the rim's vertices
  EXPECT_FALSE(closed_outward(make_cylinder(0.5f, 2.f, vec3(0.f), 32, false)));  // a tube
  const Mesh box = make_box(vec3(1.f));
  // Turned inside out (every winding reversed): closed, but its front faces look inwards.
  Mesh inverted = box;
  for (glm::uvec3& t : inverted.triangles) std::swap(t.y, t.z);
  EXPECT_FALSE(closed_outward(inverted));
  // A hole: one triangle missing.
  Mesh open = box;
  open.triangles.pop_back();
  open.material.pop_back();
  EXPECT_FALSE(closed_outward(open));
  // One triangle turned over: its edges run the same way as its neighbours'.
  Mesh flipped = box;
  std::swap(flipped.triangles[0].y, flipped.triangles[0].z);
  EXPECT_FALSE(closed_outward(flipped));
  // A single quad (a wall, seen from both sides) and a face doubled.
  EXPECT_FALSE(closed_outward(
      make_quad({vec3(0.f), vec3(1.f, 0.f, 0.f), vec3(1.f, 1.f, 0.f), vec3(0.f, 1.f, 0.f)})));
  Mesh doubled = box;
  doubled.triangles.push_back(box.triangles[0]);
  doubled.material.push_back(box.material[0]);
  EXPECT_FALSE(closed_outward(doubled));
  EXPECT_FALSE(closed_outward(Mesh{}));
}

}  // namespace
}  // namespace sel
