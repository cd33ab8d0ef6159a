#include "snapshot/snapshot.h"

#define GL_GLEXT_PROTOTYPES
#include <GL/gl.h>
#include <GL/glext.h>
#include <GL/osmesa.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <string>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/timing.h"
#include "snapshot/gl_context.h"
#include "snapshot/lod.h"
#include "snapshot/preview_lights.h"
#include "snapshot/shaders.h"

namespace sel {

using glm::dmat4;
using glm::dvec3;

namespace {

constexpr uint32_t kBackgroundCode = 0xffffffffu;  // shaders.h's kGbufferCodes

bool same_camera(const Camera& a, const Camera& b) {
  return a.eye == b.eye && a.look_at == b.look_at && a.up == b.up && a.fov_deg == b.fov_deg;
}

// The shadow and environment maps draw each object at the coarsest of these levels whose
// clustering cell spans at most kLodTexels of their texels where the object is: the mesh
// itself (never for meshes over kExactBelow triangles), then vertex clusterings on grids of
// this many cells along its longest side, each kept only if it has at most 3/4 of the previous
// level's triangles.
constexpr int kLodCells[] = {24, 10, 4};
constexpr float kLodTexels = 2.f;
constexpr size_t kExactBelow = 256;
// Back faces are culled only for closed meshes this large: llvmpipe sets up every triangle it
// is given, and the kitchen's fruit (40k triangles over a few hundred pixels each) took 11 of
// its G-buffer pass's 55 ms in back faces; a box gains nothing and is not worth the check.
constexpr size_t kCullFrom = 1024;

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

// What a material's alpha mask (Material::alpha_cutoff) does to one mesh's draw of it: nothing,
// a per-fragment test (the mesh has uvs and the material a colour texture), or hide it all (a
// factor below the cutoff, or without uvs a texture whose mean alpha is, as the tracer decides).
enum class RangeAlpha : uint8_t { kOpaque, kMasked, kHidden };

struct DrawRange {
  GLsizei first = 0;  // in indices
  GLsizei count = 0;
  uint32_t material = 0;
  RangeAlpha alpha = RangeAlpha::kOpaque;
  // kMasked by BLEND's coverage (the shader's dither); `cover` is its alpha factor, with the
  // texture's mean alpha folded in where the mesh has no uvs to read the texture by.
  bool dither = false;
  float cover = 1.f;
  bool sample_map = false;  // the colour texture's alpha is read per fragment
};

struct GpuMesh {
  GLuint vao = 0, vbo = 0, nbo = 0, ubo = 0, tbo = 0, ibo = 0;
  GLsizei index_count = 0;
  size_t triangles = 0;
  std::vector<DrawRange> ranges;  // triangles sorted by material, one draw per material
  bool has_normals = false;
  bool textured = false;  // has uvs (uploaded) and a material with a texture
  // Some range is not kOpaque: every pass draws the full mesh (a coarse LOD has no uvs to test,
  // and would cast a solid shadow) with its MASKED programs, range by range.
  bool masked = false;
  // A closed solid with outward front faces (closed_outward), checked for meshes of at least
  // kCullFrom triangles: the G-buffer and mirror passes may cull its back faces.
  bool closed = false;
};

// `faces`, if given, gets each triangle's object-space geometric normal and material, in the
// order of the index buffer (the deferred pass finds them by face index). `uvs`: upload the
// mesh's uvs (only meshes drawn with a texture need them).
GpuMesh upload_mesh(const Mesh& m, const vec3& origin, std::vector<glm::vec4>* faces = nullptr,
                    bool uvs = false) {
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

// Right-handed look-at and a reversed-Z perspective (depth 1 at near, 0 at far, float depth
// buffer): precision relative to distance everywhere, so coplanar-looking layers a thousandth
// of the scene apart (the Cornell light under its ceiling) still sort.
// Cameras and their products with object transforms are made in double and rounded once: far
// from the origin (1e5), a float view matrix's translation cancels against the vertices' and
// leaves depth wrong by an ulp of 1e5 (0.008), 0.2 % of a room-sized depth.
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

// The camera's own near plane (glTF's znear) clips what is nearer, as the tracer's camera rays
// start there; otherwise near_z.
dmat4 projection(const Camera& c, float aspect, float near_z) {
  return projection(std::tan(glm::radians(c.fov_deg) * 0.5f), aspect, std::max(near_z, c.znear));
}

// How far from the eye the near plane of projection(c, aspect, near_z) reaches: the distance of
// its frustum corners (with 1 % to spare). A solid wholly farther is not cut by it.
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

// An object's transform with its meshes' local origin folded in (the vertex buffers hold
// positions minus that origin, so they stay small wherever the object is).
dmat4 placed(const mat4& object_to_world, const vec3& origin) {
  return glm::translate(dmat4(object_to_world), dvec3(origin));
}

// GL's cube-map faces (+x, -x, +y, -y, +z, -z): the axis and the up vector that make a look-at
// render land where samplerCube reads.
struct CubeFace {
  vec3 axis, up;
};
constexpr std::array<CubeFace, 6> kFaces = {{{{1, 0, 0}, {0, -1, 0}},
                                            {{-1, 0, 0}, {0, -1, 0}},
                                            {{0, 1, 0}, {0, 0, 1}},
                                            {{0, -1, 0}, {0, 0, -1}},
                                            {{0, 0, 1}, {0, -1, 0}},
                                            {{0, 0, -1}, {0, -1, 0}}}};

// Whether the box can have points inside face f's 90-degree pyramid from `apex`.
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

// Whether any direction of face f's pyramid points to the front of a one-sided panel.
bool face_sees_front(int f, const vec3& normal) {
  const vec3 a = kFaces[size_t(f)].axis;
  const vec3 u = kFaces[size_t(f)].up, v = glm::cross(a, u);
  for (float su : {1.f, -1.f})
    for (float sv : {1.f, -1.f})
      if (glm::dot(a + su * u + sv * v, normal) > 0.f) return true;
  return false;
}

// Whether a spot's cone (half-angle acos(cos_outer) around unit `axis`) can have directions in
// face f's pyramid: not when it lies wholly outside one of the pyramid's four side planes.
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

// Triangles all of one mirror material, in one plane: drawn as a mirrored pass, not from the
// environment map.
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

struct MaterialGpu {
  glm::vec4 kd_type, ks_alpha, kt_ior, emission_sides;
};
struct LightGpu {
  glm::vec4 position_range, normal_area, radiance_sides, params;
};

MaterialGpu gpu_material(const Material& m) {
  const Reflectances r = reflectances(m);
  MaterialGpu g;
  g.kd_type = glm::vec4(r.kd, float(int(m.type)));
  g.ks_alpha = glm::vec4(r.ks, std::clamp(m.roughness, 0.f, 1.f));
  g.kt_ior = glm::vec4(r.kt, m.ior);
  g.emission_sides = glm::vec4(m.emission, m.two_sided ? 1.f : 0.f);
  return g;
}

// A glTF blend with a metallic-roughness map, for faces whose G-buffer holds the map
// (shaders.h, shade_opaque's type 5): base colour, then specularity, metallic and perceptual
// roughness, which the map's blue and green multiply per pixel.
MaterialGpu gpu_blend_material(const Material& m) {
  MaterialGpu g;
  g.kd_type = glm::vec4(glm::clamp(m.colour, vec3(0.f), vec3(1.f)), 5.f);
  g.ks_alpha = glm::vec4(std::clamp(m.specularity, 0.f, 1.f), std::clamp(m.metallic, 0.f, 1.f),
                         std::sqrt(std::clamp(m.roughness, 0.f, 1.f)), 0.f);
  g.kt_ior = glm::vec4(vec3(1.f), m.ior);
  g.emission_sides = glm::vec4(m.emission, m.two_sided ? 1.f : 0.f);
  return g;
}

// A texture's GL object: sRGB8_ALPHA8, so that GL decodes before it filters (in linear light,
// as Texture::sample does), glTF's wrap modes, bilinear magnification (or nearest) and
// trilinear minification over a full mip chain (README, "Textures").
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

struct Program {
  GLuint id = 0;
  // The per-draw uniforms of the surface passes, looked up once: draw_surface runs per object.
  GLint model = -1, model_view = -1, model_view_proj = -1, prev_clip_from_object = -1,
        normal_matrix = -1, object_id = -1, has_normals = -1, material = -1, face_base = -1,
        colour_map = -1, emission_map = -1, alpha_map = -1, alpha_factor = -1, alpha_cutoff = -1,
        alpha_dither = -1, normal_map = -1, normal_scale = -1, tangent_matrix = -1,
        tangent_hand = -1, metal_rough_map = -1, has_metal_rough = -1;
  GLint loc(const char* name) const { return glGetUniformLocation(id, name); }
  void find_draw_uniforms() {
    model = loc("model");
    model_view = loc("model_view");
    model_view_proj = loc("model_view_proj");
    prev_clip_from_object = loc("prev_clip_from_object");
    normal_matrix = loc("normal_matrix");
    object_id = loc("object_id");
    has_normals = loc("has_normals");
    material = loc("material");
    face_base = loc("face_base");
    colour_map = loc("colour_map");
    emission_map = loc("emission_map");
    alpha_map = loc("alpha_map");
    alpha_factor = loc("alpha_factor");
    alpha_cutoff = loc("alpha_cutoff");
    alpha_dither = loc("alpha_dither");
    normal_map = loc("normal_map");
    normal_scale = loc("normal_scale");
    tangent_matrix = loc("tangent_matrix");
    tangent_hand = loc("tangent_hand");
    metal_rough_map = loc("metal_rough_map");
    has_metal_rough = loc("has_metal_rough");
  }
};

}  // namespace

// One frame of Snapshot::render: the view, the size, what the passes share, and the outputs.
struct FramePass {
  const FrameView& view;
  int width = 0, height = 0;
  SnapshotBuffers& out;
  SnapshotStats& st;
  bool moving = false;    // something moves: the G-buffer draws motion
  bool textured = false;  // some drawn mesh is textured
  dmat4 v{1.0}, vp{1.0};  // view, and projection times view
  CameraBasis basis;
};

struct Snapshot::Impl {
  const Scene* scene = nullptr;
  SnapshotOptions options;
  GlContext context;
  LightModel light_model;
  // The G-buffer's programs: gbuffer[masked * 8 + moving * 4 + has_normals * 2 + textured]
  // (kGbufferVertex's variants). The masked ones (always textured, for the uvs) are compiled
  // only for a scene with a masked mesh.
  std::array<Program, 16> gbuffer;
  bool any_masked = false;  // some mesh has a masked or hidden range
  // Scene::textures as GL textures, and a white texel for a textured mesh's materials without
  // one map or both.
  std::vector<GLuint> textures;
  GLuint white_texture = 0;
  // Per scene material: its textures (GL ids, white where it has none), whether it has any,
  // and the material-buffer entry the forward and reflective passes use, which have no uvs:
  // for a textured material a copy with the textures' mean colours (the faces of meshes
  // without uvs point at it too).
  std::vector<std::array<GLuint, 4>> material_maps;  // colour, emission, normal, metal-rough
  std::vector<float> material_normal_scale;           // 0: no normal map
  std::vector<bool> material_textured;
  std::vector<uint8_t> light_reaches;  // per object, for the light whose shadow map is drawn
  std::vector<uint32_t> forward_material;
  Program ids, background, depth_only;
  Program ids_masked, depth_masked;  // any_masked only
  // The shading programs of one variant: TEXTURED (1), POINT_LIGHTS (2) and SUN_LIGHTS (4)
  // compile in what a frame with textures, point or spot lights, directional lights needs
  // (shaders.h's kLighting says why); each is made the first time a frame needs it.
  struct Shading {
    Program forward, deferred, reflective_pass, fixup;
    Program forward_masked;  // any_masked only
  };
  std::array<Shading, 8> shading_variants;
  Shading* sp = nullptr;  // this frame's
  Shading& shading(int variant);
  Program make_forward_masked(int variant);
  int emitter_end = 0, point_end = 0;  // the lights' kinds in the light buffer (kLighting)
  std::vector<GpuMesh> meshes;
  // Coarser meshes for the shadow and environment maps; cell: the clustering cell's size in
  // object space (object i's level 0 is meshes[i], exact).
  struct Lod {
    GpuMesh mesh;
    float cell = 0;
  };
  std::vector<std::vector<Lod>> lods;
  std::vector<float> object_scale;  // per frame: the largest axis scale of object_to_world
  // The mesh to draw object i with, seen from `from` at `texel` texels per unit distance.
  const GpuMesh& lod(size_t i, const vec3& from, float texel) const;
  // The coarsest whose cell spans at most `span` world units.
  const GpuMesh& lod_for_span(size_t i, float span) const;
  // Whether object i's back faces may be culled in a view from `eye` whose near (or clip)
  // plane cuts nothing farther than `reach` from it: a closed, unmasked solid, not turned
  // inside out by its transform, wholly farther than `reach`. A plane through the solid would
  // show its inside, which is back faces.
  bool may_cull(size_t i, const vec3& eye, float reach) const;
  std::vector<Bounds> object_boxes;    // object space
  std::vector<bool> reflective;        // has glass or mirror triangles
  std::vector<bool> is_planar_mirror;
  // Materials and faces are texture buffers: a texelFetch at a per-pixel index is a vector
  // gather in llvmpipe, where a storage buffer's indexed read cost Cornell's half-size shading
  // 1.2 ms more (of 7). The lights, read at one index for every pixel, stay a storage buffer.
  GLuint material_buffer = 0, tex_materials = 0, light_buffer = 0, tex_lights = 0;
  // The deferred pass's faces (kDeferredShade): world-space geometric normal and
  // material * 2 + has_normals, remade for an object when its transform changes.
  GLuint face_buffer = 0, tex_faces = 0;
  std::vector<uint32_t> first_face;  // per object, into the face buffer; then the total
  std::vector<glm::vec4> object_faces;  // object-space normal, material * 2 + has_normals
  std::vector<glm::vec4> world_faces;   // staging for the updates
  // Per object: the transform face_buffer holds its faces under (NaN before the first frame, so
  // that it compares unequal to every transform).
  std::vector<mat4> faces_transform;
  // face_buffer for `view`'s transforms.
  void update_faces(const FrameView& view);
  GLuint empty_vao = 0;
  // Main framebuffer (kGbufferCodes): surface (face code, depth), motion, mesh normals, depth.
  GLuint fbo = 0, tex_surface = 0, tex_motion = 0, tex_normals = 0, tex_texture = 0, rb_z = 0;
  GLuint shade_fbo = 0, tex_colour = 0;
  GLuint half_fbo = 0, tex_half = 0;  // the half-size shading (shading_step 2)
  // The fix-up pass's points and its target (kFixupWidth wide, fixup_rows high).
  GLuint fixup_fbo = 0, tex_fixup = 0, fixup_vao = 0, fixup_vbo = 0;
  int fixup_rows = 0;
  size_t fixup_capacity = 0;  // points the vertex buffer holds
  std::vector<glm::vec4> half_readback;
  std::vector<glm::ivec2> fixups;  // GL pixel coordinates
  std::vector<uint8_t> fill_marks;
  std::vector<uint32_t> fill_blocks;
  int fb_width = 0, fb_height = 0;
  // Shadow cube maps: one cube-map array, one layer of six faces per light used, or per light
  // group when faces are kept across frames (reuse: nothing in the scene moves, few lights).
  GLuint shadow_fbo = 0, tex_shadow = 0;
  int shadow_capacity = 0;
  bool reuse_shadows = false;
  // Per light group, with reuse. Faces not drawn are cleared (all lit) once: bilinear lookups
  // next to a face's edge read its neighbour (seamless cube maps).
  enum class Face : uint8_t { kUnknown, kCleared, kMade };
  std::vector<std::array<Face, 6>> faces;
  // Directional lights' orthographic shadow maps (a 2D array, one layer per directional light
  // used this frame) and their world -> (s, t, reversed depth) matrices (shaders.h's sun_shadow).
  GLuint tex_sun = 0;
  int sun_capacity = 0;
  std::vector<mat4> sun_matrices;
  int sun_resolution() const { return std::min(4096, 4 * options.shadow_resolution); }
  // Draws the map of directional light `l` into sun layer `layer` and returns its normal offset.
  float sun_map(const PreviewLight& l, int layer, const std::vector<bool>& visible,
                SnapshotStats* st);
  // Environment cube map and the planar mirror's image.
  GLuint env_fbo = 0, tex_env = 0, rb_env_z = 0;
  GLuint mirror_fbo = 0, tex_mirror = 0, rb_mirror_z = 0;
  int mirror_width = 0, mirror_height = 0;
  // Readbacks in GL's row order, reused: fresh pages cost ~8 us each on these machines.
  std::vector<glm::vec4> readback;  // colour
  std::vector<glm::uvec2> surface_readback;
  std::vector<vec2> motion_readback;
  // Near plane: far enough to keep precision, near enough to clip nothing the tracer sees (the
  // tracer starts its rays at the eye). From the scene's size, once: bounds walk every vertex.
  float near_z = 1e-6f;
  std::vector<GLuint> queries;
  std::vector<Bounds> world_boxes;  // per frame
  // Per frame (place_objects): each object's transform with its local origin folded in, now and
  // in the previous frame, and its normal matrix; every pass's draws reuse them.
  std::vector<dmat4> placed_now, placed_prev;
  std::vector<glm::mat3> normal_matrices;
  std::vector<uint32_t> draw_order;  // the G-buffer's, nearest object first, in view only
  std::vector<glm::uvec2> id_readback;  // count_visible's
  std::vector<float> eye_distance;

