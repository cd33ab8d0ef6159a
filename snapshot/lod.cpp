#include "snapshot/lod.h"

#include <algorithm>
#include <unordered_map>

namespace sel {

Mesh cluster_vertices(const Mesh& mesh, int cells) {
  Mesh out;
  const auto unchanged = [&] {
    out.positions = mesh.positions;
    out.triangles = mesh.triangles;
    out.material = mesh.material;
    return out;
  };
  if (cells < 1) return unchanged();
  Bounds b;
  for (const vec3& p : mesh.positions) b.extend(p);
  const vec3 e = b.extent();
  const float cell = std::max({e.x, e.y, e.z}) / float(cells);
  if (!(cell > 0.f)) return unchanged();
  const float inv = 1.f / cell;
  std::unordered_map<uint64_t, uint32_t> cell_index;
  std::vector<vec3> sum;
  std::vector<uint32_t> count, remap(mesh.positions.size());
  for (size_t v = 0; v < mesh.positions.size(); ++v) {
    const glm::uvec3 c = glm::uvec3(glm::clamp((mesh.positions[v] - b.lo) * inv, vec3(0.f),
                                               vec3(float(cells))));
    const uint64_t key = (uint64_t(c.x) << 42) | (uint64_t(c.y) << 21) | uint64_t(c.z);
    auto [it, fresh] = cell_index.try_emplace(key, uint32_t(sum.size()));
    if (fresh) {
      sum.push_back(vec3(0.f));
      count.push_back(0);
    }
    sum[it->second] += mesh.positions[v];
    ++count[it->second];
    remap[v] = it->second;
  }
  out.positions.resize(sum.size());
  for (size_t i = 0; i < sum.size(); ++i) out.positions[i] = sum[i] / float(count[i]);
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    const glm::uvec3 t = mesh.triangles[i];
    const glm::uvec3 r(remap[t.x], remap[t.y], remap[t.z]);
    if (r.x == r.y || r.y == r.z || r.x == r.z) continue;
    out.triangles.push_back(r);
    out.material.push_back(mesh.material[i]);
  }
  return out;
}

bool closed_outward(const Mesh& mesh) {
  if (mesh.triangles.empty()) return false;
  const size_t nv = mesh.positions.size();
  // Weld by exact position (generated and exported meshes repeat vertices at uv and normal
  // seams): sort the vertices by position, and each run of equal ones takes its first's index.
  // Sorting beat hash maps 3 to 1 on the kitchen's 40k-triangle fruit.
  std::vector<uint32_t> order(nv), weld(nv);
  for (uint32_t v = 0; v < nv; ++v) order[v] = v;
  const auto less = [&](uint32_t a, uint32_t b) {
    const vec3 &p = mesh.positions[a], &q = mesh.positions[b];
    return p.x != q.x ? p.x < q.x : p.y != q.y ? p.y < q.y : p.z < q.z;
  };
  std::sort(order.begin(), order.end(), less);
  for (size_t k = 0; k < nv; ++k)
    weld[order[k]] = k > 0 && mesh.positions[order[k]] == mesh.positions[order[k - 1]]
                         ? weld[order[k - 1]]
                         : order[k];
  // Each directed edge once, and its reverse once.
  std::vector<uint64_t> edges;
  edges.reserve(mesh.triangles.size() * 3);
  double volume6 = 0;
  for (const glm::uvec3& t : mesh.triangles) {
    if (t.x >= nv || t.y >= nv || t.z >= nv) return false;
    const uint32_t a = weld[t.x], b = weld[t.y], c = weld[t.z];
    const glm::dvec3 pa(mesh.positions[a]), pb(mesh.positions[b]), pc(mesh.positions[c]);
    const glm::dvec3 n = glm::cross(pb - pa, pc - pa);
    if (a == b || b == c || c == a || glm::dot(n, n) == 0.0) continue;  // covers no pixel
    volume6 += glm::dot(pa, glm::cross(pb, pc));
    // The undirected edge (lower index in the high bits, vertex indices < 2^31), its direction
    // in bit 0.
    for (const auto [u, v] : {std::pair{a, b}, std::pair{b, c}, std::pair{c, a}})
      edges.push_back(u < v ? (uint64_t(u) << 32) | (uint64_t(v) << 1)
                            : (uint64_t(v) << 32) | (uint64_t(u) << 1) | 1u);
  }
  if (edges.empty() || nv >= (size_t(1) << 31)) return false;
  std::sort(edges.begin(), edges.end());
  // Sorted, each undirected edge must be exactly a pair: one each way.
  if (edges.size() % 2) return false;
  for (size_t k = 0; k < edges.size(); k += 2)
    if ((edges[k] | 1u) != edges[k + 1] || (edges[k] & 1u) ||
        (k + 2 < edges.size() && (edges[k + 2] >> 1) == (edges[k] >> 1)))
      return false;
  return volume6 > 0.0;
}

}  // namespace sel
