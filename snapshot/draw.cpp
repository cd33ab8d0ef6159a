// The draws every pass shares: placing objects, their levels of detail and culling, the
// G-buffer's targets, the cameras and lights as uniforms, one object's draw.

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

}  // namespace sel
