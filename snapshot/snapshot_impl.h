// The snapshot's state between its passes (internal to snapshot/): one frame's FramePass and
// Snapshot::Impl, its GL objects and the passes' declarations. The passes live one file each
// (gbuffer_pass, shadow_pass, reflection_passes, shade_pass), the draws they share in
// draw.cpp, the scene's upload in upload.cpp; snapshot.cpp builds the programs and runs a frame.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "snapshot/gl_context.h"
#include "snapshot/gl_objects.h"
#include "snapshot/preview_lights.h"
#include "snapshot/snapshot.h"

namespace sel {

using snapshot_detail::dmat4;
using snapshot_detail::GpuMesh;
using snapshot_detail::MaterialGpu;
using snapshot_detail::Program;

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

}  // namespace sel
