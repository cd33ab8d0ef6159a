#include "selective/memory_estimate.h"

#include <algorithm>
#include <cstdio>
#include <utility>
#include <vector>

namespace sel::selective {

namespace {

// Per-pixel bytes of each stage, from the buffers it allocates. Kept as sums of their parts so
// that a change to a buffer shows where the number comes from.
constexpr uint64_t kRgb = 12, kFloat = 4, kU8 = 1;
constexpr uint64_t kFeatures = 3 * kRgb + 2 * kFloat;  // PixelFeatures: albedo, normal, emitted; depth, luma_m2

// snapshot.cpp's ensure_framebuffer: surface RG32UI 8, motion RG32F 8, normals R32UI 4, texture
// colours RGBA32UI 16, depth 4, shaded colour RGBA32F 16, the half-size shading RGBA32F 16 / 4.
constexpr uint64_t kSnapshotTargets = 8 + 8 + 4 + 16 + 4 + 16 + 16 / 4;
// snapshot_impl.h's readbacks: colour vec4 16, surface uvec2 8, motion vec2 8, the half-size
// vec4 16 / 4, count_visible's uvec2 8, fill marks 1; SnapshotBuffers: object id 4, depth 4,
// motion 8, colour 12.
constexpr uint64_t kSnapshotReadbacks = 16 + 8 + 8 + 16 / 4 + 8 + 1;
constexpr uint64_t kSnapshotBuffers = 4 + 4 + 8 + 12;
// Saliency engine (saliency/engine_impl.h): three float planes per pyramid level from level 1
// (12 / 3), the x-upsampled levels at full width (12 x (1/2 + 1/4 + ...)), the downsampling's
// intermediate (12 / 2), level 1's luminance and edges (4 / 4 each); the composite 4; the
// pipeline's judging and rendered maps 4 each, its fixed pixels and counts 1 each.
constexpr uint64_t kSaliency = 12 / 3 + 12 + 12 / 2 + 2 + kFloat + 2 * kFloat + 2 * kU8;
// The adaptive allocation (adaptive.cpp): the accumulated and the pass's features, the pass
// image inside Tracer::render, the halves' and top-ups' images (img_a, img_b, x_mean, y_mean,
// last, so_far, img_x, img_y, the result), eleven 8-bit count maps (pilot, the halves, counts,
// nx, ny, last_counts, top, to_x, to_y, after_x) and the features' counts, the noise shape, the
// weights and the variance.
constexpr uint64_t kAdaptiveTrace = 2 * kFeatures + kRgb + 9 * kRgb + 12 * kU8 + 3 * kFloat;
// --allocation paper: one render of the counts, with its features, and the guide map.
constexpr uint64_t kPaperTrace = kRgb + kFeatures + kU8 + kFloat;
// Uniform: one render; above 255 spp (Tracer::render_uniform's passes) also the double sums,
// the pass image and the pass's features.
constexpr uint64_t kUniformTrace = kRgb + kFeatures + kU8;
constexpr uint64_t kUniformPassesExtra = 24 + kRgb + kFeatures;
// The denoiser (src/denoise/denoise.cpp's Filter): 16 float planes, the emitted vec3, the
// current and next four-plane lighting, the input variance's copy, the output and the remaining
// variance; while it runs the frame's image, features, counts and guide map are held too.
constexpr uint64_t kDenoiser = 16 * kFloat + kRgb + 2 * 4 * kFloat + kFloat + kRgb + kFloat;
constexpr uint64_t kHeldFrame = kRgb + kFeatures + kU8 + kFloat;
// The writers: the frame's images held, an encoder's copy of the colour (float RGB and 8-bit
// sRGB) and the sample map's float plane; with --aovs the fifteen float planes on top.
constexpr uint64_t kWrite = kHeldFrame + kRgb + kRgb + 3 + kFloat;
constexpr uint64_t kAovPlanes = 15 * kFloat;

// Per vertex: the mesh's positions, normals, uvs and tangents (12 + 12 + 8 + 16), the tracer's
// world copies (12 + 12 + 16), the GL vertex buffer and its coarse levels (about 48).
constexpr uint64_t kPerVertex = 48 + 40 + 48;
// Per triangle: indices and material (16), the tracer's face normals (12) and Embree's BVH
// (about 64), GL's index buffer (12) and the snapshot's face buffer, CPU and GL (16 x 3).
constexpr uint64_t kPerTriangle = 16 + 12 + 64 + 12 + 48;
// Per texel: the decoded RGBA8 and GL's copy with its mip chain (4 x 4/3).
constexpr uint64_t kPerTexelTimes3 = 3 * 4 + 4 * 4;  // thirds of a byte
// Shadow maps: a point or spot light's cube (six 256^2 depth faces), up to 64 kept; a
// directional light's 1024^2 map; the environment cube (six 128^2 RGBA32F faces and depth).
constexpr uint64_t kShadowCube = 6ull * 256 * 256 * 4;
constexpr uint64_t kSunMap = 1024ull * 1024 * 4;
constexpr uint64_t kEnvironment = 6ull * 128 * 128 * (16 + 4);
// The process before any frame (libraries, TBB, Embree, OpenImageIO; selective also Mesa's
// llvmpipe and its shaders), measured: the peak RSS of a 16x16 frame of scenes/test_room.json,
// 186 and 249 MiB.
constexpr uint64_t kBaseUniform = 185ull << 20;
constexpr uint64_t kBaseSelective = 245ull << 20;

}  // namespace

SceneSize scene_size(const Scene& scene) {
  SceneSize s;
  for (const Object& o : scene.objects) {
    s.vertices += o.mesh.positions.size();
    s.triangles += o.mesh.triangles.size();
  }
  for (const Texture& t : scene.textures) s.texels += uint64_t(std::max(0, t.width)) * uint64_t(std::max(0, t.height));
  for (const PunctualLight& l : scene.lights) {
    if (l.type == PunctualType::kDirectional)
      ++s.directional_lights;
    else
      ++s.point_lights;
  }
  return s;
}

uint64_t MemoryEstimate::total() const {
  return base + scene + snapshot + saliency + std::max({trace, denoise, write});
}

MemoryEstimate estimate_memory(const MemoryRequest& r) {
  const uint64_t n = uint64_t(std::max(0, r.width)) * uint64_t(std::max(0, r.height));
  const SceneSize& sc = r.scene;
  MemoryEstimate e;
  e.base = r.selective ? kBaseSelective : kBaseUniform;
  e.scene = sc.vertices * kPerVertex + sc.triangles * kPerTriangle +
            sc.texels * kPerTexelTimes3 / 3;
  if (r.selective) {
    // Emitting triangles become lights too, but the snapshot shades at most 32 and keeps up
    // to 64 cubes: the point lights alone are a fair count of the cubes.
    const uint64_t cubes = std::min<uint64_t>(64, uint64_t(sc.point_lights) + 1);
    e.snapshot = n * (kSnapshotTargets + kSnapshotReadbacks + kSnapshotBuffers) +
                 cubes * kShadowCube + uint64_t(sc.directional_lights) * kSunMap + kEnvironment;
    e.saliency = n * kSaliency;
    e.trace = n * (r.adaptive ? kAdaptiveTrace : kPaperTrace);
  } else {
    e.trace = n * (kUniformTrace + (r.uniform_passes ? kUniformPassesExtra : 0));
  }
  if (r.denoise) e.denoise = n * (kDenoiser + kHeldFrame);
  e.write = n * (kWrite + (r.aovs ? kAovPlanes : 0));
  return e;
}

std::string format_bytes(uint64_t bytes) {
  char buf[32];
  if (bytes >= (uint64_t(1) << 30))
    std::snprintf(buf, sizeof buf, "%.1f GiB", double(bytes) / double(uint64_t(1) << 30));
  else
    std::snprintf(buf, sizeof buf, "%.0f MiB", double(bytes) / double(uint64_t(1) << 20));
  return buf;
}

std::string MemoryEstimate::describe() const {
  // The largest phase is the one that counts; the others overlap it in time.
  const uint64_t phase = std::max({trace, denoise, write});
  const char* phase_name = phase == trace ? "image and features" : phase == denoise ? "denoiser" : "writing";
  std::vector<std::pair<uint64_t, const char*>> parts = {
      {phase, phase_name}, {snapshot, "snapshot"}, {saliency, "saliency"},
      {scene, "scene"},    {base, "program"}};
  std::stable_sort(parts.begin(), parts.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  std::string out;
  for (const auto& [bytes, name] : parts) {
    if (bytes < (uint64_t(1) << 20)) continue;  // "0 MiB" says nothing
    if (!out.empty()) out += ", ";
    out += std::string(name) + " " + format_bytes(bytes);
  }
  return out;
}

}  // namespace sel::selective