  Impl(const Scene& s, const SnapshotOptions& o)
      : scene(&s), options(o), light_model(s, o.ambient_scale, o.light_cutoff) {}

  void ensure_framebuffer(int w, int h);
  // Per frame: world_boxes and object_scale from the frame's transforms.
  void place_objects(const FrameView& view);
  // draw_order: the objects whose world box meets the view pyramid of `view_proj` (the others
  // cover no pixel centre), nearest `eye` first (ties by index). Returns how many were left out.
  uint32_t sort_nearest_first(const mat4& view_proj, const vec3& eye);
  // The pixels no object covered (depth still at the cleared far value): kBackgroundCode,
  // depth +inf, and no motion, into the targets the pass before it drew.
  void background_pass();
  // Shared by render() and count_visible(): the main framebuffer bound, sized, its depth
  // cleared.
  void begin_main_pass(int width, int height);
  // The G-buffer targets a draw writes: the surface always, motion, normals and the texture
  // colours when asked.
  void set_gbuffer_targets(bool motion, bool normals, bool textured);
  void ensure_shadow_maps(int count);
  // Draws object i with this frame's placement (place_objects) and the pass's camera.
  void draw_surface(const Program& p, const GpuMesh& mesh, size_t i);
  // A shadow map's draw of object i under `vp`: its LOD `coarse` with depth_only (bound), or for
  // a masked mesh the full mesh with depth_masked. Returns the triangles drawn.
  size_t draw_depth(size_t i, const dmat4& vp, const GpuMesh& coarse, GLint u_mvp);
  void set_surface_camera(const Program& p, const dmat4& v, const dmat4& vp, const vec3& eye,
                          int w, int h);
  // The previous frame's view_proj, for the G-buffer's motion (draw_surface).
  dmat4 prev_view_proj{1.0};
  dmat4 pass_view{1.0}, pass_view_proj{1.0};  // the current pass's camera (set_surface_camera)
  std::vector<vec3> origin;                   // per object: its vertex buffers' local origin
  void set_lighting(const Program& p, int light_count, bool environment);
  // Binds a program with kDeferredShade and sets its uniforms.
  void use_deferred(const Program& p, const CameraBasis& basis, bool mirror, uint32_t lights,
                    bool environment);
  // Shades `fixups` (points) and writes them into `colour` (row 0 at the top).
  void fixup_pass(const CameraBasis& basis, bool mirror, const SnapshotStats& st,
                  std::vector<vec3>* colour);
  // The stages of Snapshot::render, over one frame's FramePass.
  void gbuffer_pass(FramePass& f, VisibilityMethod visibility);
  void read_gbuffer(FramePass& f, VisibilityMethod visibility);
  std::vector<bool> light_pass(FramePass& f);  // which objects are visible
  // The stages of the constructor. upload_materials also gives each material as one type.
  std::vector<MaterialGpu> upload_materials(const Scene& scene, std::vector<Material>* single);
  void upload_objects(const Scene& scene, const std::vector<Material>& single);
  void compile_masked_programs();
  struct Reflections {
    int64_t mirror = -1;  // the planar mirror with a mirrored pass, or -1
    double weight = 0;    // pixels of the glass and mirrors sharing the environment map
    std::vector<bool> reflecting;
  };
  Reflections reflection_passes(FramePass& f, const std::vector<bool>& visible);
  void shade_pass(FramePass& f, const Reflections& r);

