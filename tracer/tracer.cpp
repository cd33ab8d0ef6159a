// Geometry and lights for the path tracer, and the render loop over tiles.
//
// Static objects are baked into world space and attached straight to the top-level Embree scene
// (one flat BVH, the fastest to trace); each animated object gets its own child scene, built once,
// and an instance whose transform set_frame() updates, so a new frame re-commits only the top
// level. The per-sample code lives in integrator.h.
#include "tracer/tracer.h"

#include <pmmintrin.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <xmmintrin.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cfloat>
#include <chrono>
#include <mutex>
#include <stdexcept>
#include <vector>

#include "core/timing.h"
#include "tracer/embree_device.h"
#include "tracer/integrator.h"

namespace sel {

namespace {

// Embree's intersection and occlusion filter for the geometry of a masked object: a candidate
// hit where the alpha is below the cutoff is refused, and traversal goes on behind it, so camera,
// bounce and shadow rays (single or packets of any width) all see through the same holes.
// The geometry's user data is its object: instanced or not, the hit's own geometry is the one
// whose filter runs, so no id mapping is needed.
void alpha_filter(const RTCFilterFunctionNArguments* args) {
  const auto& og = *static_cast<const ObjectGeometry*>(args->geometryUserPtr);
  const unsigned n = args->N;
  for (unsigned i = 0; i < n; ++i) {
    if (args->valid[i] != -1) continue;
    const uint32_t prim = RTCHitN_primID(args->hit, n, i);
    // A BLEND surface's coin: a hash of the ray and the triangle, so a ray meets the same
    // surface the same way however often traversal offers the hit, and the image is fixed by the
    // seed whatever the threads.
    float chance = 0.f;
    if (og.alpha[og.material[prim]].coverage) {
      uint32_t h = hash_u32(prim);
      for (const float f : {RTCRayN_org_x(args->ray, n, i), RTCRayN_org_y(args->ray, n, i),
                            RTCRayN_org_z(args->ray, n, i), RTCRayN_dir_x(args->ray, n, i),
                            RTCRayN_dir_y(args->ray, n, i), RTCRayN_dir_z(args->ray, n, i)})
        h = hash_combine(h, std::bit_cast<uint32_t>(f));
      chance = float(h >> 8) * 0x1p-24f;
    }
    if (!alpha_passes(og, prim, RTCHitN_u(args->hit, n, i), RTCHitN_v(args->hit, n, i), chance))
      args->valid[i] = 0;
  }
}

// `masked`: the object to filter hits by (alpha_filter), or null for no filter at all, which
// keeps Embree's fast path for every object without masked materials.
RTCGeometry make_triangle_geometry(RTCDevice device, const std::vector<vec3>& positions,
                                   const std::vector<glm::uvec3>& triangles,
                                   const ObjectGeometry* masked) {
  RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
      g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), positions.size()));
  auto* idx = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(
      g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), triangles.size()));
  check_embree("allocating a triangle mesh");
  std::memcpy(v, positions.data(), positions.size() * sizeof(vec3));
  std::memcpy(idx, triangles.data(), triangles.size() * sizeof(glm::uvec3));
  if (masked) {
    rtcSetGeometryUserData(g, const_cast<ObjectGeometry*>(masked));
    rtcSetGeometryIntersectFilterFunction(g, alpha_filter);
    rtcSetGeometryOccludedFilterFunction(g, alpha_filter);
  }
  rtcCommitGeometry(g);
  return g;
}

}  // namespace

