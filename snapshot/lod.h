// Coarse meshes for the passes that see the scene from elsewhere (shadow maps, environment
// maps): at 256 texels per cube face a 40k-triangle fruit casts the same shadow as a 1k one,
// and llvmpipe's cost is per triangle. Vertex clustering (Rossignac and Borrel 1993): vertices
// snap to the mean of their cell in a grid over the mesh's bounds, and triangles whose corners
// share a cell disappear.
#pragma once

#include <cstdint>
#include <vector>

#include "core/scene.h"

namespace sel {

// The mesh clustered on a grid of `cells` cells along the longest side of its bounds, without
// normals; triangles keep their materials. A mesh whose bounds are a point, or cells < 1, comes
// back unchanged.
Mesh cluster_vertices(const Mesh& mesh, int cells);

// Whether the mesh bounds a solid with its front faces (counter-clockwise) outside: with
// vertices welded by position, every edge of a triangle of non-zero area is shared by exactly
// one other such triangle, which runs it the other way, and the enclosed volume is positive. A
// viewer outside such a solid never has a back face as the nearest surface (a ray from outside
// enters through a front face), so the primary passes may cull its back faces unchanged.
bool closed_outward(const Mesh& mesh);

}  // namespace sel
