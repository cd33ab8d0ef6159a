// The snapshot's model-space buffers against the tracer's primary rays through the same pixel
// centres, on every bundled scene (the glTF one too): object ids, depth and motion must line up
// pixel for pixel. And on the glTF scene, the preview's textured colour against the tracer's.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/image_io.h"
#include "core/scene_load.h"
#include "snapshot/snapshot.h"
#include "tracer/tracer.h"
#include "tracer_test_scenes.h"

namespace sel {
namespace {

// scenes/NAME.json, or NAME.glb for the glTF scene, with its textures decoded.
Scene load_bundled(const std::string& name) {
  SceneLoadOptions o;
  o.decode_image = decode_image;
  const std::string base = std::string(SELECTIVE_SOURCE_DIR) + "/scenes/" + name;
  return load_scene(name == "courtyard" ? base + ".glb" : base + ".json", o);
}

// The tracer's camera-ray hits of one view.
std::vector<Tracer::PrimaryHit> traced_hits(const Scene& scene, const FrameView& view, int w,
                                            int h) {
  Tracer tracer(scene);
  tracer.set_frame(view);
  return tracer.primary_hits(w, h);
}

// Snapshot options for ids, depth and visibility alone.
SnapshotOptions unshaded() {
  SnapshotOptions so;
  so.shade = false;
  return so;
}

struct Case {
  const char* scene;
  int frame;  // -1: the middle of the animation
};

class SnapshotAgainstTracer : public ::testing::TestWithParam<Case> {};

TEST_P(SnapshotAgainstTracer, IdsDepthAndMotionLineUp) {
  const Case c = GetParam();
  const Scene scene = load_bundled(c.scene);
  const int frame = c.frame >= 0 ? c.frame : scene.frame_count / 2;
  const FrameView view = scene.frame_view(frame);
  constexpr int kW = 160, kH = 120;
  const std::vector<Tracer::PrimaryHit> hits = traced_hits(scene, view, kW, kH);
  Snapshot snap(scene);
  const SnapshotBuffers b = snap.render(view, kW, kH);

  const CameraBasis now(view.camera, kW, kH), prev(view.prev_camera, kW, kH);
  // Both sample the exact pixel centre, so they can differ only where an edge passes within
  // rounding error of a centre, or two surfaces tie. Ids: every pixel counts, edge pixels
  // included. Depth: on the pixels whose ids agree; those off by more than 1e-3 relative are
  // edges between two faces of one object and may be at most 0.1 % of them. Motion: on the
  // pixels whose depth agrees.
  int agree = 0, depth_bad = 0, motion_bad = 0, compared = 0;
  double worst_motion = 0;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const size_t i = size_t(y) * kW + size_t(x);
      const Tracer::PrimaryHit& h = hits[i];
      const uint32_t expected = h.object < 0 ? 0u : uint32_t(h.object) + 1;
      if (b.object_id[i] != expected) continue;
      ++agree;
      if (h.object < 0) continue;
      ++compared;
      const float depth = h.t * glm::dot(h.dir, now.forward);  // linear view depth
      // Same object but another of its faces: an edge inside the object (a table's rim against
      // its top, seen at a pixel centre within rounding of the edge). Counted, then skipped.
      if (!(std::abs(b.depth[i] - depth) <= 1e-3f * depth)) {
        ++depth_bad;
        continue;
      }
      // Analytic reprojection: the hit point in object space, placed by the previous frame's
      // transform and seen by the previous frame's camera.
      const vec3 q = vec3(glm::inverse(view.object_to_world[size_t(h.object)]) * vec4(h.p, 1.f));
      const vec3 p_prev = vec3(view.prev_object_to_world[size_t(h.object)] * vec4(q, 1.f));
      const vec2 ref = vec2(float(x) + 0.5f, float(y) + 0.5f) - prev.project(p_prev);
      const double err = glm::length(b.motion[i] - ref);
      worst_motion = std::max(worst_motion, err);
      if (!(err <= 0.05)) ++motion_bad;
    }
  const double agreement = double(agree) / double(kW * kH);
  EXPECT_GE(agreement, 0.995) << c.scene << " frame " << frame;
  EXPECT_LE(depth_bad, compared / 1000) << "of " << compared << " pixels";
  EXPECT_EQ(motion_bad, 0) << "of " << compared << " pixels; worst " << worst_motion << " px";
  std::printf(
      "%s frame %d: ids agree on %.3f %% of pixels, %d face-edge pixels, worst motion "
      "error %.2e px\n",
      c.scene, frame, 100.0 * agreement, depth_bad, worst_motion);
}

INSTANTIATE_TEST_SUITE_P(Scenes, SnapshotAgainstTracer,
                         ::testing::Values(Case{"cornell", 0}, Case{"test_room", -1},
                                           Case{"corridor", -1}, Case{"tables", -1},
                                           Case{"kitchen", 0}, Case{"courtyard", -1}),
                         [](const ::testing::TestParamInfo<Case>& i) {
                           return std::string(i.param.scene);
                         });

// A camera's near plane (glTF's znear) hides what is nearer, in both modules alike: a small
// quad at view depth 0.5 in front of a wall at 2 covers the middle of the image, until znear 1.
TEST(SnapshotAgainstTracerNearPlane, ZnearHidesWhatIsNearer) {
  Scene scene;
  const uint32_t grey = test::add_material(scene, test::plastic(vec3(0.5f)));
  Mesh wall, blocker;
  test::add_quad(wall, {-4, -4, 2}, {4, -4, 2}, {4, 4, 2}, {-4, 4, 2}, grey);
  test::add_quad(blocker, {-0.1f, -0.1f, 0.5f}, {0.1f, -0.1f, 0.5f}, {0.1f, 0.1f, 0.5f},
                 {-0.1f, 0.1f, 0.5f}, grey);
  scene.objects.push_back(test::make_object("wall", std::move(wall)));
  scene.objects.push_back(test::make_object("blocker", std::move(blocker)));
  for (const float znear : {0.f, 1.f}) {
    scene.camera.keys = {{0.f, Camera{vec3(0.f), vec3(0.f, 0.f, 1.f), vec3(0.f, 1.f, 0.f), 60.f,
                                      znear}}};
    const FrameView view = scene.frame_view(0);
    constexpr int kW = 32, kH = 32;
    const std::vector<Tracer::PrimaryHit> hits = traced_hits(scene, view, kW, kH);
    Snapshot snap(scene, unshaded());
    const SnapshotBuffers b = snap.render(view, kW, kH);
    const size_t centre = size_t(kH / 2) * kW + kW / 2;
    const int expected = znear > 0.f ? 0 : 1;  // the wall, or the blocker in front of it
    EXPECT_EQ(hits[centre].object, expected) << "tracer, znear " << znear;
    EXPECT_EQ(b.object_id[centre], uint32_t(expected + 1)) << "snapshot, znear " << znear;
    int agree = 0;
    for (size_t i = 0; i < hits.size(); ++i)
      agree += b.object_id[i] == uint32_t(hits[i].object + 1);
    EXPECT_GE(agree, kW * kH - 4) << "znear " << znear;
  }
}

// The courtyard lit by its sun alone, direct light only (the tracer's paths end after one
// scattering event; the preview's ambient term is off): both then draw the same closed form,
// textured albedo x E cos / pi plus the glossy lobe, and differ only in shadow edges (the
// preview's shadow map) and texture filtering (GL's mip-maps against the tracer's samples over
// each pixel: 8x8 blocks of the minified brick wall still differ by up to 14 %). Compared as
// means over 16x16 blocks, which both filterings agree on: measured 87 of 90 within 5 %, the
// worst 6.9 %.
TEST(SnapshotAgainstTracerColour, TexturedGltfSceneUnderTheSun) {
  Scene scene = load_bundled("courtyard");
  ASSERT_FALSE(scene.textures.empty());
  std::vector<PunctualLight> sun;
  for (const PunctualLight& l : scene.lights)
    if (l.type == PunctualType::kDirectional) sun.push_back(l);
  ASSERT_EQ(sun.size(), 1u);
  scene.lights = sun;
  for (Material& m : scene.materials) m.emission = vec3(0.f);
  const FrameView view = scene.frame_view(scene.frame_count / 2);
  constexpr int kW = 160, kH = 160, kBlock = 16;
  SnapshotOptions so;
  so.ambient_scale = 0.f;
  so.shading_step = 1;
  Snapshot snap(scene, so);
  const SnapshotBuffers b = snap.render(view, kW, kH);
  Tracer tracer(scene);
  tracer.set_frame(view);
  TraceOptions to;
  to.max_depth = 1;
  const ImageRGB t = tracer.render_uniform(kW, kH, 64, to);

  int blocks = 0, close = 0;
  double worst = 0;
  for (int by = 0; by < kH; by += kBlock)
    for (int bx = 0; bx < kW; bx += kBlock) {
      glm::dvec3 mp(0.0), mt(0.0);
      for (int y = by; y < by + kBlock; ++y)
        for (int x = bx; x < bx + kBlock; ++x) {
          mp += glm::dvec3(b.colour[size_t(y) * kW + size_t(x)]);
          mt += glm::dvec3(t.at(x, y));
        }
      const double lp = double(luminance(vec3(mp))), lt = double(luminance(vec3(mt)));
      if (lt < 1e-3 * kBlock * kBlock) continue;  // sky or shadow: nothing to compare
      ++blocks;
      const double rel = std::abs(lp - lt) / lt;
      worst = std::max(worst, rel);
      close += rel <= 0.05;
    }
  ASSERT_GT(blocks, 60);
  // Blocks across a shadow edge may differ more: 90 % within 5 %, none beyond 15 %.
  EXPECT_GE(close, blocks * 9 / 10) << close << " of " << blocks << " blocks within 5 %";
  EXPECT_LT(worst, 0.15);
  std::printf("courtyard under the sun: %d of %d lit blocks within 5 %%, worst %.3f\n", close,
              blocks, worst);
}

// The glTF blend's maps in the preview against the tracer's direct light: a floor seen from
// above under a sun 30 degrees off the vertical, with a metallic-roughness map in thirds (metal,
// half metal, dielectric; blue 255, 128, 0, green 0.3) and a normal map of bumps along x
// (slope up to 0.19). Per column band the two must agree within 8 %, and the diffuse bands
// within 4 %: the preview reads the normal map through its mip-maps (the average of the
// normals, where the tracer averages the shading of each), which moves a sharp metal glint
// (alpha 0.09) by a few per cent. Without the normal map in the preview they would not agree:
// the bumps change the bands by 10 % (diffuse) to a factor of 5 (where they catch the glint).
TEST(SnapshotAgainstTracerColour, MetallicRoughnessAndNormalMapsShadeAsInTheTracer) {
  Scene s;
  s.name = "maps";
  Material m;
  m.name = "pbr";
  m.type = MaterialType::Plastic;
  m.colour = vec3(0.8f, 0.6f, 0.4f);
  m.specularity = 0.04f;
  m.metallic = 1.f;
  m.roughness = 1.f;
  m.metal_rough_texture = 0;
  m.normal_texture = 1;
  s.materials.push_back(m);
  Texture mr;
  mr.name = "mr";
  mr.width = 3;
  mr.height = 1;
  mr.linear = mr.nearest = true;
  mr.rgba = {0, 77, 255, 255, 0, 77, 128, 255, 0, 77, 0, 255};
  s.textures.push_back(mr);
  const float A = 0.03f, k = 2.f * kPi;
  const auto slope = [&](float x) { return A * k * std::cos(k * (x + 1.f)); };
  Texture nm;
  nm.name = "bumps";
  nm.width = 256;
  nm.height = 1;
  nm.linear = true;
  for (int i = 0; i < nm.width; ++i) {
    const float x = -1.f + 2.f * (float(i) + 0.5f) / float(nm.width);
    const vec3 n = glm::normalize(vec3(-slope(x), 0.f, 1.f));  // tangent space: +x, bitangent, up
    for (float c : {n.x, n.y, n.z}) nm.rgba.push_back(uint8_t(std::lround((c * 0.5f + 0.5f) * 255)));
    nm.rgba.push_back(255);
  }
  s.textures.push_back(nm);
  Mesh floor;
  test::add_quad(floor, {-1, 0, -1}, {-1, 0, 1}, {1, 0, 1}, {1, 0, -1}, 0);
  floor.uvs = {{0, 0}, {0, 1}, {1, 1}, {1, 0}};
  floor.normals.assign(4, vec3(0.f, 1.f, 0.f));
  compute_tangents(&floor);
  s.objects.push_back(test::make_object("floor", floor));
  PunctualLight sun;
  sun.name = "sun";
  sun.type = PunctualType::kDirectional;
  sun.intensity = vec3(2.f);
  Transform t;
  const vec3 travel = glm::normalize(vec3(0.5f, -0.866f, 0.f)), a(0.f, 0.f, -1.f);
  const vec3 axis = glm::cross(a, travel);
  t.rotate = glm::angleAxis(std::atan2(glm::length(axis), glm::dot(a, travel)), glm::normalize(axis));
  sun.track.keys.push_back({0.f, t});
  s.lights.push_back(sun);
  const float fov = 2.f * std::atan(1.f / 10.f) * 180.f / kPi;
  s.camera.keys.push_back({0.f, Camera{vec3(0, 10, 0), vec3(0.f), vec3(0, 0, 1), fov}});
  constexpr int kW = 120, kH = 120;
  const FrameView view = s.frame_view(0);
  SnapshotOptions so;
  so.ambient_scale = 0.f;
  so.shading_step = 1;
  const SnapshotBuffers with = Snapshot(s, so).render(view, kW, kH);
  Tracer tracer(s);
  tracer.set_frame(view);
  TraceOptions to;
  to.max_depth = 1;
  const ImageRGB traced = tracer.render_uniform(kW, kH, 64, to);
  Scene flat = s;
  flat.materials[0].normal_texture = -1;
  const SnapshotBuffers without = Snapshot(flat, so).render(view, kW, kH);
  // Bands of 10 columns (x runs right to left in the image: looking down with +z up), away from
  // the thirds' borders; rows away from the edges.
  int bands = 0, close = 0, flat_close = 0;
  double worst = 0;
  for (int bx = 0; bx + 10 <= kW; bx += 10) {
    if (bx % 40 == 30 || bx % 40 == 0) continue;  // a third's border (every 40 columns)
    double p = 0, q = 0, f = 0;
    for (int y = 10; y < kH - 10; ++y)
      for (int x = bx; x < bx + 10; ++x) {
        const size_t i = size_t(y) * kW + size_t(x);
        p += luminance(with.colour[i]);
        f += luminance(without.colour[i]);
        q += luminance(traced.at(x, y));
      }
    if (q < 1e-3) continue;
    ++bands;
    const double rel = std::abs(p - q) / q;
    worst = std::max(worst, rel);
    close += rel <= 0.04;
    flat_close += std::abs(f - q) / q <= 0.08;
    std::printf("band at column %3d: preview %.4f, tracer %.4f, preview without the map %.4f\n", bx,
                p / 1000, q / 1000, f / 1000);
  }
  ASSERT_GE(bands, 6);
  EXPECT_LT(worst, 0.08);
  EXPECT_GE(close, bands - 2) << "worst " << worst;  // the metal third's two may be over 4 %
  EXPECT_LT(flat_close, bands / 2);
}

// ---- alpha masks
// ---------------------------------------------------------------------------------

// A quad with a 4x4 checkerboard of alpha 0 and 1 in front of a wall: the snapshot's object ids
// (G-buffer), its visibility counts (the id pass, both methods) and the tracer's primary hits
// must all be the geometry's answer, pixel for pixel away from texel edges, for a static and an
// instanced quad; and the ids must agree with the tracer's on all but edge pixels.
TEST(SnapshotAgainstTracerAlpha, MaskedQuadShowsTheWallThroughItsClearTexels) {
  for (const bool animated : {false, true}) {
    const Scene scene =
        test::wall_behind_quad(test::masked_white(0), test::alpha_checker(4), animated);
    const FrameView view = scene.frame_view(0);
    constexpr int kW = 96, kH = 96;
    const std::vector<Tracer::PrimaryHit> hits = traced_hits(scene, view, kW, kH);
    Snapshot snap(scene, unshaded());
    const SnapshotBuffers b = snap.render(view, kW, kH);
    const test::CheckerMask mask{4};
    int agree = 0, compared = 0, wrong = 0;
    std::vector<uint64_t> counted(2, 0);
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) {
        const size_t i = size_t(y) * kW + size_t(x);
        agree += b.object_id[i] == uint32_t(hits[i].object + 1);
        if (b.object_id[i] > 0) ++counted[b.object_id[i] - 1];
        const int expected = test::wall_behind_quad_expected(mask, hits[i].dir, 1e-3);
        if (expected < 0) continue;
        ++compared;
        wrong += b.object_id[i] != uint32_t(expected + 1);
      }
    EXPECT_EQ(wrong, 0) << "of " << compared << (animated ? ", animated" : "");
    EXPECT_GE(agree, kW * kH - 2 * kW) << (animated ? "animated" : "");  // edge pixels only
    EXPECT_EQ(b.visible_pixels, counted);
    std::vector<uint64_t> visible;
    snap.count_visible(view, kW, kH, &visible);
    EXPECT_EQ(visible, b.visible_pixels);
    const SnapshotBuffers q = snap.render(view, kW, kH, VisibilityMethod::kQueries);
    EXPECT_EQ(q.visible_pixels, b.visible_pixels);
  }
}

