#include "core/shapes.h"

#include <stdexcept>

namespace sel {

namespace {

void fill_material(Mesh& m, uint32_t material) { m.material.assign(m.triangles.size(), material); }

// Point on the unit circle in the xz plane. z = -sin so that increasing angle turns
// counter-clockwise seen from +y, which makes (pole, ring[j], ring[j+1]) face up.
vec3 around(int j, int segments) {
  const float phi = 2.f * kPi * float(j % segments) / float(segments);
  return {std::cos(phi), 0.f, -std::sin(phi)};
}

}  // namespace

Mesh make_quad(const std::array<vec3, 4>& v, uint32_t material) {
  Mesh m;
  m.positions.assign(v.begin(), v.end());
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  fill_material(m, material);
  return m;
}

Mesh make_polygon_mesh(std::span<const vec3> positions, std::span<const uint32_t> indices,
                       std::span<const uint32_t> face_sizes, uint32_t material) {
  Mesh m;
  m.positions.assign(positions.begin(), positions.end());
  size_t triangles = 0;
  for (uint32_t n : face_sizes) {
    if (n < 3) throw std::invalid_argument("make_polygon_mesh: face with fewer than 3 vertices");
    triangles += n - 2;
  }
  m.triangles.reserve(triangles);
  size_t first = 0;
  for (uint32_t n : face_sizes) {
    if (first + n > indices.size()) throw std::invalid_argument("make_polygon_mesh: face sizes exceed indices");
    for (uint32_t k = 0; k < n; ++k)
      if (indices[first + k] >= positions.size())
        throw std::invalid_argument("make_polygon_mesh: vertex index out of range");
    for (uint32_t k = 1; k + 1 < n; ++k)
      m.triangles.push_back({indices[first], indices[first + k], indices[first + k + 1]});
    first += n;
  }
  fill_material(m, material);
  return m;
}

Mesh make_box(const vec3& size, const vec3& centre, uint32_t material) {
  Mesh m;
  const vec3 h = 0.5f * size;
  // Corner i has x from bit 0, y from bit 1, z from bit 2.
  for (int i = 0; i < 8; ++i)
    m.positions.push_back(centre + vec3(i & 1 ? h.x : -h.x, i & 2 ? h.y : -h.y, i & 4 ? h.z : -h.z));
  // Each face as a quad, counter-clockwise seen from outside.
  static constexpr uint32_t kFaces[6][4] = {
      {1, 3, 7, 5},  // +x
      {0, 4, 6, 2},  // -x
      {2, 6, 7, 3},  // +y
      {0, 1, 5, 4},  // -y
      {4, 5, 7, 6},  // +z
      {0, 2, 3, 1},  // -z
  };
  for (const auto& f : kFaces) {
    m.triangles.push_back({f[0], f[1], f[2]});
    m.triangles.push_back({f[0], f[2], f[3]});
  }
  fill_material(m, material);
  return m;
}

Mesh make_sphere(float radius, const vec3& centre, int segments, int rings, uint32_t material) {
  if (segments < 3 || rings < 2) throw std::invalid_argument("make_sphere: too few segments or rings");
  Mesh m;
  const uint32_t s = uint32_t(segments);
  const size_t vertex_count = size_t(rings - 1) * s + 2;
  m.positions.reserve(vertex_count);
  m.normals.reserve(vertex_count);
  auto add = [&](const vec3& n) {
    m.positions.push_back(centre + radius * n);
    m.normals.push_back(n);
  };
  add({0.f, 1.f, 0.f});
  for (int i = 1; i < rings; ++i) {
    const float theta = kPi * float(i) / float(rings);
    const float y = std::cos(theta), r = std::sin(theta);
    for (int j = 0; j < segments; ++j) {
      const vec3 a = around(j, segments);
      add({r * a.x, y, r * a.z});
    }
  }
  add({0.f, -1.f, 0.f});
  const uint32_t south = uint32_t(vertex_count - 1);
  auto ring = [&](int i, uint32_t j) { return 1 + uint32_t(i - 1) * s + j % s; };

  m.triangles.reserve(2 * s * size_t(rings - 1));
  for (uint32_t j = 0; j < s; ++j) m.triangles.push_back({0, ring(1, j), ring(1, j + 1)});
  for (int i = 1; i + 1 < rings; ++i)
    for (uint32_t j = 0; j < s; ++j) {
      const uint32_t a0 = ring(i, j), a1 = ring(i, j + 1), b0 = ring(i + 1, j), b1 = ring(i + 1, j + 1);
      m.triangles.push_back({a0, b0, b1});
      m.triangles.push_back({a0, b1, a1});
    }
  for (uint32_t j = 0; j < s; ++j) m.triangles.push_back({ring(rings - 1, j), south, ring(rings - 1, j + 1)});
  fill_material(m, material);
  return m;
}

Mesh make_cylinder(float radius, float height, const vec3& base, int segments, bool caps,
                   uint32_t material) {
  if (segments < 3) throw std::invalid_argument("make_cylinder: too few segments");
  Mesh m;
  const uint32_t s = uint32_t(segments);
  const vec3 top = base + vec3(0.f, height, 0.f);
  const size_t vertex_count = 2 * size_t(s) + (caps ? 2 * (size_t(s) + 1) : 0);
  m.positions.reserve(vertex_count);
  m.normals.reserve(vertex_count);
  m.triangles.reserve(2 * size_t(s) + (caps ? 2 * size_t(s) : 0));
  auto add = [&](const vec3& p, const vec3& n) {
    m.positions.push_back(p);
    m.normals.push_back(n);
    return uint32_t(m.positions.size() - 1);
  };

  for (uint32_t j = 0; j < s; ++j) {  // side: bottom at 2j, top at 2j + 1
    const vec3 a = around(int(j), segments);
    add(base + radius * a, a);
    add(top + radius * a, a);
  }
  for (uint32_t j = 0; j < s; ++j) {
    const uint32_t b0 = 2 * j, t0 = b0 + 1, b1 = 2 * ((j + 1) % s), t1 = b1 + 1;
    m.triangles.push_back({b0, b1, t1});
    m.triangles.push_back({b0, t1, t0});
  }
  if (caps) {
    for (int side = 0; side < 2; ++side) {
      const vec3 c = side ? top : base;
      const vec3 n(0.f, side ? 1.f : -1.f, 0.f);
      const uint32_t centre = add(c, n);
      for (uint32_t j = 0; j < s; ++j) add(c + radius * around(int(j), segments), n);
      for (uint32_t j = 0; j < s; ++j) {
        const uint32_t r0 = centre + 1 + j, r1 = centre + 1 + (j + 1) % s;
        if (side) m.triangles.push_back({centre, r0, r1});
        else m.triangles.push_back({centre, r1, r0});
      }
    }
  }
  fill_material(m, material);
  return m;
}

Mesh repeat(const Mesh& mesh, const glm::uvec3& count, const vec3& step) {
  const size_t copies = size_t(count.x) * count.y * count.z;
  const size_t nv = mesh.positions.size();
  if (copies * nv > UINT32_MAX) throw std::length_error("repeat: more than 2^32 vertices");
  Mesh m;
  m.positions.reserve(copies * nv);
  m.normals.reserve(mesh.has_normals() ? copies * nv : 0);
  m.triangles.reserve(copies * mesh.triangles.size());
  m.material.reserve(copies * mesh.material.size());
  for (uint32_t k = 0; k < count.z; ++k)
    for (uint32_t j = 0; j < count.y; ++j)
      for (uint32_t i = 0; i < count.x; ++i) {
        const vec3 offset = vec3(float(i), float(j), float(k)) * step;
        const uint32_t first = uint32_t(m.positions.size());
        for (const vec3& p : mesh.positions) m.positions.push_back(p + offset);
        m.normals.insert(m.normals.end(), mesh.normals.begin(), mesh.normals.end());
        m.uvs.insert(m.uvs.end(), mesh.uvs.begin(), mesh.uvs.end());
        m.tangents.insert(m.tangents.end(), mesh.tangents.begin(), mesh.tangents.end());
        for (const glm::uvec3& t : mesh.triangles) m.triangles.push_back(t + first);
        m.material.insert(m.material.end(), mesh.material.begin(), mesh.material.end());
      }
  return m;
}

size_t drop_degenerate_triangles(Mesh& mesh) {
  size_t kept = 0;
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    const glm::uvec3 t = mesh.triangles[i];
    const vec3 &a = mesh.positions[t.x], &b = mesh.positions[t.y], &c = mesh.positions[t.z];
    // A normal that is zero or not finite cannot be normalised: the triangle has no front.
    // Doubles, so that large but valid coordinates do not overflow the squared length.
    const glm::dvec3 n = glm::cross(glm::dvec3(b - a), glm::dvec3(c - a));
    const double len2 = glm::dot(n, n);
    if (!(len2 > 0.0) || !std::isfinite(len2) || !is_finite(a) || !is_finite(b) || !is_finite(c))
      continue;
    mesh.triangles[kept] = t;
    if (!mesh.material.empty()) mesh.material[kept] = mesh.material[i];
    ++kept;
  }
  const size_t dropped = mesh.triangles.size() - kept;
  mesh.triangles.resize(kept);
  if (!mesh.material.empty()) mesh.material.resize(kept);
  return dropped;
}

double signed_volume(const Mesh& mesh) {
  double v = 0.0;
  for (const glm::uvec3& t : mesh.triangles) {
    const glm::dvec3 a(mesh.positions[t.x]), b(mesh.positions[t.y]), c(mesh.positions[t.z]);
    v += glm::dot(a, glm::cross(b, c));
  }
  return v / 6.0;
}

double surface_area(const Mesh& mesh) {
  double area = 0.0;
  for (const glm::uvec3& t : mesh.triangles) {
    const glm::dvec3 a(mesh.positions[t.x]), b(mesh.positions[t.y]), c(mesh.positions[t.z]);
    area += 0.5 * glm::length(glm::cross(b - a, c - a));
  }
  return area;
}

}  // namespace sel