  void shadow_pass(const std::vector<PreviewLight>& lights, const std::vector<uint32_t>& used,
                   const std::vector<bool>& visible, const FrameView& view, SnapshotStats* st);
  void environment_pass(const vec3& centre, const std::vector<bool>& exclude,
                        const FrameView& view, SnapshotStats* st);
  void mirror_pass(uint32_t mirror, const FrameView& view, int w, int h, SnapshotStats* st);
};

Snapshot::Snapshot(const Scene& scene, const SnapshotOptions& options)
    : impl_(std::make_unique<Impl>(scene, options)) {
  Impl& im = *impl_;
  if (options.shading_step != 1 && options.shading_step != 2)
    throw std::invalid_argument("snapshot: shading_step must be 1 or 2");
  if (options.max_lights < 1 || options.max_lights > SnapshotOptions::kMaxLights)
    throw std::invalid_argument("snapshot: max_lights must be 1 to " +
                                std::to_string(SnapshotOptions::kMaxLights));
  if (options.shadow_resolution < 8 || options.shadow_resolution > 4096 ||
      options.environment_resolution < 8 || options.environment_resolution > 4096)
    throw std::invalid_argument("snapshot: map resolutions must be 8 to 4096");
  // glClipControl is not exported by libOSMesa; its 4.5 context has it.
  auto clip_control = reinterpret_cast<PFNGLCLIPCONTROLPROC>(OSMesaGetProcAddress("glClipControl"));
  if (!clip_control) throw GlError("OSMesa does not provide glClipControl (OpenGL 4.5)");
  clip_control(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
  const Bounds bounds = scene.bounds(0);
  im.near_z = 1e-6f * (bounds.empty() ? 1.f : std::max(glm::length(bounds.extent()), 1e-30f));

  using namespace shaders;
  for (int k = 0; k < 8; ++k) {
    const std::string defines = std::string(k & 4 ? "#define MOTION\n" : "") +
                                (k & 2 ? "#define NORMALS\n" : "") +
                                (k & 1 ? "#define TEXTURED\n" : "");
    im.gbuffer[size_t(k)].id = link_program(
        compile(GL_VERTEX_SHADER, {kHeader, defines.c_str(), kGbufferVertex}),
        compile(GL_FRAGMENT_SHADER,
                {kHeader, defines.c_str(), kPixelRay, kGbufferCodes, kGbufferFragment}));
  }
  // The visibility pass: the G-buffer's vertex shader, so it rasterises the same pixels.
  im.ids.id = link_program(compile(GL_VERTEX_SHADER, {kHeader, kGbufferVertex}),
                           compile(GL_FRAGMENT_SHADER, {kHeader, kIdFragment}));
  im.background.id =
      link_program(compile(GL_VERTEX_SHADER, {kHeader, kFullscreenVertex}),
                   compile(GL_FRAGMENT_SHADER, {kHeader, kGbufferCodes, kBackgroundFragment}));
  im.depth_only.id = link_program(compile(GL_VERTEX_SHADER, {kHeader, kDepthVertex}), 0);
  im.sp = &im.shading(0);  // at once, so that a shader that does not compile throws here
  for (Program& p : im.gbuffer)
    if (p.id) p.find_draw_uniforms();
  im.ids.find_draw_uniforms();
  glGenVertexArrays(1, &im.empty_vao);

  // Face codes, face * 2 + 1, are below kBackgroundCode (2^32 - 1).
  if (scene.triangle_count() >= (size_t(1) << 31))
    throw GlError("the snapshot numbers faces in 31 bits: at most 2147483647 triangles, the "
                  "scene has " + std::to_string(scene.triangle_count()));
  // Textures and materials, then the objects' meshes, ranges and LODs, then the masked
  // programs the scene needs.
  std::vector<Material> single;
  const std::vector<MaterialGpu> mats = im.upload_materials(scene, &single);

  im.upload_objects(scene, single);
  if (im.any_masked) im.compile_masked_programs();

  glGenBuffers(1, &im.material_buffer);
  glBindBuffer(GL_TEXTURE_BUFFER, im.material_buffer);
  glBufferData(GL_TEXTURE_BUFFER, GLsizeiptr(mats.size() * sizeof(MaterialGpu)),
               mats.data(), GL_STATIC_DRAW);
  glGenBuffers(1, &im.light_buffer);
  glBindBuffer(GL_TEXTURE_BUFFER, im.light_buffer);
  glBufferData(GL_TEXTURE_BUFFER, GLsizeiptr(SnapshotOptions::kMaxLights * sizeof(LightGpu)),
               nullptr, GL_DYNAMIC_DRAW);
  GLint max_texels = 0;
  glGetIntegerv(GL_MAX_TEXTURE_BUFFER_SIZE, &max_texels);
  const std::vector<glm::vec4>& faces = im.object_faces;
  im.first_face.push_back(uint32_t(faces.size()));
  const size_t face_texels = std::max<size_t>(faces.size(), 1);
  if (face_texels > size_t(max_texels) || 4 * mats.size() > size_t(max_texels))
    throw GlError("the scene's " + std::to_string(faces.size()) + " triangles and " +
                  std::to_string(mats.size()) +
                  " materials do not fit the texture buffers of this OpenGL (" +
                  std::to_string(max_texels) + " texels)");
  glGenBuffers(1, &im.face_buffer);
  glBindBuffer(GL_TEXTURE_BUFFER, im.face_buffer);
  glBufferData(GL_TEXTURE_BUFFER, GLsizeiptr(face_texels * sizeof(glm::vec4)), nullptr,
               GL_DYNAMIC_DRAW);
  im.faces_transform.assign(scene.objects.size(), mat4(std::nanf("")));
  glGenTextures(1, &im.tex_lights);
  glBindTexture(GL_TEXTURE_BUFFER, im.tex_lights);
  glTexBuffer(GL_TEXTURE_BUFFER, GL_RGBA32F, im.light_buffer);
  glGenTextures(1, &im.tex_faces);
  glBindTexture(GL_TEXTURE_BUFFER, im.tex_faces);
  glTexBuffer(GL_TEXTURE_BUFFER, GL_RGBA32F, im.face_buffer);
  glGenTextures(1, &im.tex_materials);
  glBindTexture(GL_TEXTURE_BUFFER, im.tex_materials);
  glTexBuffer(GL_TEXTURE_BUFFER, GL_RGBA32F, im.material_buffer);

  // A face depends on the light and the casters only, not the camera: while nothing moves, it
  // stays right. Kept for up to kMaxLights lights (64 lights x 6 faces x 256^2 x 4 bytes: 100 MB).
  bool moving = false;
  for (const Object& o : scene.objects) moving = moving || o.animated();
  for (const PunctualLight& l : scene.lights) moving = moving || l.animated();
  im.reuse_shadows = options.reuse_shadow_maps && !moving &&
                     im.light_model.size() <= size_t(SnapshotOptions::kMaxLights);
  im.faces.assign(im.reuse_shadows ? im.light_model.size() : 0, {});
  im.queries.resize(scene.objects.size());
  if (!im.queries.empty()) glGenQueries(GLsizei(im.queries.size()), im.queries.data());
  check_gl("uploading the scene's meshes");
}
std::vector<MaterialGpu> Snapshot::Impl::upload_materials(const Scene& scene,
                                                       std::vector<Material>* single_out) {
  Impl& im = *this;
  const auto texture_of = [&](int32_t index) { return material_texture(scene.textures, index); };
  // Textures, and per material its maps and the entry the passes without uvs use.
  // Only the maps the preview draws with: colour, emission, normal and metallic-roughness (the
  // transmission map enters by its mean, single_material).
  {
    std::vector<bool> drawn(scene.textures.size(), false);
    for (const Material& m : scene.materials)
      for (int32_t t : {m.colour_texture, m.emission_texture, m.normal_texture,
                        m.metal_rough_texture})
        if (t >= 0 && size_t(t) < drawn.size()) drawn[size_t(t)] = true;
    for (size_t t = 0; t < scene.textures.size(); ++t)
      im.textures.push_back(drawn[t] ? upload_texture(scene.textures[t]) : 0u);
  }
  {
    static const uint8_t kWhite[4] = {255, 255, 255, 255};
    glGenTextures(1, &im.white_texture);
    glBindTexture(GL_TEXTURE_2D, im.white_texture);
    glTexStorage2D(GL_TEXTURE_2D, 1, GL_SRGB8_ALPHA8, 1, 1);
    glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, 1, 1, GL_RGBA, GL_UNSIGNED_BYTE, kWhite);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  }
  std::vector<MaterialGpu> mats;
  // Each material as one of Radiance's (the glTF blend by its maps' means), once per scene.
  std::vector<Material>& single = *single_out;
  single.clear();
  single.reserve(scene.materials.size());
  for (const Material& m : scene.materials) single.push_back(single_material(scene.textures, m));
  for (size_t k = 0; k < single.size(); ++k) {
    const Material& m = scene.materials[k];
    const bool per_pixel = material_texture(scene.textures, m.metal_rough_texture) &&
                           (single[k].type == MaterialType::Plastic ||
                            single[k].type == MaterialType::Metal);
    mats.push_back(per_pixel ? gpu_blend_material(m) : gpu_material(single[k]));
  }
  for (uint32_t k = 0; k < scene.materials.size(); ++k) {
    const Material& m = scene.materials[k];
    const Texture* colour = texture_of(m.colour_texture);
    const Texture* emission = texture_of(m.emission_texture);
    const Texture* normal = texture_of(m.normal_texture);
    const Texture* metal_rough = texture_of(m.metal_rough_texture);
    im.material_maps.push_back(
        {colour ? im.textures[size_t(m.colour_texture)] : im.white_texture,
         emission ? im.textures[size_t(m.emission_texture)] : im.white_texture,
         normal ? im.textures[size_t(m.normal_texture)] : im.white_texture,
         metal_rough ? im.textures[size_t(m.metal_rough_texture)] : im.white_texture});
    im.material_normal_scale.push_back(normal && m.normal_scale != 0.f ? m.normal_scale : 0.f);
    im.material_textured.push_back(colour || emission || normal || metal_rough);
    im.forward_material.push_back(k);
    if (!colour && !emission && !normal && !metal_rough) continue;
    // The tracer's stand-in where there is no uv, Texture::mean.
    im.forward_material.back() = uint32_t(mats.size());
    // mean_material, without scanning the data maps again.
    mats.push_back(gpu_material(with_texture_means(scene.textures, single[k])));
  }
  if (mats.empty()) mats.push_back({});
  return mats;
}

void Snapshot::Impl::upload_objects(const Scene& scene, const std::vector<Material>& single) {
  Impl& im = *this;
  const auto texture_of = [&](int32_t index) { return material_texture(scene.textures, index); };
  std::vector<glm::vec4>& faces = im.object_faces;
  faces.reserve(scene.triangle_count());
  im.meshes.resize(scene.objects.size());
  im.lods.resize(scene.objects.size());
  im.object_boxes.resize(scene.objects.size());
  im.reflective.resize(scene.objects.size());
  im.is_planar_mirror.resize(scene.objects.size());
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const Mesh& m = scene.objects[i].mesh;
    for (const vec3& p : m.positions) im.object_boxes[i].extend(p);
    for (uint32_t mat : m.material) {
      const MaterialType t = single[mat].type;
      if (t == MaterialType::Glass || t == MaterialType::Mirror) im.reflective[i] = true;
    }
    im.is_planar_mirror[i] = planar_mirror(m, scene.materials);

    im.first_face.push_back(uint32_t(faces.size()));
    im.origin.push_back(im.object_boxes[i].empty() ? vec3(0.f) : im.object_boxes[i].centre());
    bool textured = false;
    for (uint32_t mat : m.material) textured = textured || im.material_textured[mat];
    im.meshes[i] = upload_mesh(m, im.origin[i], &faces, textured && m.has_uvs());
    im.meshes[i].closed = m.triangles.size() >= kCullFrom && closed_outward(m);
    for (DrawRange& r : im.meshes[i].ranges) {
      const Material& mat = scene.materials[r.material];
      if (!mat.masked()) continue;
      const Texture* colour = texture_of(mat.colour_texture);
      const bool per_fragment = colour && im.meshes[i].textured;
      if (mat.alpha_blend) {
        const float mean = colour ? colour->mean_alpha() : 1.f;
        r.dither = true;
        r.sample_map = per_fragment;
        r.cover = mat.alpha * (per_fragment ? 1.f : mean);
        if (mat.alpha * mean < 1.f) r.alpha = RangeAlpha::kMasked;
      } else if (per_fragment) {
        r.alpha = RangeAlpha::kMasked;
        r.sample_map = true;
        r.cover = mat.alpha;
      } else if (mat.alpha * (colour ? colour->mean_alpha() : 1.f) < mat.alpha_cutoff) {
        r.alpha = RangeAlpha::kHidden;
      }
      im.meshes[i].masked = im.meshes[i].masked || r.alpha != RangeAlpha::kOpaque;
    }
    im.any_masked = im.any_masked || im.meshes[i].masked;
    // The face's code: its material (the textures' mean copy without uvs) * 4, + 2 when the
    // G-buffer holds its textures' colours, + 1 when its mesh has normals.
    for (size_t f = im.first_face[i]; f < faces.size(); ++f) {
      const uint32_t mat = uint32_t(faces[f].w);
      const bool sampled = im.meshes[i].textured && im.material_textured[mat];
      const uint32_t entry = sampled ? mat : im.forward_material[mat];
      faces[f].w = float(entry * 4u + (sampled ? 2u : 0u) + (m.has_normals() ? 1u : 0u));
    }
    size_t triangles = m.triangles.size();
    const vec3 e = im.object_boxes[i].extent();
    const float longest = std::max({e.x, e.y, e.z});
    for (int cells : kLodCells) {
      Mesh coarse = cluster_vertices(m, cells);
      if (4 * coarse.triangles.size() > 3 * triangles) continue;
      triangles = coarse.triangles.size();
      im.lods[i].push_back({upload_mesh(coarse, im.origin[i]), longest / float(cells)});
    }
  }
  glBindVertexArray(0);
}

void Snapshot::Impl::compile_masked_programs() {
  using namespace shaders;
  Impl& im = *this;
    for (int k = 9; k < 16; k += 2) {
      const std::string defines = std::string("#define MASKED\n") +
                                  (k & 4 ? "#define MOTION\n" : "") +
                                  (k & 2 ? "#define NORMALS\n" : "") + "#define TEXTURED\n";
      im.gbuffer[size_t(k)].id =
          link_program(compile(GL_VERTEX_SHADER, {kHeader, defines.c_str(), kGbufferVertex}),
                       compile(GL_FRAGMENT_SHADER, {kHeader, defines.c_str(), kPixelRay,
                                                    kGbufferCodes, kAlphaMask, kGbufferFragment}));
      im.gbuffer[size_t(k)].find_draw_uniforms();
    }
    const char* masked = "#define MASKED\n#define TEXTURED\n";
    im.ids_masked.id =
        link_program(compile(GL_VERTEX_SHADER, {kHeader, masked, kGbufferVertex}),
                     compile(GL_FRAGMENT_SHADER, {kHeader, masked, kAlphaMask, kIdFragment}));
    im.ids_masked.find_draw_uniforms();
    im.depth_masked.id = link_program(
        compile(GL_VERTEX_SHADER, {kHeader, masked, kDepthVertex}),
        compile(GL_FRAGMENT_SHADER, {kHeader, masked, kAlphaMask, kDepthMaskedFragment}));
    im.depth_masked.find_draw_uniforms();
    im.sp->forward_masked = im.make_forward_masked(0);
}


Snapshot::~Snapshot() {
  if (!impl_) return;
  Impl& im = *impl_;
  const auto free_mesh = [](GpuMesh& g) {
    glDeleteBuffers(1, &g.vbo);
    if (g.nbo) glDeleteBuffers(1, &g.nbo);
    if (g.ubo) glDeleteBuffers(1, &g.ubo);
    if (g.tbo) glDeleteBuffers(1, &g.tbo);
    glDeleteBuffers(1, &g.ibo);
    glDeleteVertexArrays(1, &g.vao);
  };
  for (GpuMesh& g : im.meshes) free_mesh(g);
  for (auto& levels : im.lods)
    for (Impl::Lod& l : levels) free_mesh(l.mesh);
  if (!im.queries.empty()) glDeleteQueries(GLsizei(im.queries.size()), im.queries.data());
  const GLuint fbos[] = {im.fbo,        im.shade_fbo, im.half_fbo,  im.shadow_fbo,
                         im.env_fbo,    im.mirror_fbo, im.fixup_fbo};
  const GLuint textures[] = {im.tex_surface, im.tex_motion, im.tex_normals, im.tex_texture,
                             im.tex_colour,  im.tex_half,   im.tex_shadow,  im.tex_env,
                             im.tex_mirror,  im.tex_fixup,  im.tex_sun,     im.white_texture};
  if (!im.textures.empty()) glDeleteTextures(GLsizei(im.textures.size()), im.textures.data());
  if (im.fixup_vbo) glDeleteBuffers(1, &im.fixup_vbo);
  if (im.fixup_vao) glDeleteVertexArrays(1, &im.fixup_vao);
  const GLuint renderbuffers[] = {im.rb_z, im.rb_env_z, im.rb_mirror_z};
  for (GLuint f : fbos)
    if (f) glDeleteFramebuffers(1, &f);
  for (GLuint t : textures)
    if (t) glDeleteTextures(1, &t);
  for (GLuint r : renderbuffers)
    if (r) glDeleteRenderbuffers(1, &r);
  glDeleteBuffers(1, &im.material_buffer);
  glDeleteBuffers(1, &im.light_buffer);
  glDeleteTextures(1, &im.tex_lights);
  glDeleteBuffers(1, &im.face_buffer);
  glDeleteTextures(1, &im.tex_faces);
  glDeleteTextures(1, &im.tex_materials);
  glDeleteVertexArrays(1, &im.empty_vao);
  for (const Program& p : im.gbuffer) glDeleteProgram(p.id);
  for (const Program* p :
       {&im.ids, &im.background, &im.depth_only, &im.ids_masked, &im.depth_masked})
    glDeleteProgram(p->id);
  for (const Impl::Shading& v : im.shading_variants)
    for (const Program* p :
         {&v.forward, &v.deferred, &v.reflective_pass, &v.fixup, &v.forward_masked})
      if (p->id) glDeleteProgram(p->id);
}

std::string Snapshot::renderer() const { return impl_->context.renderer(); }

Snapshot::Impl::Shading& Snapshot::Impl::shading(int variant) {
  Shading& v = shading_variants[size_t(variant)];
  if (v.deferred.id) return v;
  using namespace shaders;
  const std::string d = std::string(variant & 1 ? "#define TEXTURED\n" : "") +
                        (variant & 2 ? "#define POINT_LIGHTS\n" : "") +
                        (variant & 4 ? "#define SUN_LIGHTS\n" : "");
  const char* defines = d.c_str();
  v.forward.id = link_program(
      compile(GL_VERTEX_SHADER, {kHeader, kSurfaceVertex}),
      compile(GL_FRAGMENT_SHADER,
              {kHeader, defines, kSurfaceNormals, kLighting, kReflection, kForwardFragment}));
  v.deferred.id =
      link_program(compile(GL_VERTEX_SHADER, {kHeader, kFullscreenVertex}),
                   compile(GL_FRAGMENT_SHADER, {kHeader, defines, kPixelRay, kGbufferCodes,
                                                kLighting, kDeferredShade, kDeferredFragment}));
  v.fixup.id =
      link_program(compile(GL_VERTEX_SHADER, {kHeader, kFixupVertex}),
                   compile(GL_FRAGMENT_SHADER, {kHeader, defines, kPixelRay, kGbufferCodes,
                                                kLighting, kDeferredShade, kFixupFragment}));
  v.reflective_pass.id = link_program(
      compile(GL_VERTEX_SHADER, {kHeader, kSurfaceVertex}),
      compile(GL_FRAGMENT_SHADER,
              {kHeader, defines, kSurfaceNormals, kLighting, kReflection, kReflectiveFragment}));
  v.forward.find_draw_uniforms();
  v.reflective_pass.find_draw_uniforms();
  if (any_masked) v.forward_masked = make_forward_masked(variant);
  return v;
}

Program Snapshot::Impl::make_forward_masked(int variant) {
  using namespace shaders;
  const std::string d =
      std::string("#define MASKED\n") + (variant & 1 ? "#define TEXTURED\n" : "") +
      (variant & 2 ? "#define POINT_LIGHTS\n" : "") + (variant & 4 ? "#define SUN_LIGHTS\n" : "");
  Program p;
  p.id = link_program(compile(GL_VERTEX_SHADER, {kHeader, d.c_str(), kSurfaceVertex}),
                      compile(GL_FRAGMENT_SHADER, {kHeader, d.c_str(), kSurfaceNormals, kLighting,
                                                   kReflection, kAlphaMask, kForwardFragment}));
  p.find_draw_uniforms();
  return p;
}

namespace {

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

}  // namespace

void Snapshot::Impl::ensure_framebuffer(int w, int h) {
  if (fbo && w == fb_width && h == fb_height) return;
  if (fbo) {
    const GLuint fbos[] = {fbo, shade_fbo, half_fbo, mirror_fbo};
    const GLuint textures[] = {tex_surface, tex_motion, tex_normals, tex_texture,
                               tex_colour,  tex_half,   tex_mirror};
    const GLuint rbs[] = {rb_z, rb_mirror_z};
    for (GLuint f : fbos)
      if (f) glDeleteFramebuffers(1, &f);
    for (GLuint t : textures)
      if (t) glDeleteTextures(1, &t);
    for (GLuint r : rbs)
      if (r) glDeleteRenderbuffers(1, &r);
    mirror_fbo = tex_mirror = rb_mirror_z = 0;
  }
  tex_surface = make_texture_2d(GL_RG32UI, w, h, GL_NEAREST);
  tex_motion = make_texture_2d(GL_RG32F, w, h, GL_NEAREST);
  tex_normals = make_texture_2d(GL_R32UI, w, h, GL_NEAREST);
  tex_texture = make_texture_2d(GL_RGBA32UI, w, h, GL_NEAREST);
  // Depth alone: a packed depth-stencil buffer made llvmpipe's depth test and clear dearer
  // (Cornell's G-buffer pass 11 -> 9 ms at 900x900), and nothing uses a stencil.
  glGenRenderbuffers(1, &rb_z);
  glBindRenderbuffer(GL_RENDERBUFFER, rb_z);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, w, h);
  glGenFramebuffers(1, &fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, tex_surface, 0);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_TEXTURE_2D, tex_motion, 0);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT2, GL_TEXTURE_2D, tex_normals, 0);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT3, GL_TEXTURE_2D, tex_texture, 0);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, rb_z);
  check_framebuffer("G-buffer (RG32UI, RG32F, R32UI, RGBA32UI, DEPTH32F)");
  tex_colour = make_texture_2d(GL_RGBA32F, w, h, GL_NEAREST);
  glGenFramebuffers(1, &shade_fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, shade_fbo);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, tex_colour, 0);
  // The G-buffer's depth, for the reflective pass's depth EQUAL.
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, rb_z);
  check_framebuffer("colour (RGBA32F, the G-buffer's depth)");
  tex_half = make_texture_2d(GL_RGBA32F, (w + 1) / 2, (h + 1) / 2, GL_NEAREST);
  glGenFramebuffers(1, &half_fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, half_fbo);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, tex_half, 0);
  check_framebuffer("half-size colour (RGBA32F)");
  fb_width = w;
  fb_height = h;
  check_gl("creating the snapshot's framebuffers");
}