// BLEND as coverage in both: a quad of alpha 0.3 (no texture) in front of the wall covers 30 %
// of its pixels in the tracer's first hits (a coin per ray) and 5 / 16 in the preview (its 4x4
// ordered dither passes the thresholds (k + 0.5) / 16 below 0.3), and the G-buffer keeps the
// dither's pattern, not a cut at 0.5 (which would hide the quad). Alpha 0.8: 13 / 16.
TEST(SnapshotAgainstTracerAlpha, BlendCoversItsAlphaInBoth) {
  for (const float alpha : {0.3f, 0.8f}) {
    Material m = test::masked_white(-1);
    m.alpha = alpha;
    m.alpha_blend = true;
    const Scene scene = test::wall_behind_quad(m, Texture{});
    const FrameView view = scene.frame_view(0);
    constexpr int kW = 96, kH = 96;
    const std::vector<Tracer::PrimaryHit> hits = traced_hits(scene, view, kW, kH);
    Snapshot snap(scene, unshaded());
    const SnapshotBuffers b = snap.render(view, kW, kH);
    int inside = 0, traced = 0, previewed = 0;
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) {
        const size_t i = size_t(y) * kW + size_t(x);
        // Pixels whose ray meets the quad's square well inside its edges.
        const vec3 d = hits[i].dir;
        if (std::abs(d.x / d.z) > 0.45f || std::abs(d.y / d.z) > 0.45f) continue;
        ++inside;
        traced += hits[i].object == 1;
        previewed += b.object_id[i] == 2u;
      }
    ASSERT_GT(inside, 1000);
    const double t = double(traced) / inside, p = double(previewed) / inside;
    const double dither = alpha < 0.5f ? 5.0 / 16 : 13.0 / 16;
    // The tracer's share: binomial, standard error sqrt(a (1 - a) / n) < 0.015; 4 of them.
    EXPECT_NEAR(t, alpha, 4 * std::sqrt(alpha * (1 - alpha) / inside)) << alpha;
    // The dither's share up to the pixels a 4x4 tile is cut at the square's edges.
    EXPECT_NEAR(p, dither, 0.02) << alpha;
    std::printf("alpha %.1f: tracer covers %.3f, preview %.3f\n", alpha, t, p);
  }
}

