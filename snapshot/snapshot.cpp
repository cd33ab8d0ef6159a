#include "snapshot/snapshot.h"

#define GL_GLEXT_PROTOTYPES
#include <GL/gl.h>
#include <GL/glext.h>
#include <GL/osmesa.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <string>

#include "snapshot/gl_context.h"

namespace sel {

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Model-space pass: object id, linear view depth and screen motion in one draw. The previous
// position is interpolated in clip space and divided per fragment, so motion is exact for every
// point of a triangle, not only its vertices.
const char* kVertexShader = R"(#version 450 core
layout(location = 0) in vec3 position;
uniform mat4 model;
uniform mat4 prev_model;
uniform mat4 view;
uniform mat4 view_proj;
uniform mat4 prev_view_proj;
out vec4 prev_clip;
out float view_depth;
void main() {
  vec4 world = model * vec4(position, 1.0);
  gl_Position = view_proj * world;
  prev_clip = prev_view_proj * (prev_model * vec4(position, 1.0));
  view_depth = -(view * world).z;
}
)";

const char* kFragmentShader = R"(#version 450 core
in vec4 prev_clip;
in float view_depth;
uniform uint object_id;
uniform vec2 viewport;
// One RGBA32F target (id as an exact float below 2^24, depth, motion x, motion y): a single
// readback, which llvmpipe does far faster than three of other formats.
layout(location = 0) out vec4 out_buffers;
void main() {
  vec2 prev = (prev_clip.xy / prev_clip.w * 0.5 + 0.5) * viewport;
  vec2 m = gl_FragCoord.xy - prev;  // window space, y up
  out_buffers = vec4(float(object_id), view_depth, m.x, -m.y);  // motion in raster space, y down
}
)";

GLuint compile(GLenum type, const char* source) {
  const GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &source, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetShaderInfoLog(s, sizeof log, nullptr, log);
    throw GlError(std::string("snapshot shader does not compile: ") + log);
  }
  return s;
}

GLuint link_program(const char* vs, const char* fs) {
  const GLuint v = compile(GL_VERTEX_SHADER, vs), f = compile(GL_FRAGMENT_SHADER, fs);
  const GLuint p = glCreateProgram();
  glAttachShader(p, v);
  glAttachShader(p, f);
  glLinkProgram(p);
  glDeleteShader(v);
  glDeleteShader(f);
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetProgramInfoLog(p, sizeof log, nullptr, log);
    throw GlError(std::string("snapshot shaders do not link: ") + log);
  }
  return p;
}

struct GpuMesh {
  GLuint vao = 0, vbo = 0, ibo = 0;
  GLsizei index_count = 0;
};

// Right-handed look-at and a reversed-Z perspective (depth 1 at near, 0 at far, float depth
// buffer): precision relative to distance everywhere, so coplanar-looking layers a thousandth
// of the scene apart (the Cornell light under its ceiling) still sort.
mat4 view_matrix(const Camera& c) { return glm::lookAt(c.eye, c.look_at, c.up); }

mat4 projection(const Camera& c, float aspect, float near_z) {
  const float f = 1.f / std::tan(glm::radians(c.fov_deg) * 0.5f);
  mat4 p(0.f);
  p[0][0] = f / aspect;
  p[1][1] = f;
  p[2][3] = -1.f;
  p[3][2] = near_z;  // infinite far plane: z_ndc = near / -z_view
  return p;
}

}  // namespace

struct Snapshot::Impl {
  const Scene* scene = nullptr;
  GlContext context;
  GLuint program = 0;
  std::vector<GpuMesh> meshes;
  GLuint fbo = 0, tex_buffers = 0, rb_z = 0;
  int fb_width = 0, fb_height = 0;
  std::vector<glm::vec4> readback;  // reused: fresh pages cost ~8 us each on these machines
  // Near plane: far enough to keep precision, near enough to clip nothing the tracer sees (the
  // tracer starts its rays at the eye). From the scene's size, once: bounds walk every vertex.
  float near_z = 1e-6f;
  std::vector<GLuint> queries;
  GLint u_model = -1, u_prev_model = -1, u_view = -1, u_view_proj = -1, u_prev_view_proj = -1,
        u_object_id = -1, u_viewport = -1;

  void ensure_framebuffer(int w, int h);
  void draw_object(size_t i, const FrameView& view);
};