Tracer::Tracer(const Scene& scene) : impl_(std::make_unique<Impl>()) {
  const auto t0 = std::chrono::steady_clock::now();
  Impl& im = *impl_;
  im.scene = &scene;
  RTCDevice device = embree_device();

  im.materials.reserve(scene.materials.size());
  for (const Material& m : scene.materials)
    im.materials.push_back(make_shading_material(m, scene.textures));
  for (const ShadingMaterial& m : im.materials) {
    im.colour_textures = im.colour_textures || m.colour_texture != nullptr || m.blend;
    im.rough_glass = im.rough_glass || (m.type == MaterialType::Glass && m.ggx) ||
                     (m.blend && m.glass > 0.f);
  }
  im.background = scene.background;
  im.alpha.resize(scene.materials.size());
  bool any_masked = false;
  for (size_t k = 0; k < scene.materials.size(); ++k) {
    const Material& m = scene.materials[k];
    AlphaMaterial& a = im.alpha[k];
    if (!m.masked() && !m.alpha_blend) continue;
    const Texture* tex = im.materials[k].colour_texture;
    if (m.alpha_blend) {
      a.coverage = true;
      a.kind = AlphaMaterial::kTextured;  // cut by the filter's coin
      a.texture = tex;
      a.alpha = m.alpha;
      a.mean_alpha = tex ? tex->mean_alpha() : 1.f;
      a.opaque_without_uvs = false;
      if (m.alpha * a.mean_alpha >= 1.f && (!tex || tex->mean_alpha() >= 1.f))
        a.kind = AlphaMaterial::kOpaque, a.coverage = false;  // covers everywhere
    } else if (!tex) {
      a.kind = m.alpha >= m.alpha_cutoff ? AlphaMaterial::kOpaque : AlphaMaterial::kHidden;
    } else {
      a.kind = AlphaMaterial::kTextured;
      a.texture = tex;
      a.alpha = m.alpha;
      a.cutoff = m.alpha_cutoff;
      a.opaque_without_uvs = m.alpha * tex->mean_alpha() >= m.alpha_cutoff;
    }
    any_masked = any_masked || a.kind != AlphaMaterial::kOpaque;
  }

  Bounds b = scene.bounds(0);
  const float extent = b.empty() ? 1.f : std::max(glm::length(b.extent()), 1e-30f);
  // A floor under the per-point bound (which is 0 along an exact coordinate): far below any
  // feature, above float underflow.
  im.offset_abs = std::max(extent * 0x1p-32f, 1e-30f);

  im.top = rtcNewScene(device);
  im.objects.resize(scene.objects.size());
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const Object& o = scene.objects[i];
    ObjectGeometry& og = im.objects[i];
    og.triangles = o.mesh.triangles.data();
    og.material = o.mesh.material.data();
    // uvs are per vertex and need no transform; a count that does not match is no uvs.
    og.uvs = o.mesh.uvs.size() == o.mesh.positions.size() && o.mesh.has_uvs() ? o.mesh.uvs.data()
                                                                              : nullptr;
    og.instanced = o.animated();
    if (o.mesh.triangles.empty()) continue;
    // A filter only where some triangle can be cut here (a mask is opaque without uvs when its
    // texture's mean alpha passes).
    for (size_t f = 0; any_masked && f < o.mesh.material.size() && !og.alpha; ++f) {
      const AlphaMaterial& a = im.alpha[o.mesh.material[f]];
      const bool cuts = a.kind == AlphaMaterial::kHidden ||
                        (a.kind == AlphaMaterial::kTextured && (og.uvs || !a.opaque_without_uvs));
      if (cuts) og.alpha = im.alpha.data();
    }
    const ObjectGeometry* masked = og.alpha ? &og : nullptr;
    if (!og.instanced) {
      // Bake the (constant) transform so that static geometry traces without instancing.
      const mat4 m = o.track.at(0.f).matrix();
      const mat3 nm = glm::transpose(glm::inverse(mat3(m)));
      og.world_positions.resize(o.mesh.positions.size());
      for (size_t v = 0; v < o.mesh.positions.size(); ++v)
        og.world_positions[v] = vec3(m * vec4(o.mesh.positions[v], 1.f));
      if (o.mesh.has_normals()) {
        og.world_normals.resize(o.mesh.normals.size());
        for (size_t v = 0; v < o.mesh.normals.size(); ++v)
          og.world_normals[v] = glm::normalize(nm * o.mesh.normals[v]);
      }
      if (o.mesh.tangents.size() == o.mesh.positions.size() && og.uvs) {
        const float hand = glm::determinant(mat3(m)) < 0.f ? -1.f : 1.f;
        og.world_tangents.resize(o.mesh.tangents.size());
        for (size_t v = 0; v < o.mesh.tangents.size(); ++v) {
          const glm::vec4& t = o.mesh.tangents[v];
          og.world_tangents[v] = glm::vec4(mat3(m) * vec3(t), hand * t.w);
        }
        og.tangents = og.world_tangents.data();
      }
      og.face_normals.resize(o.mesh.triangles.size());
      for (size_t f = 0; f < o.mesh.triangles.size(); ++f) {
        const glm::uvec3 t = o.mesh.triangles[f];
        const vec3& a = og.world_positions[t.x];
        const vec3 n = glm::cross(og.world_positions[t.y] - a, og.world_positions[t.z] - a);
        // Double precision: a triangle of the loader's smallest area still has a unit normal.
        og.face_normals[f] = vec3(glm::normalize(glm::dvec3(n)));
      }
      og.positions = og.world_positions.data();
      og.normals = og.world_normals.empty() ? nullptr : og.world_normals.data();
      RTCGeometry g = make_triangle_geometry(device, og.world_positions, o.mesh.triangles, masked);
      const uint32_t id = rtcAttachGeometry(im.top, g);
      rtcReleaseGeometry(g);
      if (im.geom_object.size() <= id) im.geom_object.resize(id + 1, -1);
      im.geom_object[id] = int32_t(i);
    } else {
      og.positions = o.mesh.positions.data();
      og.normals = o.mesh.has_normals() ? o.mesh.normals.data() : nullptr;
      if (o.mesh.tangents.size() == o.mesh.positions.size() && og.uvs)
        og.tangents = o.mesh.tangents.data();
      og.child = rtcNewScene(device);
      RTCGeometry g = make_triangle_geometry(device, o.mesh.positions, o.mesh.triangles, masked);
      rtcAttachGeometry(og.child, g);
      rtcReleaseGeometry(g);
      rtcCommitScene(og.child);
      check_embree("building an animated object's BVH");
      og.instance = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_INSTANCE);
      rtcSetGeometryInstancedScene(og.instance, og.child);
      og.instance_id = rtcAttachGeometry(im.top, og.instance);
      im.coherent_camera_packets = false;
      if (im.geom_object.size() <= og.instance_id) im.geom_object.resize(og.instance_id + 1, -1);
      im.geom_object[og.instance_id] = int32_t(i);
    }
  }
  im.lights.build_object_maps(scene);
  set_frame(scene.frame_view(0));
  im.build_s = seconds_since(t0);
}

