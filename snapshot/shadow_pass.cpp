// The light pass: the lights that reach what the frame sees, and their shadow maps (cube maps
// for point and spot lights and emitters, orthographic maps for directional lights).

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

}  // namespace sel