void Snapshot::Impl::ensure_shadow_maps(int count) {
  if (count <= shadow_capacity) return;
  if (tex_shadow) glDeleteTextures(1, &tex_shadow);
  for (auto& f : faces) f.fill(Face::kUnknown);
  const int n = std::max(count, std::min(8, options.max_lights));
  glGenTextures(1, &tex_shadow);
  glBindTexture(GL_TEXTURE_CUBE_MAP_ARRAY, tex_shadow);
  glTexStorage3D(GL_TEXTURE_CUBE_MAP_ARRAY, 1, GL_DEPTH_COMPONENT32F, options.shadow_resolution,
                 options.shadow_resolution, 6 * n);
  glTexParameteri(GL_TEXTURE_CUBE_MAP_ARRAY, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_CUBE_MAP_ARRAY, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_CUBE_MAP_ARRAY, GL_TEXTURE_COMPARE_MODE, GL_COMPARE_REF_TO_TEXTURE);
  glTexParameteri(GL_TEXTURE_CUBE_MAP_ARRAY, GL_TEXTURE_COMPARE_FUNC, GL_GEQUAL);
  if (!shadow_fbo) glGenFramebuffers(1, &shadow_fbo);
  shadow_capacity = n;
  check_gl("creating the shadow cube maps");
}

const GpuMesh& Snapshot::Impl::lod(size_t i, const vec3& from, float texel) const {
  // A texel at distance d spans d / texel; the object's cells span cell * scale.
  return lod_for_span(i, kLodTexels * std::sqrt(distance_squared(world_boxes[i], from)) / texel);
}

const GpuMesh& Snapshot::Impl::lod_for_span(size_t i, float span) const {
  const std::vector<Lod>& levels = lods[i];
  const bool exact = meshes[i].triangles <= kExactBelow || levels.empty();
  const GpuMesh* best = exact ? &meshes[i] : &levels[0].mesh;
  for (size_t k = exact ? 0 : 1; k < levels.size(); ++k)
    if (levels[k].cell * object_scale[i] <= span) best = &levels[k].mesh;
  return *best;
}

bool Snapshot::Impl::may_cull(size_t i, const vec3& eye, float reach) const {
  if (!options.cull_closed || !meshes[i].closed || meshes[i].masked) return false;
  if (glm::determinant(glm::dmat3(placed_now[i])) <= 0.0) return false;
  return distance_squared(world_boxes[i], eye) > reach * reach;
}

// An object's faces are transformed when its transform differs from the one they were placed
// with: once for what does not move, every frame for what does.
void Snapshot::Impl::update_faces(const FrameView& view) {
  glBindBuffer(GL_TEXTURE_BUFFER, face_buffer);
  for (size_t i = 0; i < scene->objects.size(); ++i) {
    const mat4& m = view.object_to_world[i];
    if (faces_transform[i] == m) continue;
    const size_t first = first_face[i], count = first_face[i + 1] - first;
    if (count == 0) continue;
    const glm::mat3 nm = glm::transpose(glm::inverse(glm::mat3(m)));
    world_faces.resize(count);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, count, 4096),
                      [&](const tbb::blocked_range<size_t>& r) {
                        for (size_t f = r.begin(); f < r.end(); ++f) {
                          const glm::vec4& o = object_faces[first + f];
                          const vec3 w = nm * vec3(o);
                          const float len = glm::length(w);
                          world_faces[f] = glm::vec4(len > 0.f ? w / len : vec3(0.f, 0.f, 1.f), o.w);
                        }
                      });
    glBufferSubData(GL_TEXTURE_BUFFER, GLintptr(first * sizeof(glm::vec4)),
                    GLsizeiptr(count * sizeof(glm::vec4)), world_faces.data());
    faces_transform[i] = m;
  }
}

void Snapshot::Impl::place_objects(const FrameView& view) {
  const size_t n = scene->objects.size();
  if (view.object_to_world.size() != n || view.prev_object_to_world.size() != n)
    throw std::invalid_argument("FrameView does not match the scene's objects");
  world_boxes.resize(n);
  object_scale.resize(n);
  placed_now.resize(n);
  placed_prev.resize(n);
  normal_matrices.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const mat4& m = view.object_to_world[i];
    placed_now[i] = placed(m, origin[i]);
    placed_prev[i] = placed(view.prev_object_to_world[i], origin[i]);
    normal_matrices[i] = glm::transpose(glm::inverse(glm::mat3(m)));
    world_boxes[i] = transform_bounds(object_boxes[i], m);
    object_scale[i] =
        std::max({glm::length(vec3(m[0])), glm::length(vec3(m[1])), glm::length(vec3(m[2]))});
  }
}

// Nearest first: llvmpipe tests depth before shading, so what is drawn behind a nearer surface
// costs no fragment work (the corridor's G-buffer pass: 131 -> 100 ms).
// llvmpipe shades every vertex of a draw before clipping it away, on the calling thread.
uint32_t Snapshot::Impl::sort_nearest_first(const mat4& view_proj, const vec3& eye) {
  // The pyramid's four sides in world space, w +- x >= 0 and w +- y >= 0 in clip space; a box
  // is outside when its corner farthest along a side's inward normal is outside that side.
  const auto row = [&](int r) {
    return glm::vec4(view_proj[0][r], view_proj[1][r], view_proj[2][r], view_proj[3][r]);
  };
  const glm::vec4 sides[4] = {row(3) + row(0), row(3) - row(0), row(3) + row(1), row(3) - row(1)};
  const size_t n = world_boxes.size();
  draw_order.clear();
  eye_distance.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const Bounds& b = world_boxes[i];
    if (b.empty()) continue;
    bool inside = true;
    for (const glm::vec4& pl : sides) {
      const vec3 far_corner(pl.x >= 0 ? b.hi.x : b.lo.x, pl.y >= 0 ? b.hi.y : b.lo.y,
                            pl.z >= 0 ? b.hi.z : b.lo.z);
      if (glm::dot(vec3(pl), far_corner) + pl.w < 0.f) inside = false;
    }
    if (!inside) continue;
    draw_order.push_back(uint32_t(i));
    eye_distance[i] = distance_squared(b, eye);
  }
  std::sort(draw_order.begin(), draw_order.end(), [&](uint32_t a, uint32_t b) {
    return eye_distance[a] < eye_distance[b] || (eye_distance[a] == eye_distance[b] && a < b);
  });
  return uint32_t(n - draw_order.size());
}

void Snapshot::Impl::set_gbuffer_targets(bool motion, bool normals, bool textured) {
  const GLenum draw_buffers[] = {GL_COLOR_ATTACHMENT0,
                                 motion ? GLenum(GL_COLOR_ATTACHMENT1) : GLenum(GL_NONE),
                                 normals ? GLenum(GL_COLOR_ATTACHMENT2) : GLenum(GL_NONE),
                                 textured ? GLenum(GL_COLOR_ATTACHMENT3) : GLenum(GL_NONE)};
  glDrawBuffers(textured ? 4 : 3, draw_buffers);
}

void Snapshot::Impl::begin_main_pass(int width, int height) {
  ensure_framebuffer(width, height);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo);
  glViewport(0, 0, width, height);
  set_gbuffer_targets(false, false, false);
  // Reversed Z: far is 0. The colour targets are not cleared: the background pass writes the
  // pixels nothing covered.
  const GLfloat far_z = 0.f;
  glClearBufferfv(GL_DEPTH, 0, &far_z);
  glEnable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);  // every surface is seen from both sides, as in the tracer
  glDepthFunc(GL_GREATER);
}

void Snapshot::Impl::background_pass() {
  glUseProgram(background.id);
  glBindVertexArray(empty_vao);
  glDepthFunc(GL_EQUAL);
  glDepthMask(GL_FALSE);
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glDepthMask(GL_TRUE);
  glDepthFunc(GL_GREATER);
  glBindVertexArray(0);
}

void Snapshot::Impl::set_surface_camera(const Program& p, const dmat4& v, const dmat4& vp,
                                        const vec3& eye, int w, int h) {
  pass_view = v;
  pass_view_proj = vp;
  glUniform3fv(p.loc("eye"), 1, glm::value_ptr(eye));
  glUniform2f(p.loc("viewport"), float(w), float(h));
  glUniform4f(p.loc("clip_plane"), 0.f, 0.f, 0.f, 1.f);
}