Tracer::~Tracer() {
  if (!impl_) return;
  for (ObjectGeometry& og : impl_->objects) {
    if (og.instance) rtcReleaseGeometry(og.instance);
    if (og.child) rtcReleaseScene(og.child);
  }
  if (impl_->top) rtcReleaseScene(impl_->top);
}

double Tracer::build_s() const { return impl_->build_s; }

void Tracer::set_frame(const FrameView& view) {
  Impl& im = *impl_;
  const Scene& scene = *im.scene;
  if (view.object_to_world.size() != scene.objects.size())
    throw std::invalid_argument("FrameView does not match the scene's objects");
  if (view.lights.size() != scene.lights.size())
    throw std::invalid_argument("FrameView does not match the scene's punctual lights");
  im.camera = view.camera;
  im.frame = uint32_t(view.frame);
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    ObjectGeometry& og = im.objects[i];
    if (!og.instanced) continue;
    og.to_world = view.object_to_world[i];
    // Embree moves rays into an instance's space with the inverse transform: a scale that
    // passes through 0 (a flip, or an animation that hides the object) has none, and Embree
    // stops on the invalid rays it would make. Such a frame leaves the object out; it has no
    // volume to show anyway. Denormal determinants count as none too.
    const float det = glm::determinant(mat3(og.to_world));
    const bool invertible = std::isfinite(det) && std::abs(det) >= FLT_MIN;
    og.mirrored = det < 0.f;
    if (og.instance && invertible != og.enabled) {
      if (invertible)
        rtcEnableGeometry(og.instance);
      else
        rtcDisableGeometry(og.instance);
      og.enabled = invertible;
    }
    og.normal_to_world =
        invertible ? glm::transpose(glm::inverse(mat3(og.to_world))) : mat3(1.f);
    const mat3 m(og.to_world);
    og.abs_linear = mat3(glm::abs(m[0]), glm::abs(m[1]), glm::abs(m[2]));
    og.abs_translate = glm::abs(vec3(og.to_world[3]));
    if (og.instance) {
      rtcSetGeometryTransform(og.instance, 0, RTC_FORMAT_FLOAT4X4_COLUMN_MAJOR, &og.to_world[0][0]);
      rtcCommitGeometry(og.instance);
    }
  }
  rtcCommitScene(im.top);
  check_embree("building the scene's BVH");
  im.lights.update(scene, im.materials, im.objects, view.lights);
}

namespace {

// Pixel i of `into` becomes (1 - wb) of itself and wb of `add`'s: a running mean's update.
void mix_features_at(PixelFeatures* into, const PixelFeatures& add, size_t i, float wb) {
  const float wa = 1.f - wb;
  into->albedo.pixels[i] = wa * into->albedo.pixels[i] + wb * add.albedo.pixels[i];
  into->normal.pixels[i] = wa * into->normal.pixels[i] + wb * add.normal.pixels[i];
  into->depth.pixels[i] = wa * into->depth.pixels[i] + wb * add.depth.pixels[i];
  into->emitted.pixels[i] = wa * into->emitted.pixels[i] + wb * add.emitted.pixels[i];
  into->luma_m2.pixels[i] = wa * into->luma_m2.pixels[i] + wb * add.luma_m2.pixels[i];
}

}  // namespace