// The preview's shadow of a masked square under a point light has the mask's holes: direct light
// only (no ambient), so a floor pixel is dark (< 0.01) in the shadow and lit (about 0.08) under
// a clear texel or beside the square. The margin is wider than the tracer's: the 256^2 cube
// face's texels are 0.03 floor units here, and its bilinear comparison blurs an edge over two.
TEST(SnapshotAgainstTracerAlpha, PreviewShadowHasTheMasksHoles) {
  const Scene scene = test::light_through_mask(test::alpha_checker(4));
  const FrameView view = scene.frame_view(0);
  constexpr int kSize = 48;
  SnapshotOptions so;
  so.ambient_scale = 0.f;
  so.shading_step = 1;
  Snapshot snap(scene, so);
  const SnapshotBuffers b = snap.render(view, kSize, kSize);
  const CameraBasis basis(view.camera, kSize, kSize);
  const test::CheckerMask mask{4};
  int lit = 0, dark = 0, wrong = 0;
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      const vec3 d = basis.direction(float(x) + 0.5f, float(y) + 0.5f);
      const double t = 1.5 / -d.y;
      const int expected = test::light_through_mask_lit(mask, t * d.x, t * d.z, 0.08);
      if (expected < 0) continue;
      const float v = b.colour[size_t(y) * kSize + size_t(x)].g;
      (expected ? lit : dark) += 1;
      if ((expected ? v > 0.03f : v < 0.01f)) continue;
      if (++wrong <= 5)
        ADD_FAILURE() << "pixel (" << x << ", " << y << "): " << v << ", expected "
                      << (expected ? "lit" : "dark");
    }
  EXPECT_EQ(wrong, 0);
  EXPECT_GT(lit, 300);
  EXPECT_GT(dark, 100);
}

}  // namespace
}  // namespace sel