Snapshot::Snapshot(const Scene& scene) : impl_(std::make_unique<Impl>()) {
  Impl& im = *impl_;
  im.scene = &scene;
  if (scene.objects.size() >= (size_t(1) << 24))
    throw GlError(
        "the snapshot stores object ids as exact floats: at most 16777215 objects, the "
        "scene has " +
        std::to_string(scene.objects.size()));
  // glClipControl is not exported by libOSMesa; its 4.5 context has it.
  auto clip_control = reinterpret_cast<PFNGLCLIPCONTROLPROC>(OSMesaGetProcAddress("glClipControl"));
  if (!clip_control) throw GlError("OSMesa does not provide glClipControl (OpenGL 4.5)");
  clip_control(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
  const Bounds bounds = scene.bounds(0);
  im.near_z = 1e-6f * (bounds.empty() ? 1.f : std::max(glm::length(bounds.extent()), 1e-30f));
  im.program = link_program(kVertexShader, kFragmentShader);
  im.u_model = glGetUniformLocation(im.program, "model");
  im.u_prev_model = glGetUniformLocation(im.program, "prev_model");
  im.u_view = glGetUniformLocation(im.program, "view");
  im.u_view_proj = glGetUniformLocation(im.program, "view_proj");
  im.u_prev_view_proj = glGetUniformLocation(im.program, "prev_view_proj");
  im.u_object_id = glGetUniformLocation(im.program, "object_id");
  im.u_viewport = glGetUniformLocation(im.program, "viewport");

  im.meshes.resize(scene.objects.size());
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const Mesh& m = scene.objects[i].mesh;
    GpuMesh& g = im.meshes[i];
    g.index_count = GLsizei(m.triangles.size() * 3);
    glGenVertexArrays(1, &g.vao);
    glBindVertexArray(g.vao);
    glGenBuffers(1, &g.vbo);
    glBindBuffer(GL_ARRAY_BUFFER, g.vbo);
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(m.positions.size() * sizeof(vec3)), m.positions.data(),
                 GL_STATIC_DRAW);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(vec3), nullptr);
    glGenBuffers(1, &g.ibo);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.ibo);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(m.triangles.size() * sizeof(glm::uvec3)),
                 m.triangles.data(), GL_STATIC_DRAW);
  }
  glBindVertexArray(0);
  im.queries.resize(scene.objects.size());
  if (!im.queries.empty()) glGenQueries(GLsizei(im.queries.size()), im.queries.data());
  check_gl("uploading the scene's meshes");
}

Snapshot::~Snapshot() {
  if (!impl_) return;
  Impl& im = *impl_;
  for (GpuMesh& g : im.meshes) {
    glDeleteBuffers(1, &g.vbo);
    glDeleteBuffers(1, &g.ibo);
    glDeleteVertexArrays(1, &g.vao);
  }
  if (!im.queries.empty()) glDeleteQueries(GLsizei(im.queries.size()), im.queries.data());
  if (im.fbo) {
    glDeleteFramebuffers(1, &im.fbo);
    glDeleteTextures(1, &im.tex_buffers);
    glDeleteRenderbuffers(1, &im.rb_z);
  }
  glDeleteProgram(im.program);
}

std::string Snapshot::renderer() const { return impl_->context.renderer(); }

void Snapshot::Impl::ensure_framebuffer(int w, int h) {
  if (fbo && w == fb_width && h == fb_height) return;
  if (fbo) {
    glDeleteFramebuffers(1, &fbo);
    glDeleteTextures(1, &tex_buffers);
    glDeleteRenderbuffers(1, &rb_z);
  }
  glGenTextures(1, &tex_buffers);
  glBindTexture(GL_TEXTURE_2D, tex_buffers);
  glTexStorage2D(GL_TEXTURE_2D, 1, GL_RGBA32F, w, h);
  glGenRenderbuffers(1, &rb_z);
  glBindRenderbuffer(GL_RENDERBUFFER, rb_z);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, w, h);
  glGenFramebuffers(1, &fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, tex_buffers, 0);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, rb_z);
  const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
  if (status != GL_FRAMEBUFFER_COMPLETE)
    throw GlError("the snapshot's framebuffer (RGBA32F, DEPTH32F) is incomplete");
  fb_width = w;
  fb_height = h;
  check_gl("creating the snapshot's framebuffer");
}

void Snapshot::Impl::draw_object(size_t i, const FrameView& view) {
  glUniformMatrix4fv(u_model, 1, GL_FALSE, glm::value_ptr(view.object_to_world[i]));
  glUniformMatrix4fv(u_prev_model, 1, GL_FALSE, glm::value_ptr(view.prev_object_to_world[i]));
  glUniform1ui(u_object_id, GLuint(i + 1));
  glBindVertexArray(meshes[i].vao);
  glDrawElements(GL_TRIANGLES, meshes[i].index_count, GL_UNSIGNED_INT, nullptr);
}

SnapshotBuffers Snapshot::render(const FrameView& view, int width, int height,
                                 VisibilityMethod visibility, SnapshotStats* stats) {
  SnapshotBuffers out;
  render(view, width, height, &out, visibility, stats);
  return out;
}

