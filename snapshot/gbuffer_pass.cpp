// The G-buffer pass: every object in view drawn nearest first, and its targets read back
// (ids, depth, motion, normals, the texture's colours).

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

}  // namespace sel
