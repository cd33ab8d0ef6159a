#include "snapshot/gl_objects.h"

#include <algorithm>
#include <cmath>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <string>

namespace sel::snapshot_detail {

bool same_camera(const Camera& a, const Camera& b) {
  return a.eye == b.eye && a.look_at == b.look_at && a.up == b.up && a.fov_deg == b.fov_deg;
}

GLuint compile(GLenum type, std::initializer_list<const char*> parts) {
  const GLuint s = glCreateShader(type);
  std::vector<const char*> sources(parts);
  glShaderSource(s, GLsizei(sources.size()), sources.data(), nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[4096];
    glGetShaderInfoLog(s, sizeof log, nullptr, log);
    throw GlError(std::string("snapshot shader does not compile: ") + log);
  }
  return s;
}

GLuint link_program(GLuint vs, GLuint fs) {
  const GLuint p = glCreateProgram();
  glAttachShader(p, vs);
  if (fs) glAttachShader(p, fs);
  glLinkProgram(p);
  glDeleteShader(vs);
  if (fs) glDeleteShader(fs);
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[4096];
    glGetProgramInfoLog(p, sizeof log, nullptr, log);
    throw GlError(std::string("snapshot shaders do not link: ") + log);
  }
  return p;
}

GpuMesh upload_mesh(const Mesh& m, const vec3& origin, std::vector<glm::vec4>* faces,
                    bool uvs) {
  std::vector<uint32_t> order(m.triangles.size());
  for (uint32_t t = 0; t < order.size(); ++t) order[t] = t;
  std::stable_sort(order.begin(), order.end(),
                   [&](uint32_t a, uint32_t b) { return m.material[a] < m.material[b]; });
  std::vector<glm::uvec3> sorted(order.size());
  GpuMesh g;
  for (size_t k = 0; k < order.size(); ++k) {
    sorted[k] = m.triangles[order[k]];
    const uint32_t mat = m.material[order[k]];
    if (faces) {
      const glm::dvec3 a(m.positions[sorted[k].x]), b(m.positions[sorted[k].y]),
          c(m.positions[sorted[k].z]);
      const glm::dvec3 ng = glm::cross(b - a, c - a);
      const double len = glm::length(ng);
      // A triangle of zero area covers no pixel; its entry only has to be finite.
      faces->emplace_back(len > 0 ? vec3(ng / len) : vec3(0.f, 0.f, 1.f), float(mat));
    }
    if (g.ranges.empty() || g.ranges.back().material != mat)
      g.ranges.push_back({GLsizei(3 * k), 0, mat});
    g.ranges.back().count += 3;
  }
  g.triangles = m.triangles.size();
  g.index_count = GLsizei(m.triangles.size() * 3);
  g.has_normals = m.has_normals();
  glGenVertexArrays(1, &g.vao);
  glBindVertexArray(g.vao);
  // One buffer per vertex attribute, bound to the vertex array at `index`.
  const auto attribute = [](GLuint* buffer, GLuint index, const void* data, size_t count,
                            GLint components) {
    glGenBuffers(1, buffer);
    glBindBuffer(GL_ARRAY_BUFFER, *buffer);
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(count * size_t(components) * sizeof(float)), data,
                 GL_STATIC_DRAW);
    glEnableVertexAttribArray(index);
    glVertexAttribPointer(index, components, GL_FLOAT, GL_FALSE,
                          GLsizei(size_t(components) * sizeof(float)), nullptr);
  };
  std::vector<vec3> local(m.positions.size());
  for (size_t v = 0; v < local.size(); ++v) local[v] = m.positions[v] - origin;
  attribute(&g.vbo, 0, local.data(), local.size(), 3);
  if (g.has_normals) attribute(&g.nbo, 1, m.normals.data(), m.normals.size(), 3);
  if (uvs && m.has_uvs()) {
    attribute(&g.ubo, 2, m.uvs.data(), m.uvs.size(), 2);
    g.textured = true;
    if (m.tangents.size() == m.positions.size() && g.has_normals)
      attribute(&g.tbo, 3, m.tangents.data(), m.tangents.size(), 4);
  }
  glGenBuffers(1, &g.ibo);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.ibo);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(sorted.size() * sizeof(glm::uvec3)),
               sorted.data(), GL_STATIC_DRAW);
  glBindVertexArray(0);
  return g;
}

