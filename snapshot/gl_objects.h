// The snapshot's GL objects and view geometry (internal to snapshot/): meshes, textures and
// programs as GL holds them, the reversed-Z cameras, the cube-map faces the shadow and
// environment passes draw, and the constants that pick a mesh's level of detail.
#pragma once

#define GL_GLEXT_PROTOTYPES
#include <GL/gl.h>
#include <GL/glext.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <glm/glm.hpp>
#include <initializer_list>
#include <vector>

#include "core/scene.h"
#include "snapshot/gl_context.h"
#include "snapshot/preview_lights.h"

namespace sel::snapshot_detail {

using glm::dmat4;
using glm::dvec3;

constexpr uint32_t kBackgroundCode = 0xffffffffu;  // shaders.h's kGbufferCodes

bool same_camera(const Camera& a, const Camera& b);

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

GLuint compile(GLenum type, std::initializer_list<const char*> parts);

GLuint link_program(GLuint vs, GLuint fs);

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
                    bool uvs = false);

// Right-handed look-at and a reversed-Z perspective (depth 1 at near, 0 at far, float depth
// buffer): precision relative to distance everywhere, so coplanar-looking layers a thousandth
// of the scene apart (the Cornell light under its ceiling) still sort.
// Cameras and their products with object transforms are made in double and rounded once: far
// from the origin (1e5), a float view matrix's translation cancels against the vertices' and
// leaves depth wrong by an ulp of 1e5 (0.008), 0.2 % of a room-sized depth.
dmat4 look_at(const vec3& eye, const vec3& centre, const vec3& up);

dmat4 view_matrix(const Camera& c);

dmat4 projection(float tan_half_fov, float aspect, float near_z);

// The camera's own near plane (glTF's znear) clips what is nearer, as the tracer's camera rays
// start there; otherwise near_z.
dmat4 projection(const Camera& c, float aspect, float near_z);

// How far from the eye the near plane of projection(c, aspect, near_z) reaches: the distance of
// its frustum corners (with 1 % to spare). A solid wholly farther is not cut by it.
float near_plane_reach(const Camera& c, float aspect, float near_z);

void set_back_face_culling(bool on);

// An object's transform with its meshes' local origin folded in (the vertex buffers hold
// positions minus that origin, so they stay small wherever the object is).
dmat4 placed(const mat4& object_to_world, const vec3& origin);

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
bool box_in_face(const Bounds& box, const vec3& apex, int f);

// Whether any direction of face f's pyramid points to the front of a one-sided panel.
bool face_sees_front(int f, const vec3& normal);

// Whether a spot's cone (half-angle acos(cos_outer) around unit `axis`) can have directions in
// face f's pyramid: not when it lies wholly outside one of the pyramid's four side planes.
bool cone_meets_face(int f, const vec3& axis, float cos_outer);

// Triangles all of one mirror material, in one plane: drawn as a mirrored pass, not from the
// environment map.
bool planar_mirror(const Mesh& mesh, const std::vector<Material>& materials);

struct MaterialGpu {
  glm::vec4 kd_type, ks_alpha, kt_ior, emission_sides;
};

struct LightGpu {
  glm::vec4 position_range, normal_area, radiance_sides, params;
};

MaterialGpu gpu_material(const Material& m);

// A glTF blend with a metallic-roughness map, for faces whose G-buffer holds the map
// (shaders.h, shade_opaque's type 5): base colour, then specularity, metallic and perceptual
// roughness, which the map's blue and green multiply per pixel.
MaterialGpu gpu_blend_material(const Material& m);

// A texture's GL object: sRGB8_ALPHA8, so that GL decodes before it filters (in linear light,
// as Texture::sample does), glTF's wrap modes, bilinear magnification (or nearest) and
// trilinear minification over a full mip chain (README, "Textures").
GLuint upload_texture(const Texture& t);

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

GLuint make_texture_2d(GLenum format, int w, int h, GLenum filter);

GLuint make_depth_renderbuffer(int w, int h);

void check_framebuffer(const char* what);

// The uniforms of shaders.h's kPixelRay.
void set_pixel_ray(const Program& p, const CameraBasis& basis);

// Rows in parallel, GL's row order in and ours out (TBB; a 900x900 frame's buffers are 13 MB).
template <class F>
void for_rows_flipped(int width, int height, F&& f) {
  tbb::parallel_for(tbb::blocked_range<int>(0, height, 32), [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y < r.end(); ++y)
      f(size_t(height - 1 - y) * size_t(width), size_t(y) * size_t(width));
  });
}

}  // namespace sel::snapshot_detail
