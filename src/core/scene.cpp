#include "core/scene.h"

#include <cmath>
#include <algorithm>
#include <glm/gtc/matrix_transform.hpp>

namespace sel {

Reflectances reflectances(const Material& m) {
  const vec3 c = glm::clamp(m.colour, vec3(0.f), vec3(1.f));
  const float spec = std::clamp(m.specularity, 0.f, 1.f);
  Reflectances r;
  switch (m.type) {
    case MaterialType::Plastic: {
      // metallic 0 leaves Radiance's plastic bit for bit: c (1 - s) 1 and s 1 + c 0.
      const float metal = std::clamp(m.metallic, 0.f, 1.f);
      r.kd = c * (1.f - spec) * (1.f - metal);
      r.ks = vec3(spec * (1.f - metal)) + c * metal;
      break;
    }
    case MaterialType::Metal:
      r.kd = c * (1.f - spec);
      r.ks = c * spec;
      break;
    case MaterialType::Mirror:
      r.ks = c;
      break;
    case MaterialType::Glass:
      r.kt = c;
      break;
    case MaterialType::Light:
      break;
  }
  return r;
}

const char* material_type_name(MaterialType t) {
  switch (t) {
    case MaterialType::Plastic:
      return "plastic";
    case MaterialType::Metal:
      return "metal";
    case MaterialType::Glass:
      return "glass";
    case MaterialType::Mirror:
      return "mirror";
    case MaterialType::Light:
      return "light";
  }
  return "unknown";
}

mat4 Transform::matrix() const {
  mat4 m = glm::translate(mat4(1.f), translate);
  m = m * glm::mat4_cast(glm::normalize(rotate));
  return glm::scale(m, scale);
}

Transform Transform::from_matrix(const mat4& m, float* shear) {
  Transform t;
  t.translate = vec3(m[3]);
  mat3 r(m);
  t.scale = vec3(glm::length(r[0]), glm::length(r[1]), glm::length(r[2]));
  if (glm::determinant(r) < 0.f) t.scale.x = -t.scale.x;
  for (int i = 0; i < 3; ++i) r[i] = t.scale[i] != 0.f ? r[i] / t.scale[i] : vec3(0.f);
  if (shear)
    *shear = std::max({std::abs(glm::dot(r[0], r[1])), std::abs(glm::dot(r[0], r[2])),
                       std::abs(glm::dot(r[1], r[2]))});
  t.rotate = glm::quat_cast(r);
  const float len = glm::length(t.rotate);
  // A zero scale (an animation hiding an object) leaves no rotation to recover.
  t.rotate = len > 0.f && std::isfinite(len) ? t.rotate / len : quat(1.f, 0.f, 0.f, 0.f);
  return t;
}

namespace {

// Index of the last key whose frame is <= t, and the blend weight towards the next key.
template <class Key>
std::pair<size_t, float> locate(const std::vector<Key>& keys, float t) {
  if (keys.size() < 2 || t <= keys.front().frame) return {0, 0.f};
  if (t >= keys.back().frame) return {keys.size() - 1, 0.f};
  auto it = std::upper_bound(keys.begin(), keys.end(), t,
                             [](float v, const Key& k) { return v < k.frame; });
  const size_t i = static_cast<size_t>(it - keys.begin()) - 1;
  const float span = keys[i + 1].frame - keys[i].frame;
  return {i, (t - keys[i].frame) / span};
}

}  // namespace

Transform TransformTrack::at(float frame) const {
  if (keys.empty()) return {};
  auto [i, w] = locate(keys, frame);
  if (w == 0.f) return keys[i].transform;
  const Transform& a = keys[i].transform;
  const Transform& b = keys[i + 1].transform;
  Transform r;
  r.translate = glm::mix(a.translate, b.translate, w);
  r.scale = glm::mix(a.scale, b.scale, w);
  r.rotate = glm::slerp(glm::normalize(a.rotate), glm::normalize(b.rotate), w);
  return r;
}

Camera CameraTrack::at(float frame) const {
  if (keys.empty()) return {};
  auto [i, w] = locate(keys, frame);
  if (w == 0.f) return keys[i].camera;
  const Camera& a = keys[i].camera;
  const Camera& b = keys[i + 1].camera;
  Camera c;
  c.eye = glm::mix(a.eye, b.eye, w);
  c.look_at = glm::mix(a.look_at, b.look_at, w);
  c.up = glm::mix(a.up, b.up, w);
  c.fov_deg = glm::mix(a.fov_deg, b.fov_deg, w);
  c.znear = glm::mix(a.znear, b.znear, w);
  return c;
}

CameraBasis::CameraBasis(const Camera& c, int w, int h) : eye(c.eye), width(w), height(h) {
  forward = glm::normalize(c.look_at - c.eye);
  right = glm::normalize(glm::cross(forward, c.up));
  up = glm::cross(right, forward);
  tan_half_fov = std::tan(glm::radians(c.fov_deg) * 0.5f);
  aspect = float(w) / float(h);
  znear = c.znear;
}

vec2 CameraBasis::project(const vec3& p) const {
  const vec3 d = p - eye;
  const float z = glm::dot(d, forward);
  const float sx = glm::dot(d, right) / (z * tan_half_fov * aspect);
  const float sy = glm::dot(d, up) / (z * tan_half_fov);
  return {(sx + 1.f) * 0.5f * float(width), (1.f - sy) * 0.5f * float(height)};
}

size_t Scene::triangle_count() const {
  size_t n = 0;
  for (const Object& o : objects) n += o.mesh.triangle_count();
  return n;
}

size_t Scene::emissive_triangle_count() const {
  size_t n = 0;
  for (const Object& o : objects)
    for (uint32_t m : o.mesh.material) n += materials[m].emissive() ? 1 : 0;
  return n;
}

bool Scene::animated() const {
  if (camera.animated()) return true;
  if (std::any_of(lights.begin(), lights.end(),
                  [](const PunctualLight& l) { return l.animated(); }))
    return true;
  return std::any_of(objects.begin(), objects.end(), [](const Object& o) { return o.animated(); });
}

const Texture* material_texture(const std::vector<Texture>& textures, int32_t index) {
  if (index < 0 || size_t(index) >= textures.size() || textures[size_t(index)].empty())
    return nullptr;
  return &textures[size_t(index)];
}

Material single_material(const std::vector<Texture>& textures, const Material& m) {
  Material out = m;
  if (m.type != MaterialType::Plastic || !m.blended()) return out;
  if (const Texture* t = material_texture(textures, m.metal_rough_texture)) {
    const vec3 mean = t->mean();
    out.metallic *= mean.b;
    out.roughness *= mean.g * mean.g;
  }
  if (const Texture* t = material_texture(textures, m.transmission_texture))
    out.transmission *= t->mean().r;
  out.metal_rough_texture = out.transmission_texture = out.normal_texture = -1;
  if ((1.f - out.metallic) * out.transmission >= 0.5f) {
    out.type = MaterialType::Glass;
  } else if (out.metallic >= 0.5f) {
    // A metal, whose colour (and colour texture) is its specular reflectance.
    out.type = MaterialType::Metal;
    out.specularity = 1.f;
  }
  if (out.type != MaterialType::Plastic) out.metallic = 0.f;
  out.transmission = 0.f;
  return out;
}

Material with_texture_means(const std::vector<Texture>& textures, Material m) {
  if (const Texture* t = material_texture(textures, m.colour_texture)) m.colour *= t->mean();
  if (const Texture* t = material_texture(textures, m.emission_texture)) m.emission *= t->mean();
  return m;
}

Material mean_material(const std::vector<Texture>& textures, const Material& m) {
  return with_texture_means(textures, single_material(textures, m));
}

const char* punctual_type_name(PunctualType t) {
  switch (t) {
    case PunctualType::kPoint:
      return "point";
    case PunctualType::kSpot:
      return "spot";
    case PunctualType::kDirectional:
      return "directional";
  }
  return "?";
}

double Scene::emitted_power(int frame) const {
  std::vector<double> radiance(materials.size(), -1.0);
  double power = 0;
  for (const Object& o : objects) {
    const mat4 m = o.track.at(float(frame)).matrix();
    const Mesh& mesh = o.mesh;
    for (size_t t = 0; t < mesh.triangles.size(); ++t) {
      const uint32_t mi = mesh.material[t];
      const Material& mat = materials[mi];
      if (!mat.emissive()) continue;
      if (radiance[mi] < 0.0) {
        const Material mean = mean_material(textures, mat);
        radiance[mi] = double(luminance(mean.emission)) * (mat.two_sided ? 2.0 : 1.0);
      }
      const glm::uvec3 tri = mesh.triangles[t];
      const vec3 a = vec3(m * vec4(mesh.positions[tri.x], 1.f));
      const vec3 b = vec3(m * vec4(mesh.positions[tri.y], 1.f));
      const vec3 c = vec3(m * vec4(mesh.positions[tri.z], 1.f));
      const double area = 0.5 * double(glm::length(glm::cross(b - a, c - a)));
      power += area * double(kPi) * radiance[mi];
    }
  }
  return power;
}

Bounds Scene::bounds(int frame, bool with_studio) const {
  Bounds b;
  for (const Object& o : objects) {
    if (o.studio && !with_studio) continue;
    const mat4 m = o.track.at(float(frame)).matrix();
    for (const vec3& p : o.mesh.positions) b.extend(vec3(m * vec4(p, 1.f)));
  }
  return b;
}

FrameView Scene::frame_view(int frame) const {
  FrameView v;
  v.frame = frame;
  v.time_s = float(frame) / fps;
  const float t = float(frame);
  const float tp = frame > 0 ? float(frame - 1) : t;
  v.camera = camera.at(t);
  v.prev_camera = camera.at(tp);
  v.object_to_world.reserve(objects.size());
  v.prev_object_to_world.reserve(objects.size());
  for (const Object& o : objects) {
    v.object_to_world.push_back(o.track.at(t).matrix());
    v.prev_object_to_world.push_back(o.track.at(tp).matrix());
  }
  v.lights.reserve(lights.size());
  for (const PunctualLight& l : lights) {
    const Transform tr = l.track.at(t);
    PunctualLightView lv;
    lv.type = l.type;
    lv.position = tr.translate;
    const vec3 d = glm::normalize(tr.rotate) * vec3(0.f, 0.f, -1.f);
    lv.direction = is_finite(d) && glm::dot(d, d) > 0.f ? glm::normalize(d) : vec3(0.f, 0.f, -1.f);
    lv.intensity = l.intensity;
    if (l.type == PunctualType::kSpot) {
      lv.cos_inner = spot_cos_full(l.inner_cone, l.outer_cone);
      lv.cos_outer = std::cos(l.outer_cone);
    } else {
      lv.cos_inner = -1.f;  // no cone: every direction at full intensity
      lv.cos_outer = -2.f;
    }
    v.lights.push_back(lv);
  }
  return v;
}

}  // namespace sel