void merge_features(PixelFeatures* into, const ImageU8& into_counts, const PixelFeatures& add,
                    const ImageU8& add_counts) {
  const size_t n = add_counts.size();
  const auto sized = [n](const PixelFeatures& f) {
    return f.albedo.size() == n && f.normal.size() == n && f.depth.size() == n &&
           f.emitted.size() == n && f.luma_m2.size() == n;
  };
  if (!sized(add) || (into->albedo.size() == n && (!sized(*into) || into_counts.size() != n)))
    throw std::invalid_argument("merge_features: the buffers and counts differ in size");
  if (into->albedo.size() != n) {
    *into = add;
    return;
  }
  for (size_t i = 0; i < n; ++i) {
    const float a = into_counts.pixels[i], b = add_counts.pixels[i];
    if (b > 0.f) mix_features_at(into, add, i, b / (a + b));
  }
}

ImageRGB Tracer::render_uniform(int width, int height, int spp, const TraceOptions& options,
                                TraceStats* stats, const ProgressFn& progress,
                                PixelFeatures* features) {
  constexpr int kMaxPassSpp = 255;  // the per-pixel counts are 8 bits
  spp = std::clamp(spp, 0, kMaxUniformSpp);
  if (spp <= kMaxPassSpp) {
    const ImageU8 counts(width, height, uint8_t(spp));
    return render(counts, options, stats, progress, features);
  }
  if (features) *features = PixelFeatures{};
  int traced = 0;  // samples per pixel in the features so far
  const int passes = (spp + kMaxPassSpp - 1) / kMaxPassSpp;
  const uint64_t pixels = uint64_t(std::max(width, 0)) * uint64_t(std::max(height, 0));
  const uint64_t total_samples = pixels * uint64_t(spp);
  std::vector<glm::dvec3> sum(pixels, glm::dvec3(0.0));
  ImageU8 counts(width, height, 0);
  TraceStats all;
  uint64_t done_before = 0;
  for (int p = 0; p < passes; ++p) {
    const int n = spp / passes + (p < spp % passes ? 1 : 0);
    std::fill(counts.pixels.begin(), counts.pixels.end(), uint8_t(n));
    TraceOptions o = options;
    o.pass = uint32_t(p);
    ProgressFn pass_progress;
    if (progress)
      pass_progress = [&](uint64_t done, uint64_t) { progress(done_before + done, total_samples); };
    TraceStats s;
    PixelFeatures pass_features;
    const ImageRGB pass = render(counts, o, &s, pass_progress, features ? &pass_features : nullptr);
    if (features && p == 0) {
      *features = std::move(pass_features);
    } else if (features) {
      // Every pixel has the same counts, so the running means blend by pass size (the 8-bit
      // counts merge_features takes would overflow above 255).
      const float wb = float(n) / float(traced + n);
      for (size_t i = 0; i < pixels; ++i) mix_features_at(features, pass_features, i, wb);
    }
    traced += n;
    for (size_t i = 0; i < pixels; ++i) sum[i] += double(n) * glm::dvec3(pass.pixels[i]);
    done_before += pixels * uint64_t(n);
    all += s;  // a pixel may count once per pass in nonfinite_pixels
  }
  ImageRGB image(width, height);
  for (size_t i = 0; i < pixels; ++i) image.pixels[i] = vec3(sum[i] / double(spp));
  if (stats) *stats = all;
  return image;
}

