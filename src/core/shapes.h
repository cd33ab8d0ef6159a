// Mesh generators for the scene format's built-in shapes. Every generated triangle is
// counter-clockwise seen from outside (geometric normal normalize(cross(b - a, c - a)) points
// outwards), and closed shapes are watertight where their normals allow it.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "core/scene.h"

namespace sel {

// Two triangles (0,1,2), (0,2,3); no shading normals.
Mesh make_quad(const std::array<vec3, 4>& vertices, uint32_t material = 0);

// Polygons given as `face_sizes` consecutive runs of `indices`, each fan-triangulated from its
// first vertex. Throws std::invalid_argument for a face of fewer than 3 vertices or an index out
// of range (the loader validates first, so this only guards programming errors).
Mesh make_polygon_mesh(std::span<const vec3> positions, std::span<const uint32_t> indices,
                       std::span<const uint32_t> face_sizes, uint32_t material = 0);

// Axis-aligned box: 8 shared corners, 12 triangles, no shading normals (so it shades flat).
Mesh make_box(const vec3& size, const vec3& centre = vec3(0.f), uint32_t material = 0);

// UV sphere about +y with smooth normals: `rings` >= 2 latitude bands, `segments` >= 3 around.
// The poles are single vertices with fans, so no triangle is degenerate:
// 2 * segments * (rings - 1) triangles.
Mesh make_sphere(float radius, const vec3& centre = vec3(0.f), int segments = 32, int rings = 16,
                 uint32_t material = 0);

// Cylinder along +y from `base`, smooth side normals. Caps are flat, so their rim vertices are
// duplicates of the side's with the cap normal: 2 * segments side triangles plus segments per cap.
Mesh make_cylinder(float radius, float height, const vec3& base = vec3(0.f), int segments = 32,
                   bool caps = true, uint32_t material = 0);

// count.x * count.y * count.z copies of `mesh`, copy (i, j, k) offset by (i, j, k) * step, merged
// into one mesh.
Mesh repeat(const Mesh& mesh, const glm::uvec3& count, const vec3& step);

// Removes triangles with zero area or non-finite vertices; returns how many were removed.
size_t drop_degenerate_triangles(Mesh& mesh);

// Sum over triangles of dot(a, cross(b, c)) / 6: the enclosed volume of a closed mesh by the
// divergence theorem, positive when the faces point outwards.
double signed_volume(const Mesh& mesh);
double surface_area(const Mesh& mesh);

}  // namespace sel