dmat4 look_at(const vec3& eye, const vec3& centre, const vec3& up) {
  return glm::lookAt(dvec3(eye), dvec3(centre), dvec3(up));
}

dmat4 view_matrix(const Camera& c) { return look_at(c.eye, c.look_at, c.up); }

dmat4 projection(float tan_half_fov, float aspect, float near_z) {
  dmat4 p(0.0);
  p[0][0] = 1.0 / (double(tan_half_fov) * aspect);
  p[1][1] = 1.0 / double(tan_half_fov);
  p[2][3] = -1.0;
  p[3][2] = near_z;  // infinite far plane: z_ndc = near / -z_view
  return p;
}

dmat4 projection(const Camera& c, float aspect, float near_z) {
  return projection(std::tan(glm::radians(c.fov_deg) * 0.5f), aspect, std::max(near_z, c.znear));
}

float near_plane_reach(const Camera& c, float aspect, float near_z) {
  const float t = std::tan(glm::radians(c.fov_deg) * 0.5f);
  return 1.01f * std::max(near_z, c.znear) * std::sqrt(1.f + t * t * (1.f + aspect * aspect));
}

void set_back_face_culling(bool on) {
  if (on)
    glEnable(GL_CULL_FACE);
  else
    glDisable(GL_CULL_FACE);
}

dmat4 placed(const mat4& object_to_world, const vec3& origin) {
  return glm::translate(dmat4(object_to_world), dvec3(origin));
}

bool box_in_face(const Bounds& box, const vec3& apex, int f) {
  const vec3 a = kFaces[size_t(f)].axis;
  for (int k = 0; k < 3; ++k) {
    if (a[k] != 0.f) continue;
    vec3 e(0.f);
    e[k] = 1.f;
    for (float sign : {1.f, -1.f}) {
      const vec3 n = a + sign * e;  // the pyramid is where dot(n, x - apex) >= 0 for all four
      if (!box_above_plane(box, n, glm::dot(n, apex))) return false;
    }
  }
  return true;
}

bool face_sees_front(int f, const vec3& normal) {
  const vec3 a = kFaces[size_t(f)].axis;
  const vec3 u = kFaces[size_t(f)].up, v = glm::cross(a, u);
  for (float su : {1.f, -1.f})
    for (float sv : {1.f, -1.f})
      if (glm::dot(a + su * u + sv * v, normal) > 0.f) return true;
  return false;
}

bool cone_meets_face(int f, const vec3& axis, float cos_outer) {
  if (cos_outer <= 0.f) return true;  // a cone of 90 degrees or more meets every face
  const float sin_outer = std::sqrt(std::max(0.f, 1.f - cos_outer * cos_outer));
  const vec3 a = kFaces[size_t(f)].axis;
  for (int k = 0; k < 3; ++k) {
    if (a[k] != 0.f) continue;
    vec3 e(0.f);
    e[k] = 1.f;
    for (float sign : {1.f, -1.f})
      if (glm::dot(glm::normalize(a + sign * e), axis) < -sin_outer) return false;
  }
  return true;
}

bool planar_mirror(const Mesh& mesh, const std::vector<Material>& materials) {
  if (mesh.triangles.empty()) return false;
  for (uint32_t m : mesh.material)
    if (materials[m].type != MaterialType::Mirror) return false;
  Bounds b;
  for (const vec3& p : mesh.positions) b.extend(p);
  const glm::uvec3 t0 = mesh.triangles[0];
  const vec3 n = glm::normalize(glm::cross(mesh.positions[t0.y] - mesh.positions[t0.x],
                                           mesh.positions[t0.z] - mesh.positions[t0.x]));
  if (!is_finite(n)) return false;
  const float tolerance = 1e-4f * glm::length(b.extent());
  for (const glm::uvec3& t : mesh.triangles)
    for (int k = 0; k < 3; ++k)
      if (std::abs(glm::dot(mesh.positions[t[k]] - mesh.positions[t0.x], n)) > tolerance)
        return false;
  return true;
}

