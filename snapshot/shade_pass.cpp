// The shading pass: the deferred shading of the G-buffer (full or half size, then the fill and
// its fix-ups) and the forward draws of what the G-buffer cannot shade.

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

namespace {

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