void Snapshot::Impl::set_lighting(const Program& p, int light_count, bool environment) {
  const vec3 a = light_model.ambient();
  glUniform1i(p.loc("light_count"), light_count);
  glUniform1i(p.loc("emitter_end"), std::min(emitter_end, light_count));
  glUniform1i(p.loc("point_end"), std::min(point_end, light_count));
  glUniform3fv(p.loc("ambient"), 1, glm::value_ptr(a));
  glUniform1f(p.loc("min_alpha"), options.min_alpha);
  glUniform1f(p.loc("shadow_texel"), 2.f / float(options.shadow_resolution));
  glUniform1i(p.loc("shadow_maps"), 0);
  glUniform1i(p.loc("environment"), 1);
  glUniform1i(p.loc("has_environment"), environment ? 1 : 0);
  glUniform1i(p.loc("mirror_image"), 4);
  glUniform1i(p.loc("material_texels"), 6);
  glActiveTexture(GL_TEXTURE6);
  glBindTexture(GL_TEXTURE_BUFFER, tex_materials);
  glUniform1i(p.loc("light_texels"), 7);
  glActiveTexture(GL_TEXTURE7);
  glBindTexture(GL_TEXTURE_BUFFER, tex_lights);
  glUniform1i(p.loc("sun_maps"), 10);
  glActiveTexture(GL_TEXTURE10);
  glBindTexture(GL_TEXTURE_2D_ARRAY, tex_sun);
  if (!sun_matrices.empty())
    glUniformMatrix4fv(p.loc("sun_from_world"), GLsizei(sun_matrices.size()), GL_FALSE,
                       glm::value_ptr(sun_matrices[0]));
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_CUBE_MAP_ARRAY, tex_shadow);
  glActiveTexture(GL_TEXTURE1);
  glBindTexture(GL_TEXTURE_CUBE_MAP, environment ? tex_env : 0);
}

void Snapshot::Impl::draw_surface(const Program& p, const GpuMesh& mesh, size_t i) {
  const dmat4& world = placed_now[i];
  const mat4 model(world), model_view(pass_view * world), model_view_proj(pass_view_proj * world);
  glUniformMatrix4fv(p.model, 1, GL_FALSE, glm::value_ptr(model));
  if (p.model_view >= 0) glUniformMatrix4fv(p.model_view, 1, GL_FALSE, glm::value_ptr(model_view));
  glUniformMatrix4fv(p.model_view_proj, 1, GL_FALSE, glm::value_ptr(model_view_proj));
  if (p.prev_clip_from_object >= 0) {
    const mat4 prev(prev_view_proj * placed_prev[i]);
    glUniformMatrix4fv(p.prev_clip_from_object, 1, GL_FALSE, glm::value_ptr(prev));
  }
  glUniformMatrix3fv(p.normal_matrix, 1, GL_FALSE, glm::value_ptr(normal_matrices[i]));
  if (p.tangent_matrix >= 0) {
    const mat3 linear(model);
    glUniformMatrix3fv(p.tangent_matrix, 1, GL_FALSE, glm::value_ptr(linear));
    glUniform1f(p.tangent_hand, glm::determinant(linear) < 0.f ? -1.f : 1.f);
  }
  glUniform1ui(p.object_id, GLuint(i + 1));
  glUniform1i(p.has_normals, mesh.has_normals ? 1 : 0);
  glBindVertexArray(mesh.vao);
  const bool maps = p.colour_map >= 0 && mesh.textured;
  if (maps) {
    glUniform1i(p.colour_map, 8);
    glUniform1i(p.emission_map, 9);
  }
  const bool alpha_test = p.alpha_cutoff >= 0;
  if (alpha_test) glUniform1i(p.alpha_map, 11);
  for (const DrawRange& r : mesh.ranges) {
    if (r.alpha == RangeAlpha::kHidden) continue;
    if (alpha_test) {
      const Material& m = scene->materials[r.material];
      const bool cut = r.alpha == RangeAlpha::kMasked;
      glUniform1f(p.alpha_cutoff, cut ? (r.dither ? 0.f : m.alpha_cutoff) : -1.f);
      glUniform1i(p.alpha_dither, cut && r.dither ? 1 : 0);
      glUniform1f(p.alpha_factor, r.cover);
      glActiveTexture(GL_TEXTURE11);
      glBindTexture(GL_TEXTURE_2D, cut && r.sample_map ? material_maps[r.material][0] : white_texture);
    }
    glUniform1ui(p.material, forward_material[r.material]);
    if (p.face_base >= 0) glUniform1ui(p.face_base, GLuint(first_face[i] + size_t(r.first / 3)));
    if (maps) {
      glActiveTexture(GL_TEXTURE8);
      glBindTexture(GL_TEXTURE_2D, material_maps[r.material][0]);
      glActiveTexture(GL_TEXTURE9);
      glBindTexture(GL_TEXTURE_2D, material_maps[r.material][1]);
      if (p.metal_rough_map >= 0) {
        glUniform1i(p.metal_rough_map, 13);
        glUniform1i(p.has_metal_rough, material_maps[r.material][3] != white_texture ? 1 : 0);
        glActiveTexture(GL_TEXTURE13);
        glBindTexture(GL_TEXTURE_2D, material_maps[r.material][3]);
      }
      if (p.normal_map >= 0) {
        glUniform1i(p.normal_map, 12);
        glUniform1f(p.normal_scale, material_normal_scale[r.material]);
        glActiveTexture(GL_TEXTURE12);
        glBindTexture(GL_TEXTURE_2D, material_maps[r.material][2]);
      }
    }
    glDrawElements(GL_TRIANGLES, r.count, GL_UNSIGNED_INT,
                   reinterpret_cast<const void*>(size_t(r.first) * sizeof(uint32_t)));
  }
}

size_t Snapshot::Impl::draw_depth(size_t i, const dmat4& vp, const GpuMesh& coarse, GLint u_mvp) {
  if (!meshes[i].masked) {
    const mat4 mvp(vp * placed_now[i]);
    glUniformMatrix4fv(u_mvp, 1, GL_FALSE, glm::value_ptr(mvp));
    glBindVertexArray(coarse.vao);
    glDrawElements(GL_TRIANGLES, coarse.index_count, GL_UNSIGNED_INT, nullptr);
    return coarse.triangles;
  }
  const dmat4 saved = pass_view_proj;
  pass_view_proj = vp;
  glUseProgram(depth_masked.id);
  draw_surface(depth_masked, meshes[i], i);
  glUseProgram(depth_only.id);
  pass_view_proj = saved;
  return meshes[i].triangles;
}

void Snapshot::Impl::shadow_pass(const std::vector<PreviewLight>& lights,
                                 const std::vector<uint32_t>& used,
                                 const std::vector<bool>& visible, const FrameView& view,
                                 SnapshotStats* st) {
  ensure_shadow_maps(reuse_shadows ? int(light_model.size()) : int(used.size()));
  const int res = options.shadow_resolution;
  glBindFramebuffer(GL_FRAMEBUFFER, shadow_fbo);
  glDrawBuffer(GL_NONE);
  glReadBuffer(GL_NONE);
  glViewport(0, 0, res, res);
  glUseProgram(depth_only.id);
  const GLint u_mvp = depth_only.loc("model_view_proj");
  glDepthFunc(GL_GREATER);
  glDepthMask(GL_TRUE);
  const size_t n_objects = scene->objects.size();
  const float texels_per_unit = 0.5f * float(res);  // a face spans 2 units at unit distance
  std::vector<LightGpu> gpu(used.size());
  std::vector<size_t> suns;  // of `used`: the directional lights, drawn after the cubes
  for (size_t k = 0; k < used.size(); ++k) {
    const PreviewLight& l = lights[used[k]];
    if (l.kind == PreviewLightKind::kDirectional) {
      suns.push_back(k);
      continue;
    }
    const bool point = l.kind == PreviewLightKind::kPoint;
    // The apex just in front of the panel, so its own housing does not shadow it.
    const float lift = 1e-3f * std::sqrt(l.area);
    const vec3 apex = l.position + (l.planar && !l.two_sided ? lift * l.normal : vec3(0.f));
    const float shadow_near = std::max(1e-4f * std::sqrt(l.area), near_z);
    const dmat4 proj = projection(1.f, 1.f, shadow_near);
    const size_t layer = reuse_shadows ? l.group : k;
    gpu[k].position_range = glm::vec4(apex, l.range);
    if (point) {
      gpu[k].normal_area = glm::vec4(l.normal, l.cos_outer);
      gpu[k].radiance_sides = glm::vec4(l.radiance, l.cos_inner);
      gpu[k].params = glm::vec4(2.f, float(layer), shadow_near, 0.f);
    } else {
      gpu[k].normal_area = glm::vec4(l.normal, l.area);
      gpu[k].radiance_sides = glm::vec4(l.radiance, l.two_sided ? 1.f : 0.f);
      gpu[k].params = glm::vec4(l.planar ? 1.f : 0.f, float(layer), shadow_near, 0.f);
    }
    ++st->shadow_maps;
    // Whether the light reaches each object, once per light rather than twice per face (for a
    // spot it costs a cone test).
    light_reaches.resize(n_objects);
    for (size_t i = 0; i < n_objects; ++i) light_reaches[i] = l.reaches(world_boxes[i]);
    for (int f = 0; f < 6; ++f) {
      // Faces behind a one-sided panel or outside a spot's cone, or that no visible object can
      // be lit through, are not read this frame (except next to their edges): cleared, not
      // drawn.
      bool receives = point ? !l.spot() || cone_meets_face(f, l.normal, l.cos_outer)
                            : !l.planar || l.two_sided || face_sees_front(f, l.normal);
      bool any = false;
      for (size_t i = 0; i < n_objects && receives && !any; ++i)
        any = visible[i] && light_reaches[i] && box_in_face(world_boxes[i], apex, f);
      receives = receives && any;
      Face* state = reuse_shadows ? &faces[layer][size_t(f)] : nullptr;
      if (state && *state == Face::kMade) {
        st->shadow_faces_reused += receives;
        continue;
      }
      if (!receives && state && *state == Face::kCleared) continue;
      glFramebufferTextureLayer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, tex_shadow, 0,
                                GLint(6 * layer + size_t(f)));
      const GLfloat far_depth = 0.f;  // reversed Z
      glClearBufferfv(GL_DEPTH, 0, &far_depth);
      if (state) *state = receives ? Face::kMade : Face::kCleared;
      if (!receives) continue;
      ++st->shadow_faces;
      const dmat4 vp = proj * look_at(apex, apex + kFaces[size_t(f)].axis, kFaces[size_t(f)].up);
      for (size_t i = 0; i < n_objects; ++i) {
        if (i == l.object || !light_reaches[i] || !box_in_face(world_boxes[i], apex, f))
          continue;
        st->shadow_triangles += draw_depth(i, vp, lod(i, apex, texels_per_unit), u_mvp);
      }
    }
  }
  sun_matrices.resize(suns.size());
  for (size_t s = 0; s < suns.size(); ++s) {
    const PreviewLight& l = lights[used[suns[s]]];
    const float offset = sun_map(l, int(s), visible, st);
    LightGpu& g = gpu[suns[s]];
    g.position_range = glm::vec4(0.f, 0.f, 0.f, INFINITY);
    g.normal_area = glm::vec4(l.normal, offset);
    g.radiance_sides = glm::vec4(l.radiance, 0.f);
    g.params = glm::vec4(3.f, float(s), 0.f, 0.f);
  }
  glBindBuffer(GL_TEXTURE_BUFFER, light_buffer);
  if (!gpu.empty())
    glBufferSubData(GL_TEXTURE_BUFFER, 0, GLsizeiptr(gpu.size() * sizeof(LightGpu)),
                    gpu.data());
  check_gl("drawing the shadow maps");
}

