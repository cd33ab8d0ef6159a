// Vertex clustering for the shadow and environment maps' coarse meshes.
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

}  // namespace
}  // namespace sel