namespace sel {

void compute_tangents(Mesh* mesh) {
  Mesh& m = *mesh;
  m.tangents.clear();
  const size_t n = m.positions.size();
  if (!m.has_normals() || !m.has_uvs() || m.normals.size() != n || m.uvs.size() != n) return;
  std::vector<glm::dvec3> t(n, glm::dvec3(0.0)), b(n, glm::dvec3(0.0));
  for (const glm::uvec3& tri : m.triangles) {
    const uint32_t v[3] = {tri.x, tri.y, tri.z};
    if (v[0] >= n || v[1] >= n || v[2] >= n) continue;
    const glm::dvec3 p0(m.positions[v[0]]), p1(m.positions[v[1]]), p2(m.positions[v[2]]);
    // v flipped, so that the bitangent follows decreasing glTF v (up in the image).
    const glm::dvec2 w0(m.uvs[v[0]].x, -m.uvs[v[0]].y), w1(m.uvs[v[1]].x, -m.uvs[v[1]].y),
        w2(m.uvs[v[2]].x, -m.uvs[v[2]].y);
    const glm::dvec3 e1 = p1 - p0, e2 = p2 - p0;
    const glm::dvec2 d1 = w1 - w0, d2 = w2 - w0;
    const double det = d1.x * d2.y - d2.x * d1.y;
    if (!(std::abs(det) > 0.0) || !std::isfinite(det)) continue;
    glm::dvec3 ft = (e1 * d2.y - e2 * d1.y) / det;
    glm::dvec3 fb = (e2 * d1.x - e1 * d2.x) / det;
    const double lt = glm::length(ft), lb = glm::length(fb);
    if (!(lt > 0.0) || !(lb > 0.0) || !std::isfinite(lt) || !std::isfinite(lb)) continue;
    ft /= lt, fb /= lb;
    const glm::dvec3 p[3] = {p0, p1, p2};
    for (int k = 0; k < 3; ++k) {
      const glm::dvec3 a = p[(k + 1) % 3] - p[k], c = p[(k + 2) % 3] - p[k];
      const double la = glm::length(a), lc = glm::length(c);
      if (!(la > 0.0) || !(lc > 0.0)) continue;
      const double angle = std::acos(std::clamp(glm::dot(a, c) / (la * lc), -1.0, 1.0));
      t[v[k]] += angle * ft;
      b[v[k]] += angle * fb;
    }
  }
  m.tangents.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const glm::dvec3 nn(m.normals[i]);
    glm::dvec3 tt = t[i] - nn * glm::dot(nn, t[i]);
    const double len = glm::length(tt);
    if (!(len > 1e-12) || !std::isfinite(len)) {
      // No uv gradient here: any tangent in the plane, right-handed.
      const glm::dvec3 axis = std::abs(nn.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
      tt = glm::normalize(axis - nn * glm::dot(nn, axis));
      m.tangents[i] = glm::vec4(vec3(tt), 1.f);
      continue;
    }
    tt /= len;
    const double w = glm::dot(glm::cross(nn, tt), b[i]) < 0.0 ? -1.0 : 1.0;
    m.tangents[i] = glm::vec4(vec3(tt), float(w));
  }
}

}  // namespace sel
