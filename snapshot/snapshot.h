// The snapshot: a rasterized preview of one frame, drawn with OSMesa (llvmpipe) into CPU
// buffers that line up pixel for pixel with the tracer's image (same camera model, same pixel
// centres, row 0 at the top).
//
// One frame: a G-buffer pass (object id, linear view depth, screen motion, normal, material,
// texture colours) and per-object visibility from an id-buffer histogram or occlusion queries;
// then, for the lights that reach a visible object (at most `max_lights`, the most
// significant: emitters and the scene's point, spot and directional lights), culled cube shadow
// maps over coarse meshes (an orthographic map per directional light); a cube environment map only
// when glass or a curved mirror is visible; a mirrored pass for a visible planar mirror; and one
// deferred shading pass. The lighting model is in preview_lights.h, the shading in shaders.h, the
// reasons in README.md.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "core/scene.h"

namespace sel {

enum class VisibilityMethod {
  kHistogram,  // count the id buffer's pixels per object (cheap with many objects)
  kQueries,    // the paper's way: depth pre-pass, then one occlusion query per object
};

struct SnapshotOptions {
  bool shade = true;              // false: the model-space buffers only
  int max_lights = 32;            // K: lights shaded (and shadowed) per frame, 1 to kMaxLights
  int shadow_resolution = 256;    // texels per cube-map face
  int environment_resolution = 128;
  float ambient_scale = 1.f;      // times the ambient term of preview_lights.h
  float light_cutoff = 0.01f;     // light range: where it falls to this fraction of the ambient
  float min_alpha = 0.05f;        // roughness floor for highlights of ideal specular lobes
  // 2: shade one pixel in four and fill the others from those of the same object (pixels with
  // none, on features under two pixels wide, are shaded too); 1: shade every pixel.
  int shading_step = 2;
  // Keep shadow-map faces from frame to frame while nothing in the scene moves but the camera
  // (a face is made the first time a frame needs it); false: every frame makes its own.
  bool reuse_shadow_maps = true;
  // Cull the back faces of closed solids (of 1024 triangles or more) seen from outside in the
  // G-buffer and mirror passes: the same buffers and image, less llvmpipe triangle setup.
  // false draws them, to check that.
  bool cull_closed = true;

  static constexpr int kMaxLights = 64;
};

struct SnapshotBuffers {
  int width = 0;
  int height = 0;
  // Per pixel, row 0 at the top.
  std::vector<uint32_t> object_id;  // object index + 1; 0 where no object covers the centre
  std::vector<float> depth;         // linear view depth (along the view axis); +inf on background
  std::vector<vec2> motion;         // raster position now minus in the previous frame, in pixels
                                    // (x right, y down); 0 on background
  std::vector<vec3> colour;         // the shaded preview, linear radiance; empty if not shaded
  // Per object: pixels whose centre it covers.
  std::vector<uint64_t> visible_pixels;
};

struct SnapshotStats {
  double draw_s = 0;      // G-buffer pass (finished), readback excluded
  double readback_s = 0;  // copying the buffers to the CPU
  double shadow_s = 0;    // shadow maps
  double environment_s = 0;  // environment cube map and planar mirror
  double shade_s = 0;     // deferred shading and its readback
  double fill_s = 0;      // of shade_s: the half-size shading's fill on the CPU
  double total_s = 0;     // the whole frame, readbacks included
  bool moving = false;    // camera or objects moved since the previous frame (else no motion pass)
  uint64_t triangles_drawn = 0;  // G-buffer pass
  uint32_t objects_drawn = 0;
  uint32_t objects_culled = 0;   // outside the view pyramid: not drawn, no query
  uint32_t back_faces_culled = 0;  // objects drawn without their back faces (cull_closed)
  uint32_t occlusion_queries = 0;
  // Lights: in the scene, reaching a visible object, shaded (at most max_lights).
  uint32_t lights = 0;
  uint32_t lights_reaching_screen = 0;
  uint32_t lights_used = 0;
  uint32_t shadow_maps = 0;       // cube shadow maps made (one per point-like light used)
  uint32_t shadow_faces = 0;      // faces drawn; faces facing away or seeing nothing are skipped
  uint32_t shadow_faces_reused = 0;  // faces needed and kept from an earlier frame
  uint32_t sun_maps = 0;             // directional lights' orthographic maps made (one per light)
  uint64_t shadow_triangles = 0;
  uint32_t environment_maps = 0;  // cube environment maps made (0 or 1)
  uint64_t environment_triangles = 0;
  uint64_t pixels_shaded = 0;     // pixels the deferred shading ran for, fix-ups included
  uint32_t planar_mirrors = 0;    // mirrored passes drawn
  uint64_t mirror_triangles = 0;
};

class Snapshot {
 public:
  // Creates the GL context and uploads every mesh once. Throws GlError when OSMesa lacks what
  // the snapshot needs.
  explicit Snapshot(const Scene& scene, const SnapshotOptions& options = {});
  ~Snapshot();
  Snapshot(const Snapshot&) = delete;
  Snapshot& operator=(const Snapshot&) = delete;

  // The buffers of `view` at width x height into `out`, whose vectors are reused: per-frame
  // work should not allocate (fresh pages cost ~8 us each on these machines).
  void render(const FrameView& view, int width, int height, SnapshotBuffers* out,
              VisibilityMethod visibility = VisibilityMethod::kHistogram,
              SnapshotStats* stats = nullptr);
  // The same, into new buffers.
  SnapshotBuffers render(const FrameView& view, int width, int height,
                         VisibilityMethod visibility = VisibilityMethod::kHistogram,
                         SnapshotStats* stats = nullptr);

  // Visible pixels per object alone (`visible` gets one count per object), for the frames
  // before the one a saliency map is made for: the G-buffer's geometry and depth test with an
  // id-only target and no shading, so the counts equal render()'s visible_pixels.
  void count_visible(const FrameView& view, int width, int height,
                     std::vector<uint64_t>* visible);

  std::string renderer() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sel