ImageRGB Tracer::render(const ImageU8& spp, const TraceOptions& options, TraceStats* stats,
                        const ProgressFn& progress, PixelFeatures* features) {
  Impl& im = *impl_;
  const int width = spp.width, height = spp.height;
  if (const ImageU8* first = options.first_sample) {
    if (first->width != width || first->height != height)
      throw std::invalid_argument("render: the first-sample image does not match the counts");
    for (size_t i = 0; i < spp.pixels.size(); ++i)
      if (int(first->pixels[i]) + int(spp.pixels[i]) > 256)
        throw std::invalid_argument("render: a pixel's samples would pass index 255");
  }
  ImageRGB image(width, height);
  if (features) {
    features->albedo.resize(width, height);
    features->normal.resize(width, height);
    features->depth.resize(width, height);
    features->emitted.resize(width, height);
    features->luma_m2.resize(width, height);
  }
  if (width <= 0 || height <= 0) return image;

  const CameraBasis camera(im.camera, width, height);
  constexpr int kTile = 16;
  static_assert(kTile * kTile <= kTileArea, "trace_tile sums a tile's pixels on the stack");
  const int tiles_x = (width + kTile - 1) / kTile;
  const int tiles_y = (height + kTile - 1) / kTile;
  uint64_t total_samples = 0;
  for (uint8_t n : spp.pixels) total_samples += n;

  std::atomic<uint64_t> samples_done{0}, camera_rays{0}, extension_rays{0}, shadow_rays{0},
      nonfinite{0}, nonfinite_pixels{0}, first_nonfinite{UINT64_MAX};
  std::mutex progress_mutex;
  const auto t0 = std::chrono::steady_clock::now();

  auto render_tiles = [&](const tbb::blocked_range<int>& range) {
    // Denormals in long paths cost more than they contribute.
    _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
    _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
    PathCounters counters;
    uint64_t tile_samples = 0;
    for (int tile = range.begin(); tile != range.end(); ++tile) {
      const int x0 = (tile % tiles_x) * kTile, y0 = (tile / tiles_x) * kTile;
      const int x1 = std::min(x0 + kTile, width), y1 = std::min(y0 + kTile, height);
      trace_tile(im, camera, options, spp, x0, y0, x1, y1, &image, &counters, features);
      for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) tile_samples += uint64_t(spp.at(x, y));
    }
    samples_done += tile_samples;
    camera_rays += counters.camera_rays;
    extension_rays += counters.extension_rays;
    shadow_rays += counters.shadow_rays;
    nonfinite += counters.nonfinite_samples;
    nonfinite_pixels += counters.nonfinite_pixels;
    for (uint64_t seen = first_nonfinite.load();
         counters.first_nonfinite < seen &&
         !first_nonfinite.compare_exchange_weak(seen, counters.first_nonfinite);) {
    }
    if (progress && progress_mutex.try_lock()) {
      progress(samples_done.load(), total_samples);
      progress_mutex.unlock();
    }
  };

  const int tiles = tiles_x * tiles_y;
  tbb::task_arena arena(options.threads > 0 ? options.threads : tbb::task_arena::automatic);
  arena.execute([&] { tbb::parallel_for(tbb::blocked_range<int>(0, tiles, 1), render_tiles); });
  if (progress) progress(samples_done.load(), total_samples);

  if (stats) {
    stats->trace_s = seconds_since(t0);
    stats->samples = samples_done.load();
    stats->camera_rays = camera_rays.load();
    stats->extension_rays = extension_rays.load();
    stats->shadow_rays = shadow_rays.load();
    stats->nonfinite_samples = nonfinite.load();
    stats->nonfinite_pixels = nonfinite_pixels.load();
    const uint64_t first = first_nonfinite.load();
    stats->first_nonfinite_x = first == UINT64_MAX ? -1 : int(first % uint64_t(width));
    stats->first_nonfinite_y = first == UINT64_MAX ? -1 : int(first / uint64_t(width));
  }
  return image;
}

std::vector<Tracer::PrimaryHit> Tracer::primary_hits(int width, int height) const {
  const Impl& im = *impl_;
  const CameraBasis camera(im.camera, width, height);
  std::vector<PrimaryHit> hits(size_t(width) * size_t(height));
  tbb::parallel_for(0, height, [&](int y) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    for (int x = 0; x < width; ++x) {
      PrimaryHit& h = hits[size_t(y) * size_t(width) + size_t(x)];
      h.dir = glm::normalize(camera.direction(float(x) + 0.5f, float(y) + 0.5f));
      RTCRayHit rh;
      init_ray(rh.ray, camera.eye, h.dir, INFINITY);
      rh.ray.tnear = camera.znear / glm::dot(h.dir, camera.forward);
      rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
      rtcIntersect1(im.top, &ctx, &rh);
      if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
      const SurfaceHit s = surface_hit(
          im, {rh.hit.geomID, rh.hit.instID[0], rh.hit.primID, rh.hit.u, rh.hit.v, rh.ray.tfar});
      h.object = int32_t(s.object);
      h.t = rh.ray.tfar;
      h.p = s.p;
    }
  });
  return hits;
}

}  // namespace sel
