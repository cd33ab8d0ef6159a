#include "snapshot/snapshot.h"

// The snapshot's construction (its programs, framebuffers and shadow maps) and a frame's run
// through the passes; count_visible.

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

#include "core/timing.h"
#include "snapshot/lod.h"
#include "snapshot/shaders.h"
#include "snapshot/snapshot_impl.h"

namespace sel {

using namespace snapshot_detail;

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

SnapshotBuffers Snapshot::render(const FrameView& view, int width, int height,
                                 VisibilityMethod visibility, SnapshotStats* stats) {
  SnapshotBuffers out;
  render(view, width, height, &out, visibility, stats);
  return out;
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
  FramePass f{view, width, height, out, st, moving, false, v, vp, basis};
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

}  // namespace sel