// A directional light's shadow: an orthographic map along its rays, fitted across them to the
// visible objects' boxes (the receivers) and along them from the nearest caster that shadows
// them to the farthest receiver, so its texels are spent on what the frame shows. One map of
// sun_resolution()^2 texels (4 cube faces' worth at the default 256: a room-sized view gets
// cube-map-like texels, a vast one coarser). Remade every frame: it follows the camera.
float Snapshot::Impl::sun_map(const PreviewLight& l, int layer, const std::vector<bool>& visible,
                              SnapshotStats* st) {
  const int res = sun_resolution();
  if (layer >= sun_capacity) {
    if (tex_sun) glDeleteTextures(1, &tex_sun);
    sun_capacity = std::max(layer + 1, 2 * sun_capacity);
    glGenTextures(1, &tex_sun);
    glBindTexture(GL_TEXTURE_2D_ARRAY, tex_sun);
    glTexStorage3D(GL_TEXTURE_2D_ARRAY, 1, GL_DEPTH_COMPONENT32F, res, res, sun_capacity);
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_BORDER);
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_BORDER);
    const GLfloat far_border[] = {0.f, 0.f, 0.f, 0.f};  // reversed depth: outside is lit
    glTexParameterfv(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_BORDER_COLOR, far_border);
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_COMPARE_MODE, GL_COMPARE_REF_TO_TEXTURE);
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_COMPARE_FUNC, GL_GEQUAL);
  }
  // Light space: u, w across the rays, z along them (away from the light).
  const dvec3 d(l.normal);
  const dvec3 helper = std::abs(d.y) < 0.99 ? dvec3(0, 1, 0) : dvec3(1, 0, 0);
  const dvec3 right = glm::normalize(glm::cross(d, helper)), up = glm::cross(right, d);
  const auto box_in_light = [&](const Bounds& b, dvec3* lo, dvec3* hi) {
    *lo = dvec3(INFINITY);
    *hi = dvec3(-INFINITY);
    for (int c = 0; c < 8; ++c) {
      const dvec3 p((c & 1) ? b.hi.x : b.lo.x, (c & 2) ? b.hi.y : b.lo.y,
                    (c & 4) ? b.hi.z : b.lo.z);
      const dvec3 q(glm::dot(p, right), glm::dot(p, up), glm::dot(p, d));
      *lo = glm::min(*lo, q);
      *hi = glm::max(*hi, q);
    }
  };
  const size_t n = world_boxes.size();
  dvec3 lo(INFINITY), hi(-INFINITY);
  for (size_t i = 0; i < n; ++i) {
    if (!visible[i] || world_boxes[i].empty()) continue;
    dvec3 a, b;
    box_in_light(world_boxes[i], &a, &b);
    lo = glm::min(lo, a);
    hi = glm::max(hi, b);
  }
  // Casters: whatever lies across the receivers' rectangle, on the light's side of the
  // farthest receiver.
  std::vector<uint32_t> casters;
  double z_near = lo.z;
  for (size_t i = 0; i < n; ++i) {
    if (world_boxes[i].empty()) continue;
    dvec3 a, b;
    box_in_light(world_boxes[i], &a, &b);
    if (a.x > hi.x || b.x < lo.x || a.y > hi.y || b.y < lo.y || a.z > hi.z) continue;
    casters.push_back(uint32_t(i));
    z_near = std::min(z_near, a.z);
  }
  const double across = std::max({hi.x - lo.x, hi.y - lo.y, 1e-30});
  // Half a texel's margin, and a depth span that is never zero (a lone floor).
  lo.x -= across / res, hi.x += across / res, lo.y -= across / res, hi.y += across / res;
  double span = std::max(hi.z - z_near, 1e-4 * across);
  z_near -= 0.01 * span, span *= 1.02;
  const double z_far = z_near + span;
  // World -> (s, t, depth): depth 1 at z_near, 0 at z_far (reversed, as the cube maps are).
  dmat4 m(0.0);
  const double su = 1.0 / (hi.x - lo.x), sw = 1.0 / (hi.y - lo.y), sz = 1.0 / span;
  for (int k = 0; k < 3; ++k) {
    m[k][0] = right[k] * su;
    m[k][1] = up[k] * sw;
    m[k][2] = -d[k] * sz;
  }
  m[3] = glm::dvec4(-lo.x * su, -lo.y * sw, z_far * sz, 1.0);
  sun_matrices[size_t(layer)] = mat4(m);
  dmat4 to_clip(1.0);  // (s, t) in [0, 1] -> [-1, 1]; depth as it is (GL_ZERO_TO_ONE)
  to_clip[0][0] = to_clip[1][1] = 2.0;
  to_clip[3][0] = to_clip[3][1] = -1.0;
  const dmat4 vp = to_clip * m;

  glFramebufferTextureLayer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, tex_sun, 0, layer);
  glViewport(0, 0, res, res);
  const GLfloat far_depth = 0.f;
  glClearBufferfv(GL_DEPTH, 0, &far_depth);
  const GLint u_mvp = depth_only.loc("model_view_proj");
  const float texel = float(std::max(hi.x - lo.x, hi.y - lo.y) / res);
  for (uint32_t i : casters) {
    st->shadow_triangles += draw_depth(i, vp, lod_for_span(i, kLodTexels * texel), u_mvp);
  }
  ++st->sun_maps;
  return 1.5f * texel;  // the normal offset against acne, as the cube maps' 1.5 texels
}

void Snapshot::Impl::environment_pass(const vec3& centre, const std::vector<bool>& exclude,
                                      const FrameView& view, SnapshotStats* st) {
  const int res = options.environment_resolution;
  if (!tex_env) {
    glGenTextures(1, &tex_env);
    glBindTexture(GL_TEXTURE_CUBE_MAP, tex_env);
    glTexStorage2D(GL_TEXTURE_CUBE_MAP, 1, GL_RGBA16F, res, res);
    glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glEnable(GL_TEXTURE_CUBE_MAP_SEAMLESS);
    rb_env_z = make_depth_renderbuffer(res, res);
    glGenFramebuffers(1, &env_fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, env_fbo);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, rb_env_z);
  }
  glBindFramebuffer(GL_FRAMEBUFFER, env_fbo);
  glViewport(0, 0, res, res);
  glDepthFunc(GL_GREATER);
  const Program& forward = sp->forward;
  const Program& masked = sp->forward_masked;  // masked meshes, full detail (GpuMesh::masked)
  if (masked.id) {
    glUseProgram(masked.id);
    set_lighting(masked, st->lights_used, false);
  }
  glUseProgram(forward.id);
  set_lighting(forward, st->lights_used, false);
  const dmat4 proj = projection(1.f, 1.f, near_z);
  const vec3 bg = scene->background;
  const GLfloat clear_colour[] = {bg.r, bg.g, bg.b, 1.f};
  const GLfloat far_depth = 0.f;
  for (int f = 0; f < 6; ++f) {
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0,
                           GLenum(GL_TEXTURE_CUBE_MAP_POSITIVE_X + f), tex_env, 0);
    if (f == 0) check_framebuffer("environment (RGBA16F cube, DEPTH32F)");
    glDrawBuffer(GL_COLOR_ATTACHMENT0);
    glClearBufferfv(GL_COLOR, 0, clear_colour);
    glClearBufferfv(GL_DEPTH, 0, &far_depth);
    const dmat4 v = look_at(centre, centre + kFaces[size_t(f)].axis, kFaces[size_t(f)].up);
    const dmat4 vp = proj * v;
    if (masked.id) {
      glUseProgram(masked.id);
      set_surface_camera(masked, v, vp, centre, res, res);
      for (size_t i = 0; i < scene->objects.size(); ++i) {
        if (exclude[i] || !meshes[i].masked || !box_in_face(world_boxes[i], centre, f)) continue;
        draw_surface(masked, meshes[i], i);
        st->environment_triangles += meshes[i].triangles;
      }
      glUseProgram(forward.id);
    }
    set_surface_camera(forward, v, vp, centre, res, res);
    for (size_t i = 0; i < scene->objects.size(); ++i) {
      if (exclude[i] || meshes[i].masked || !box_in_face(world_boxes[i], centre, f)) continue;
      const GpuMesh& mesh = lod(i, centre, 0.5f * float(res));
      draw_surface(forward, mesh, i);
      st->environment_triangles += mesh.triangles;
    }
  }
  ++st->environment_maps;
  check_gl("drawing the environment map");
}

void Snapshot::Impl::mirror_pass(uint32_t o, const FrameView& view, int w, int h,
                                 SnapshotStats* st) {
  if (!mirror_fbo) {
    tex_mirror = make_texture_2d(GL_RGBA16F, w, h, GL_NEAREST);
    rb_mirror_z = make_depth_renderbuffer(w, h);
    glGenFramebuffers(1, &mirror_fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, mirror_fbo);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, tex_mirror, 0);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, rb_mirror_z);
    check_framebuffer("mirror (RGBA16F, DEPTH32F)");
  }
  // The mirror's world plane, its normal towards the camera.
  const Mesh& mesh = scene->objects[o].mesh;
  const mat4& m = view.object_to_world[o];
  const glm::uvec3 t = mesh.triangles[0];
  const vec3 a = vec3(m * vec4(mesh.positions[t.x], 1.f));
  const vec3 b = vec3(m * vec4(mesh.positions[t.y], 1.f));
  const vec3 c = vec3(m * vec4(mesh.positions[t.z], 1.f));
  vec3 n = glm::normalize(glm::cross(b - a, c - a));
  if (glm::dot(n, view.camera.eye - a) < 0.f) n = -n;
  const float d = glm::dot(n, a);
  // x -> x - 2 (n.x - d) n
  mat4 reflect(1.f);
  for (int col = 0; col < 3; ++col)
    for (int row = 0; row < 3; ++row) reflect[col][row] -= 2.f * n[row] * n[col];
  reflect[3] = vec4(2.f * d * n, 1.f);
  const dmat4 v = view_matrix(view.camera) * dmat4(reflect);
  const dmat4 vp = projection(view.camera, float(w) / float(h), near_z) * v;
  const vec3 eye = vec3(reflect * vec4(view.camera.eye, 1.f));
  const float reach = near_plane_reach(view.camera, float(w) / float(h), near_z);

  glBindFramebuffer(GL_FRAMEBUFFER, mirror_fbo);
  glViewport(0, 0, w, h);
  const vec3 bg = scene->background;
  const GLfloat clear_colour[] = {bg.r, bg.g, bg.b, 1.f};
  const GLfloat far_depth = 0.f;
  glDrawBuffer(GL_COLOR_ATTACHMENT0);
  glClearBufferfv(GL_COLOR, 0, clear_colour);
  glClearBufferfv(GL_DEPTH, 0, &far_depth);
  glDepthFunc(GL_GREATER);
  glFrontFace(GL_CW);  // a reflection turns the winding over
  glEnable(GL_CLIP_DISTANCE0);
  for (const Program* p : {&sp->forward, &sp->forward_masked}) {
    if (!p->id) continue;
    glUseProgram(p->id);
    set_lighting(*p, st->lights_used, false);
    set_surface_camera(*p, v, vp, eye, w, h);
    glUniform4f(p->loc("clip_plane"), n.x, n.y, n.z, -d);
    for (size_t i = 0; i < scene->objects.size(); ++i) {
      if (i == o || meshes[i].masked != (p == &sp->forward_masked)) continue;
      // Culled as in the G-buffer pass (the winding is turned over with the view), and only
      // when no part of the box is behind the mirror's plane, which clips the reflection.
      set_back_face_culling(!box_above_plane(world_boxes[i], -n, -d) && may_cull(i, eye, reach));
      draw_surface(*p, meshes[i], i);
      st->mirror_triangles += meshes[i].triangles;
    }
  }
  glDisable(GL_CULL_FACE);
  glDisable(GL_CLIP_DISTANCE0);
  glFrontFace(GL_CCW);
  ++st->planar_mirrors;
  check_gl("drawing the planar mirror");
}

SnapshotBuffers Snapshot::render(const FrameView& view, int width, int height,
                                 VisibilityMethod visibility, SnapshotStats* stats) {
  SnapshotBuffers out;
  render(view, width, height, &out, visibility, stats);
  return out;
}

namespace {

// The uniforms of shaders.h's kPixelRay.
void set_pixel_ray(const Program& p, const CameraBasis& basis) {
  glUniform3fv(p.loc("cam_forward"), 1, glm::value_ptr(basis.forward));
  glUniform3fv(p.loc("cam_right"), 1, glm::value_ptr(basis.right));
  glUniform3fv(p.loc("cam_up"), 1, glm::value_ptr(basis.up));
  glUniform2f(p.loc("cam_scale"), basis.tan_half_fov * basis.aspect, basis.tan_half_fov);
  glUniform2f(p.loc("viewport"), float(basis.width), float(basis.height));
}

// Rows in parallel, GL's row order in and ours out (TBB; a 900x900 frame's buffers are 13 MB).
template <class F>
void for_rows_flipped(int width, int height, F&& f) {
  tbb::parallel_for(tbb::blocked_range<int>(0, height, 32), [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y < r.end(); ++y)
      f(size_t(height - 1 - y) * size_t(width), size_t(y) * size_t(width));
  });
}

// One shaded pixel a full-size pixel may take from (fill_half_size).
struct Tap {
  const glm::vec4* colour;
  uint32_t id;
  float depth;
  float weight;
};

