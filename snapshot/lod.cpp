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

}  // namespace sel