MaterialGpu gpu_material(const Material& m) {
  const Reflectances r = reflectances(m);
  MaterialGpu g;
  g.kd_type = glm::vec4(r.kd, float(int(m.type)));
  g.ks_alpha = glm::vec4(r.ks, std::clamp(m.roughness, 0.f, 1.f));
  g.kt_ior = glm::vec4(r.kt, m.ior);
  g.emission_sides = glm::vec4(m.emission, m.two_sided ? 1.f : 0.f);
  return g;
}

MaterialGpu gpu_blend_material(const Material& m) {
  MaterialGpu g;
  g.kd_type = glm::vec4(glm::clamp(m.colour, vec3(0.f), vec3(1.f)), 5.f);
  g.ks_alpha = glm::vec4(std::clamp(m.specularity, 0.f, 1.f), std::clamp(m.metallic, 0.f, 1.f),
                         std::sqrt(std::clamp(m.roughness, 0.f, 1.f)), 0.f);
  g.kt_ior = glm::vec4(vec3(1.f), m.ior);
  g.emission_sides = glm::vec4(m.emission, m.two_sided ? 1.f : 0.f);
  return g;
}

GLuint upload_texture(const Texture& t) {
  static const uint8_t kBlack[4] = {0, 0, 0, 255};
  const bool empty = t.empty();  // samples black, as Texture::sample does
  const int w = empty ? 1 : t.width, h = empty ? 1 : t.height;
  GLint max_size = 0;
  glGetIntegerv(GL_MAX_TEXTURE_SIZE, &max_size);
  if (w > max_size || h > max_size)
    throw GlError("texture " + t.name + " is " + std::to_string(w) + "x" + std::to_string(h) +
                  ", more than this OpenGL's " + std::to_string(max_size) + " texels a side");
  int levels = 1;
  while ((std::max(w, h) >> levels) > 0) ++levels;
  GLuint id = 0;
  glGenTextures(1, &id);
  glBindTexture(GL_TEXTURE_2D, id);
  glTexStorage2D(GL_TEXTURE_2D, levels, t.linear ? GL_RGBA8 : GL_SRGB8_ALPHA8, w, h);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  // Row 0 is the image's top, v = 0, and GL's t = 0 is the first row given: uv needs no flip.
  glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE,
                  empty ? kBlack : t.rgba.data());
  glGenerateMipmap(GL_TEXTURE_2D);
  const auto wrap = [](TextureWrap m) {
    return GLint(m == TextureWrap::kClamp    ? GL_CLAMP_TO_EDGE
                 : m == TextureWrap::kMirror ? GL_MIRRORED_REPEAT
                                             : GL_REPEAT);
  };
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, wrap(t.wrap_u));
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, wrap(t.wrap_v));
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, t.nearest ? GL_NEAREST : GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
  return id;
}

GLuint make_texture_2d(GLenum format, int w, int h, GLenum filter) {
  GLuint t = 0;
  glGenTextures(1, &t);
  glBindTexture(GL_TEXTURE_2D, t);
  glTexStorage2D(GL_TEXTURE_2D, 1, format, w, h);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GLint(filter));
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GLint(filter));
  return t;
}

GLuint make_depth_renderbuffer(int w, int h) {
  GLuint r = 0;
  glGenRenderbuffers(1, &r);
  glBindRenderbuffer(GL_RENDERBUFFER, r);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, w, h);
  return r;
}

void check_framebuffer(const char* what) {
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    throw GlError(std::string("the snapshot's ") + what + " framebuffer is incomplete");
}

void set_pixel_ray(const Program& p, const CameraBasis& basis) {
  glUniform3fv(p.loc("cam_forward"), 1, glm::value_ptr(basis.forward));
  glUniform3fv(p.loc("cam_right"), 1, glm::value_ptr(basis.right));
  glUniform3fv(p.loc("cam_up"), 1, glm::value_ptr(basis.up));
  glUniform2f(p.loc("cam_scale"), basis.tan_half_fov * basis.aspect, basis.tan_half_fov);
  glUniform2f(p.loc("viewport"), float(basis.width), float(basis.height));
}

}  // namespace sel::snapshot_detail