// shading_step 2's fill, after the half-size pass: each full-size pixel blends the (up to four)
// nearest shaded pixels bilinearly, keeping only those of its own object within 5 % of its
// depth, so colours neither bleed across silhouettes nor smear along surfaces seen edge-on.
// Even pixels sit on a shaded pixel (weight 1 on it: bit-equal to shading them), odd ones
// halfway between two. Pixels with none (features under two pixels wide, grazing surfaces)
// go to `fixups`, in GL's coordinates and row order. On the CPU: the same fill as a
// full-screen GL pass cost 12 ms of a 900x900 frame (eight texel fetches per pixel). `half` is
// in GL's row order, ids, depth and colour in ours; `marks` and `block_fixups` are scratch.
void fill_half_size(const std::vector<uint32_t>& ids, const std::vector<float>& depth,
                    const std::vector<glm::vec4>& half, int width, int height,
                    std::vector<vec3>* colour, std::vector<glm::ivec2>* fixups,
                    std::vector<uint8_t>* marks, std::vector<uint32_t>* block_fixups) {
  const int hw = (width + 1) / 2, hh = (height + 1) / 2;
  constexpr int kBlock = 16;  // rows
  const int blocks = (height + kBlock - 1) / kBlock;
  marks->resize(size_t(width) * size_t(height));
  block_fixups->assign(size_t(blocks), 0);
  const size_t w = size_t(width);
  // Our row of GL row y.
  const auto row = [&](int y) { return size_t(height - 1 - y) * w; };
  tbb::parallel_for(tbb::blocked_range<int>(0, blocks, 1), [&](const tbb::blocked_range<int>& br) {
    for (int b = br.begin(); b < br.end(); ++b) {
      uint32_t missing = 0;
      for (int y = b * kBlock; y < std::min(height, (b + 1) * kBlock); ++y) {
        const uint32_t* id_row = ids.data() + row(y);
        const float* depth_row = depth.data() + row(y);
        vec3* out = colour->data() + row(y);
        uint8_t* mark = marks->data() + size_t(y) * w;
        const int qy0 = y >> 1, qy1 = std::min(qy0 + 1, hh - 1);
        const bool odd_y = (y & 1) != 0;
        const glm::vec4* h0 = half.data() + size_t(qy0) * size_t(hw);
        const glm::vec4* h1 = half.data() + size_t(qy1) * size_t(hw);
        // The object and depth of the pixels the half-size pass shaded (even x of GL rows
        // 2 qy).
        const size_t r0 = row(std::min(2 * qy0, height - 1)), r1 = row(std::min(2 * qy1, height - 1));
        const float* d0 = depth.data() + r0;
        const float* d1 = depth.data() + r1;
        const uint32_t* i0 = ids.data() + r0;
        const uint32_t* i1 = ids.data() + r1;
        // Pixel x from up to four shaded pixels: those of its object within 5 % of its depth.
        // Background (depth +inf) matches background only through the id.
        const auto blend = [&](int x, std::initializer_list<Tap> taps) {
          const uint32_t id = id_row[x];
          const float z = depth_row[x];
          const bool background = id == 0;
          vec3 sum(0.f);
          float weight = 0.f;
          for (const Tap& t : taps)
            if (t.id == id && (background || std::abs(t.depth - z) <= 0.05f * z)) {
              sum += t.weight * vec3(*t.colour);
              weight += t.weight;
            }
          const bool none = weight == 0.f;
          out[x] = none ? vec3(0.f) : sum / weight;
          mark[x] = none ? 1 : 0;
          missing += none ? 1u : 0u;
        };
        for (int x = 0; x < width; x += 2) {
          const int qx0 = x >> 1, qx1 = std::min(qx0 + 1, hw - 1);
          const int dx1 = std::min(2 * qx1, width - 1);  // x itself is the even one
          if (!odd_y) {
            // The shaded pixel itself (its one tap always passes).
            out[x] = vec3(h0[qx0]);
            mark[x] = 0;
            if (x + 1 < width)
              blend(x + 1, {{&h0[qx0], i0[x], d0[x], 0.5f}, {&h0[qx1], i0[dx1], d0[dx1], 0.5f}});
          } else {
            blend(x, {{&h0[qx0], i0[x], d0[x], 0.5f}, {&h1[qx0], i1[x], d1[x], 0.5f}});
            if (x + 1 < width)
              blend(x + 1, {{&h0[qx0], i0[x], d0[x], 0.25f},
                            {&h0[qx1], i0[dx1], d0[dx1], 0.25f},
                            {&h1[qx0], i1[x], d1[x], 0.25f},
                            {&h1[qx1], i1[dx1], d1[dx1], 0.25f}});
          }
        }
      }
      (*block_fixups)[size_t(b)] = missing;
    }
  });
  fixups->clear();
  for (int b = 0; b < blocks; ++b) {
    if ((*block_fixups)[size_t(b)] == 0) continue;
    for (int y = b * kBlock; y < std::min(height, (b + 1) * kBlock); ++y) {
      const uint8_t* mark = marks->data() + size_t(y) * w;
      for (int x = 0; x < width; ++x)
        if (mark[x]) fixups->emplace_back(x, y);
    }
  }
}

}  // namespace

void Snapshot::Impl::use_deferred(const Program& p, const CameraBasis& basis, bool mirror,
                                  uint32_t lights, bool environment) {
  glUseProgram(p.id);
  set_lighting(p, int(lights), environment);
  glActiveTexture(GL_TEXTURE2);
  glBindTexture(GL_TEXTURE_2D, tex_surface);
  glActiveTexture(GL_TEXTURE3);
  glBindTexture(GL_TEXTURE_2D, tex_normals);
  glActiveTexture(GL_TEXTURE4);
  glBindTexture(GL_TEXTURE_2D, mirror ? tex_mirror : 0);
  glActiveTexture(GL_TEXTURE5);
  glBindTexture(GL_TEXTURE_BUFFER, tex_faces);
  glUniform1i(p.loc("faces"), 5);
  glActiveTexture(GL_TEXTURE11);
  glBindTexture(GL_TEXTURE_2D, tex_texture);
  glUniform1i(p.loc("texture_colours"), 11);
  glUniform1i(p.loc("surface"), 2);
  glUniform1i(p.loc("normals"), 3);
  glUniform3fv(p.loc("background"), 1, glm::value_ptr(scene->background));
  glUniform3fv(p.loc("eye"), 1, glm::value_ptr(basis.eye));
  set_pixel_ray(p, basis);
}

void Snapshot::Impl::fixup_pass(const CameraBasis& basis, bool mirror, const SnapshotStats& st,
                                std::vector<vec3>* colour) {
  constexpr int kFixupWidth = 1024;
  const size_t count = fixups.size();
  const int rows = int((count + kFixupWidth - 1) / kFixupWidth);
  if (rows > fixup_rows) {
    if (tex_fixup) glDeleteTextures(1, &tex_fixup);
    if (!fixup_fbo) glGenFramebuffers(1, &fixup_fbo);
    fixup_rows = std::max(rows, 2 * fixup_rows);
    tex_fixup = make_texture_2d(GL_RGBA32F, kFixupWidth, fixup_rows, GL_NEAREST);
    glBindFramebuffer(GL_FRAMEBUFFER, fixup_fbo);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, tex_fixup, 0);
    check_framebuffer("fix-up (RGBA32F)");
  }
  if (!fixup_vao) {
    glGenVertexArrays(1, &fixup_vao);
    glGenBuffers(1, &fixup_vbo);
    glBindVertexArray(fixup_vao);
    glBindBuffer(GL_ARRAY_BUFFER, fixup_vbo);
    glEnableVertexAttribArray(0);
    glVertexAttribIPointer(0, 2, GL_INT, 0, nullptr);
  }
  glBindVertexArray(fixup_vao);
  glBindBuffer(GL_ARRAY_BUFFER, fixup_vbo);
  const auto bytes = GLsizeiptr(count * sizeof(glm::ivec2));
  if (count > fixup_capacity) {
    fixup_capacity = std::max(count, 2 * fixup_capacity);
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(fixup_capacity * sizeof(glm::ivec2)), nullptr,
                 GL_STREAM_DRAW);
  }
  glBufferSubData(GL_ARRAY_BUFFER, 0, bytes, fixups.data());
  glBindFramebuffer(GL_FRAMEBUFFER, fixup_fbo);
  glDrawBuffer(GL_COLOR_ATTACHMENT0);
  glViewport(0, 0, kFixupWidth, fixup_rows);
  const Program& fixup = sp->fixup;
  use_deferred(fixup, basis, mirror, st.lights_used, st.environment_maps > 0);
  glUniform1i(fixup.loc("target_width"), kFixupWidth);
  glUniform2f(fixup.loc("target_size"), float(kFixupWidth), float(fixup_rows));
  glDrawArrays(GL_POINTS, 0, GLsizei(count));
  half_readback.resize(size_t(rows) * kFixupWidth);
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  glReadPixels(0, 0, kFixupWidth, rows, GL_RGBA, GL_FLOAT, half_readback.data());
  check_gl("shading the pixels the half-size fill left");
  const size_t w = size_t(basis.width), h = size_t(basis.height);
  for (size_t k = 0; k < count; ++k) {
    const glm::ivec2 p = fixups[k];
    (*colour)[(h - 1 - size_t(p.y)) * w + size_t(p.x)] = vec3(half_readback[k]);
  }
  glBindVertexArray(empty_vao);
}

void Snapshot::count_visible(const FrameView& view, int width, int height,
                             std::vector<uint64_t>* visible) {
  Impl& im = *impl_;
  if (width <= 0 || height <= 0) throw std::invalid_argument("snapshot size must be positive");
  im.place_objects(view);
  im.context.make_current();
  im.begin_main_pass(width, height);
  const float aspect = float(width) / float(height);
  const dmat4 v = view_matrix(view.camera);
  const dmat4 vp = projection(view.camera, aspect, im.near_z) * v;
  if (im.ids_masked.id) {
    glUseProgram(im.ids_masked.id);
    im.set_surface_camera(im.ids_masked, v, vp, view.camera.eye, width, height);
  }
  glUseProgram(im.ids.id);
  im.set_surface_camera(im.ids, v, vp, view.camera.eye, width, height);
  im.sort_nearest_first(vp, view.camera.eye);
  const Program* bound = &im.ids;
  for (uint32_t i : im.draw_order) {
    const Program& p = im.meshes[i].masked ? im.ids_masked : im.ids;
    if (&p != bound) {
      glUseProgram(p.id);
      bound = &p;
    }
    im.draw_surface(p, im.meshes[i], i);
  }
  im.background_pass();
  const size_t n = size_t(width) * size_t(height);
  im.id_readback.resize(n);
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  glReadPixels(0, 0, width, height, GL_RG_INTEGER, GL_UNSIGNED_INT, im.id_readback.data());
  check_gl("counting visible pixels");
  visible->assign(im.scene->objects.size(), 0);
  // Counted per run of one id: a ++count per pixel waits on its own store.
  uint32_t id = kBackgroundCode;
  uint64_t run = 0;
  for (const glm::uvec2& v : im.id_readback) {
    if (v.x != id) {
      if (id != kBackgroundCode) (*visible)[id - 1] += run;
      id = v.x;
      run = 0;
    }
    ++run;
  }
  if (id != kBackgroundCode) (*visible)[id - 1] += run;
}

void Snapshot::render(const FrameView& view, int width, int height, SnapshotBuffers* out_ptr,
                      VisibilityMethod visibility, SnapshotStats* stats) {
  SnapshotBuffers& out = *out_ptr;
  Impl& im = *impl_;
  const Scene& scene = *im.scene;
  const size_t n_objects = scene.objects.size();
  if (view.object_to_world.size() != n_objects || view.prev_object_to_world.size() != n_objects)
    throw std::invalid_argument("FrameView does not match the scene's objects");
  if (width <= 0 || height <= 0) throw std::invalid_argument("snapshot size must be positive");
  const auto t0 = std::chrono::steady_clock::now();
  im.context.make_current();
  im.begin_main_pass(width, height);

  const float aspect = float(width) / float(height);
  const dmat4 v = view_matrix(view.camera), pv = view_matrix(view.prev_camera);
  const dmat4 vp = projection(view.camera, aspect, im.near_z) * v;
  const dmat4 prev_vp = projection(view.prev_camera, aspect, im.near_z) * pv;
  // Nothing moves: the motion is zero everywhere, and the G-buffer draws none.
  const bool moving = !same_camera(view.camera, view.prev_camera) ||
                      view.object_to_world != view.prev_object_to_world;
  const CameraBasis basis(view.camera, width, height);
  for (const Program& g : im.gbuffer) {
    if (!g.id) continue;  // a masked variant in a scene without masks
    glUseProgram(g.id);
    im.set_surface_camera(g, v, vp, view.camera.eye, width, height);
    set_pixel_ray(g, basis);
  }
  im.prev_view_proj = prev_vp;
  SnapshotStats st;
  FramePass f{view, width, height, out, st};
  f.moving = moving, f.v = v, f.vp = vp, f.basis = basis;
  im.gbuffer_pass(f, visibility);
  st.draw_s = seconds_since(t0);

  im.read_gbuffer(f, visibility);
  if (!im.options.shade) {
    out.colour.clear();
    st.total_s = seconds_since(t0);
    if (stats) *stats = st;
    return;
  }

  const std::vector<bool> visible = im.light_pass(f);
  const Impl::Reflections reflections = im.reflection_passes(f, visible);
  im.shade_pass(f, reflections);
  st.total_s = seconds_since(t0);
  if (stats) *stats = st;
}

