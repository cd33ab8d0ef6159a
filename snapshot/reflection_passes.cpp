// The reflections: one planar mirror's mirrored pass, and an environment cube map for the
// other glass and mirrors in view.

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

}  // namespace sel