void Snapshot::render(const FrameView& view, int width, int height, SnapshotBuffers* out_ptr,
                      VisibilityMethod visibility, SnapshotStats* stats) {
  SnapshotBuffers& out = *out_ptr;
  Impl& im = *impl_;
  const Scene& scene = *im.scene;
  if (view.object_to_world.size() != scene.objects.size() ||
      view.prev_object_to_world.size() != scene.objects.size())
    throw std::invalid_argument("FrameView does not match the scene's objects");
  if (width <= 0 || height <= 0) throw std::invalid_argument("snapshot size must be positive");
  const auto t0 = std::chrono::steady_clock::now();
  im.context.make_current();
  im.ensure_framebuffer(width, height);
  glBindFramebuffer(GL_FRAMEBUFFER, im.fbo);
  glViewport(0, 0, width, height);
  const GLenum draw_buffer = GL_COLOR_ATTACHMENT0;
  glDrawBuffers(1, &draw_buffer);
  const GLfloat clear_buffers[] = {0.f, INFINITY, 0.f, 0.f};  // background: id 0, depth +inf
  glClearBufferfv(GL_COLOR, 0, clear_buffers);
  const GLfloat far_depth = 0.f;  // reversed Z
  glClearBufferfv(GL_DEPTH, 0, &far_depth);
  glEnable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);  // every surface is seen from both sides, as in the tracer

  const float aspect = float(width) / float(height);
  const float near_z = im.near_z;
  const mat4 v = view_matrix(view.camera), pv = view_matrix(view.prev_camera);
  const mat4 vp = projection(view.camera, aspect, near_z) * v;
  const mat4 prev_vp = projection(view.prev_camera, aspect, near_z) * pv;
  glUseProgram(im.program);
  glUniformMatrix4fv(im.u_view, 1, GL_FALSE, glm::value_ptr(v));
  glUniformMatrix4fv(im.u_view_proj, 1, GL_FALSE, glm::value_ptr(vp));
  glUniformMatrix4fv(im.u_prev_view_proj, 1, GL_FALSE, glm::value_ptr(prev_vp));
  glUniform2f(im.u_viewport, float(width), float(height));

  SnapshotStats st;
  out.width = width;
  out.height = height;
  out.visible_pixels.assign(scene.objects.size(), 0);
  if (visibility == VisibilityMethod::kQueries) {
    // Depth pre-pass, then each object drawn again inside its query with depth EQUAL: the
    // samples that pass are the pixels where it is the nearest surface.
    glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
    glDepthFunc(GL_GREATER);
    for (size_t i = 0; i < scene.objects.size(); ++i) im.draw_object(i, view);
    glDepthMask(GL_FALSE);
    glDepthFunc(GL_EQUAL);
    for (size_t i = 0; i < scene.objects.size(); ++i) {
      glBeginQuery(GL_SAMPLES_PASSED, im.queries[i]);
      im.draw_object(i, view);
      glEndQuery(GL_SAMPLES_PASSED);
    }
    st.occlusion_queries = uint32_t(scene.objects.size());
    for (size_t i = 0; i < scene.objects.size(); ++i) {
      GLuint n = 0;
      glGetQueryObjectuiv(im.queries[i], GL_QUERY_RESULT, &n);
      out.visible_pixels[i] = n;
    }
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    // The buffers: visible objects only, depth EQUAL against the pre-pass.
    for (size_t i = 0; i < scene.objects.size(); ++i) {
      if (out.visible_pixels[i] == 0) continue;
      im.draw_object(i, view);
      ++st.objects_drawn;
      st.triangles_drawn += scene.objects[i].mesh.triangles.size();
    }
    glDepthMask(GL_TRUE);
  } else {
    glDepthFunc(GL_GREATER);
    for (size_t i = 0; i < scene.objects.size(); ++i) {
      im.draw_object(i, view);
      ++st.objects_drawn;
      st.triangles_drawn += scene.objects[i].mesh.triangles.size();
    }
  }
  glBindVertexArray(0);
  glFinish();
  check_gl("drawing the snapshot");
  st.draw_s = seconds_since(t0);

  const auto t1 = std::chrono::steady_clock::now();
  const size_t n = size_t(width) * size_t(height);
  im.readback.resize(n);
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  glReadPixels(0, 0, width, height, GL_RGBA, GL_FLOAT, im.readback.data());
  check_gl("reading the snapshot back");
  out.object_id.resize(n);
  out.depth.resize(n);
  out.motion.resize(n);
  // GL's row 0 is the bottom; ours is the top.
  for (int y = 0; y < height; ++y) {
    const glm::vec4* src = im.readback.data() + size_t(height - 1 - y) * size_t(width);
    const size_t row = size_t(y) * size_t(width);
    for (int x = 0; x < width; ++x) {
      out.object_id[row + size_t(x)] = uint32_t(src[x].x);
      out.depth[row + size_t(x)] = src[x].y;
      out.motion[row + size_t(x)] = vec2(src[x].z, src[x].w);
    }
  }
  if (visibility == VisibilityMethod::kHistogram)
    for (uint32_t id : out.object_id)
      if (id) ++out.visible_pixels[id - 1];
  st.readback_s = seconds_since(t1);
  if (stats) *stats = st;
}

}  // namespace sel