void Snapshot::Impl::gbuffer_pass(FramePass& f, VisibilityMethod visibility) {
  Impl& im = *this;
  const FrameView& view = f.view;
  const int width = f.width, height = f.height;
  SnapshotBuffers& out = f.out;
  SnapshotStats& st = f.st;
  const size_t n_objects = scene->objects.size();
  const bool moving = f.moving;
  const dmat4& vp = f.vp;
  const float aspect = float(width) / float(height);
  // Object i's program. The targets stay the same for the whole pass: meshes without normals
  // leave the normal target as it was, where it is never read. (Switching the draw buffers
  // with the program cost the kitchen's pass 54 -> 61-73 ms, in llvmpipe's state changes on
  // the calling thread, and gained the tables room 2-4 ms.)
  const Program* bound = nullptr;
  const auto gbuffer_for = [&](size_t i) -> const Program& {
    const GpuMesh& m = im.meshes[i];
    const Program& g = im.gbuffer[size_t(m.masked) * 8 + size_t(moving) * 4 +
                                  size_t(m.has_normals) * 2 + size_t(m.textured || m.masked)];
    if (&g != bound) {
      glUseProgram(g.id);
      bound = &g;
    }
    return g;
  };

  st.moving = moving;
  out.width = width;
  out.height = height;
  out.visible_pixels.assign(n_objects, 0);
  im.place_objects(view);
  st.objects_culled = im.sort_nearest_first(vp, view.camera.eye);
  bool normals = false, textured = false;  // textured: f.textured, below
  for (uint32_t i : im.draw_order) {
    normals = normals || im.meshes[i].has_normals;
    textured = textured || im.meshes[i].textured;
  }
  im.set_gbuffer_targets(moving, normals, textured);
  // Back faces of closed solids seen from outside are never the nearest surface: culled, the
  // buffers are the same (tested) and llvmpipe skips their setup.
  const float reach = near_plane_reach(view.camera, aspect, im.near_z);
  const auto draw = [&](uint32_t i) {
    const bool cull = im.may_cull(i, view.camera.eye, reach);
    set_back_face_culling(cull);
    im.draw_surface(gbuffer_for(i), im.meshes[i], i);
    return cull;
  };
  if (visibility == VisibilityMethod::kQueries) {
    // Depth pre-pass, then each object drawn again inside its query with depth EQUAL: the
    // samples that pass are the pixels where it is the nearest surface. Objects outside the
    // view have none.
    std::sort(im.draw_order.begin(), im.draw_order.end());
    glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
    glDepthFunc(GL_GREATER);
    for (uint32_t i : im.draw_order) draw(i);
    glDepthMask(GL_FALSE);
    glDepthFunc(GL_EQUAL);
    for (uint32_t i : im.draw_order) {
      glBeginQuery(GL_SAMPLES_PASSED, im.queries[i]);
      draw(i);
      glEndQuery(GL_SAMPLES_PASSED);
    }
    st.occlusion_queries = uint32_t(im.draw_order.size());
    for (uint32_t i : im.draw_order) {
      GLuint n = 0;
      glGetQueryObjectuiv(im.queries[i], GL_QUERY_RESULT, &n);
      out.visible_pixels[i] = n;
    }
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    // The buffers: visible objects only, depth EQUAL against the pre-pass.
    for (size_t i = 0; i < n_objects; ++i) {
      if (out.visible_pixels[i] == 0) continue;
      st.back_faces_culled += draw(uint32_t(i));
      ++st.objects_drawn;
      st.triangles_drawn += im.meshes[i].triangles;
    }
    glDepthMask(GL_TRUE);
  } else {
    glDepthFunc(GL_GREATER);
    for (uint32_t i : im.draw_order) {
      st.back_faces_culled += draw(i);
      ++st.objects_drawn;
      st.triangles_drawn += im.meshes[i].triangles;
    }
  }
  glDisable(GL_CULL_FACE);
  im.background_pass();
  glFinish();
  check_gl("drawing the snapshot");
  f.textured = textured;
}

void Snapshot::Impl::read_gbuffer(FramePass& f, VisibilityMethod visibility) {
  Impl& im = *this;
  const int width = f.width, height = f.height;
  SnapshotBuffers& out = f.out;
  SnapshotStats& st = f.st;
  const bool moving = f.moving;
  const auto t1 = std::chrono::steady_clock::now();
  const size_t n = size_t(width) * size_t(height);
  im.surface_readback.resize(n);
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  glReadPixels(0, 0, width, height, GL_RG_INTEGER, GL_UNSIGNED_INT, im.surface_readback.data());
  if (moving) {
    im.motion_readback.resize(n);
    glReadBuffer(GL_COLOR_ATTACHMENT1);
    glReadPixels(0, 0, width, height, GL_RG, GL_FLOAT, im.motion_readback.data());
  }
  check_gl("reading the snapshot back");
  out.object_id.resize(n);
  out.depth.resize(n);
  out.motion.resize(n);
  const std::vector<uint32_t>& first_face = im.first_face;
  const bool histogram = visibility == VisibilityMethod::kHistogram;
  for_rows_flipped(width, height, [&](size_t src_row, size_t row) {
    const glm::uvec2* src = im.surface_readback.data() + src_row;
    uint32_t* ids = out.object_id.data() + row;
    float* depth = out.depth.data() + row;
    // The object of a face: runs of one object are long, so the last one is tried first. The
    // histogram counts runs: a serial ++count per pixel after the split waited on its own
    // store (Cornell's readback 1.5 -> 1.3 ms at 900x900).
    uint32_t lo = 0, hi = 0, id = 0, run = 0;
    const auto count_run = [&] {
      if (histogram && id != 0 && run != 0)
        std::atomic_ref<uint64_t>(out.visible_pixels[id - 1]).fetch_add(run, std::memory_order_relaxed);
      run = 0;
    };
    for (int x = 0; x < width; ++x) {
      const uint32_t code = src[x].x;
      const uint32_t face = code >> 1;
      if (code == kBackgroundCode) {
        ids[x] = 0;
      } else {
        if (face - lo >= hi - lo) {
          count_run();
          id = uint32_t(std::upper_bound(first_face.begin(), first_face.end() - 1, face) -
                        first_face.begin());  // first_face ends with the total
          lo = first_face[id - 1];
          hi = first_face[id];
        }
        ids[x] = id;
        ++run;
      }
      depth[x] = std::bit_cast<float>(src[x].y);
    }
    count_run();
    vec2* motion = out.motion.data() + row;
    if (moving)
      std::copy_n(im.motion_readback.data() + src_row, width, motion);
    else
      std::fill_n(motion, width, vec2(0.f));
  });
  st.readback_s = seconds_since(t1);
}

std::vector<bool> Snapshot::Impl::light_pass(FramePass& f) {
  Impl& im = *this;
  const FrameView& view = f.view;
  SnapshotBuffers& out = f.out;
  SnapshotStats& st = f.st;
  const size_t n_objects = scene->objects.size();
  const bool textured = f.textured;
  // Lights: those reaching a visible object, the most significant K of them shadowed and used.
  const auto t_shadow = std::chrono::steady_clock::now();
  std::vector<bool> visible(n_objects);
  std::vector<Bounds> visible_boxes;
  for (size_t i = 0; i < n_objects; ++i) {
    visible[i] = out.visible_pixels[i] > 0;
    if (visible[i]) visible_boxes.push_back(im.world_boxes[i]);
  }
  const std::vector<PreviewLight> lights = im.light_model.at(view);
  std::vector<uint32_t> used = select_lights(lights, visible_boxes, int(lights.size()));
  st.lights = uint32_t(lights.size());
  st.lights_reaching_screen = uint32_t(used.size());
  if (used.size() > size_t(im.options.max_lights)) used.resize(size_t(im.options.max_lights));
  st.lights_used = uint32_t(used.size());
  // By kind, each kind in rank order (kLighting's loops), and the shading variant for them.
  const auto kind_is = [&](PreviewLightKind k) {
    return [&lights, k](uint32_t i) { return lights[i].kind == k; };
  };
  const auto points =
      std::stable_partition(used.begin(), used.end(), kind_is(PreviewLightKind::kEmitter));
  const auto suns = std::stable_partition(points, used.end(), kind_is(PreviewLightKind::kPoint));
  im.emitter_end = int(points - used.begin());
  im.point_end = int(suns - used.begin());
  im.sp = &im.shading((textured ? 1 : 0) | (im.point_end > im.emitter_end ? 2 : 0) |
                      (suns != used.end() ? 4 : 0));
  if (!used.empty()) im.shadow_pass(lights, used, visible, view, &st);
  glFinish();  // so that each pass's time is its own (GL runs behind the calls)
  st.shadow_s = seconds_since(t_shadow);

  return visible;
}

Snapshot::Impl::Reflections Snapshot::Impl::reflection_passes(FramePass& f,
                                                               const std::vector<bool>& visible) {
  Impl& im = *this;
  const FrameView& view = f.view;
  const int width = f.width, height = f.height;
  SnapshotBuffers& out = f.out;
  SnapshotStats& st = f.st;
  const size_t n_objects = scene->objects.size();
  // Reflections: the planar mirror with most pixels gets a mirrored pass; other visible glass
  // and mirrors share one environment map, centred on them (weighted by their pixels) and
  // leaving them out.
  const auto t_env = std::chrono::steady_clock::now();
  int64_t mirror = -1;
  for (size_t i = 0; i < n_objects; ++i)
    if (visible[i] && im.is_planar_mirror[i] &&
        (mirror < 0 || out.visible_pixels[i] > out.visible_pixels[size_t(mirror)]))
      mirror = int64_t(i);
  vec3 centre(0.f);
  double weight = 0;
  std::vector<bool> reflecting(n_objects);
  for (size_t i = 0; i < n_objects; ++i) {
    if (!visible[i] || !im.reflective[i] || int64_t(i) == mirror) continue;
    reflecting[i] = true;
    centre += float(out.visible_pixels[i]) * im.world_boxes[i].centre();
    weight += double(out.visible_pixels[i]);
  }
  if (weight > 0) im.environment_pass(centre / float(weight), reflecting, view, &st);
  if (mirror >= 0) im.mirror_pass(uint32_t(mirror), view, width, height, &st);
  glFinish();
  st.environment_s = seconds_since(t_env);

  return {mirror, weight, std::move(reflecting)};
}

void Snapshot::Impl::shade_pass(FramePass& f, const Reflections& r) {
  Impl& im = *this;
  const FrameView& view = f.view;
  const int width = f.width, height = f.height;
  SnapshotBuffers& out = f.out;
  SnapshotStats& st = f.st;
  const size_t n_objects = scene->objects.size();
  const size_t n = size_t(width) * size_t(height);
  const CameraBasis& basis = f.basis;
  const dmat4& v = f.v;
  const dmat4& vp = f.vp;
  const int64_t mirror = r.mirror;
  const double weight = r.weight;
  const std::vector<bool>& reflecting = r.reflecting;
  // Deferred shading: every pixel once, or one in four and the rest filled on the CPU
  // (shading_step 2; fill_half_size).
  const auto t_shade = std::chrono::steady_clock::now();
  im.update_faces(view);
  glDisable(GL_DEPTH_TEST);
  glBindVertexArray(im.empty_vao);
  const bool reflections = weight > 0 || mirror >= 0;
  out.colour.resize(n);
  if (im.options.shading_step == 1) {
    const Program& d = im.sp->deferred;
    im.use_deferred(d, basis, mirror >= 0, st.lights_used, st.environment_maps > 0);
    glBindFramebuffer(GL_FRAMEBUFFER, im.shade_fbo);
    glViewport(0, 0, width, height);
    glDrawBuffer(GL_COLOR_ATTACHMENT0);
    glUniform1i(d.loc("step"), 1);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    st.pixels_shaded = n;
  } else {
    const Program& d = im.sp->deferred;
    im.use_deferred(d, basis, mirror >= 0, st.lights_used, st.environment_maps > 0);
    const int hw = (width + 1) / 2, hh = (height + 1) / 2;
    glBindFramebuffer(GL_FRAMEBUFFER, im.half_fbo);
    glViewport(0, 0, hw, hh);
    glDrawBuffer(GL_COLOR_ATTACHMENT0);
    glUniform1i(d.loc("step"), 2);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    im.half_readback.resize(size_t(hw) * size_t(hh));
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glReadPixels(0, 0, hw, hh, GL_RGBA, GL_FLOAT, im.half_readback.data());
    check_gl("shading the snapshot at half size");
    const auto t_fill = std::chrono::steady_clock::now();
    fill_half_size(out.object_id, out.depth, im.half_readback, width, height, &out.colour,
                   &im.fixups, &im.fill_marks, &im.fill_blocks);
    st.fill_s = seconds_since(t_fill);
    if (!im.fixups.empty()) im.fixup_pass(basis, mirror >= 0, st, &out.colour);
    st.pixels_shaded = uint64_t(hw) * uint64_t(hh) + im.fixups.size();
  }
  if (reflections) {
    // Glass and mirrors: their objects again, on their own pixels (depth EQUAL against the
    // G-buffer), added to the opaque shading: on the GPU's full-size result, or with half-size
    // shading (whose result is on the CPU) into a cleared target that is then added.
    glBindFramebuffer(GL_FRAMEBUFFER, im.shade_fbo);
    glViewport(0, 0, width, height);
    glDrawBuffer(GL_COLOR_ATTACHMENT0);
    if (im.options.shading_step != 1) {
      const GLfloat zero[] = {0.f, 0.f, 0.f, 0.f};
      glClearBufferfv(GL_COLOR, 0, zero);
    }
    glEnable(GL_DEPTH_TEST);
    const Program& r = im.sp->reflective_pass;
    glUseProgram(r.id);
    im.set_lighting(r, int(st.lights_used), st.environment_maps > 0);
    im.set_surface_camera(r, v, vp, view.camera.eye, width, height);
    glUniform1ui(r.loc("mirror_object"), mirror >= 0 ? GLuint(mirror + 1) : 0u);
    glDepthFunc(GL_EQUAL);
    glDepthMask(GL_FALSE);
    glEnable(GL_BLEND);
    glBlendFunc(GL_ONE, GL_ONE);
    for (size_t i = 0; i < n_objects; ++i)
      if (reflecting[i] || int64_t(i) == mirror) im.draw_surface(r, im.meshes[i], i);
    glDisable(GL_BLEND);
    glDepthMask(GL_TRUE);
    glDisable(GL_DEPTH_TEST);
  }
  glBindVertexArray(0);
  if (im.options.shading_step == 1 || reflections) {
    im.readback.resize(n);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glReadPixels(0, 0, width, height, GL_RGBA, GL_FLOAT, im.readback.data());
    const bool add = im.options.shading_step != 1;
    for_rows_flipped(width, height, [&](size_t src_row, size_t row) {
      const glm::vec4* src = im.readback.data() + src_row;
      vec3* dst = out.colour.data() + row;
      if (add)
        for (int x = 0; x < width; ++x) dst[x] += vec3(src[x]);
      else
        for (int x = 0; x < width; ++x) dst[x] = vec3(src[x]);
    });
  }
  glEnable(GL_DEPTH_TEST);
  check_gl("shading the snapshot");
  st.shade_s = seconds_since(t_shade);
}


}  // namespace sel
