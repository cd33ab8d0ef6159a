// The memory estimate's arithmetic (selective/memory_estimate.h): per-pixel bytes that scale with
// the frame, the phases that overlap counted once, the scene's share from its contents, and the
// message's parts.
#include <gtest/gtest.h>

#include "core/shapes.h"
#include "selective/memory_estimate.h"

namespace sel::selective {
namespace {

MemoryRequest request(int w, int h, bool selective) {
  MemoryRequest r;
  r.width = w;
  r.height = h;
  r.selective = selective;
  return r;
}

TEST(MemoryEstimate, ScalesWithThePixels) {
  const MemoryEstimate small = estimate_memory(request(1024, 1024, true));
  const MemoryEstimate big = estimate_memory(request(2048, 2048, true));
  // Everything but the program's fixed part and the fixed-size maps grows four times.
  const uint64_t fixed = small.base + (small.snapshot - small.snapshot / 4 * 4);
  EXPECT_EQ(big.trace, 4 * small.trace);
  EXPECT_EQ(big.saliency, 4 * small.saliency);
  EXPECT_EQ(big.denoise, 4 * small.denoise);
  EXPECT_NEAR(double(big.total() - big.base), 4.0 * double(small.total() - small.base),
              4.0 * double(fixed));
}

TEST(MemoryEstimate, SelectiveNeedsTheSnapshotAndSaliency) {
  const MemoryEstimate u = estimate_memory(request(512, 512, false));
  const MemoryEstimate s = estimate_memory(request(512, 512, true));
  EXPECT_EQ(u.snapshot, 0u);
  EXPECT_EQ(u.saliency, 0u);
  EXPECT_GT(s.snapshot, 512u * 512u * 100u);  // the G-buffer targets alone are 60 B a pixel
  EXPECT_GT(s.saliency, 0u);
  EXPECT_GT(s.total(), u.total());
  // The adaptive allocation's halves cost more than one pass of the paper's mapping.
  MemoryRequest paper = request(512, 512, true);
  paper.adaptive = false;
  EXPECT_LT(estimate_memory(paper).trace, s.trace);
}

TEST(MemoryEstimate, OnlyTheLargestPhaseCounts) {
  MemoryRequest r = request(1000, 1000, false);
  const MemoryEstimate e = estimate_memory(r);
  EXPECT_EQ(e.total(), e.base + e.scene + e.snapshot + e.saliency +
                           std::max({e.trace, e.denoise, e.write}));
  EXPECT_LT(e.total(), e.base + e.scene + e.trace + e.denoise + e.write);
  r.denoise = false;
  EXPECT_LT(estimate_memory(r).total(), e.total());
  r.uniform_passes = true;  // above 255 spp: the double sums and the pass's buffers
  EXPECT_GT(estimate_memory(r).trace, e.trace);
}

TEST(MemoryEstimate, ASelective8192FrameIsTensOfGigabytes) {
  // The case: well over the 4 GiB of a small machine, far under what 16384x16384 needs.
  const uint64_t n = 8192ull * 8192ull;
  const MemoryEstimate e = estimate_memory(request(8192, 8192, true));
  EXPECT_GT(e.total(), 4ull << 30);
  EXPECT_GT(e.total(), n * 300);
  EXPECT_LT(e.total(), n * 600);
}

TEST(MemoryEstimate, CountsTheScene) {
  Scene scene;
  Object o;
  o.mesh = make_sphere(1.f, vec3(0.f), 64, 32);
  scene.objects.push_back(o);
  Texture t;
  t.width = 1024;
  t.height = 512;
  t.rgba.assign(size_t(1024) * 512 * 4, 255);
  scene.textures.push_back(t);
  PunctualLight sun;
  sun.type = PunctualType::kDirectional;
  scene.lights = {PunctualLight{}, sun};
  const SceneSize s = scene_size(scene);
  EXPECT_EQ(s.vertices, o.mesh.positions.size());
  EXPECT_EQ(s.triangles, o.mesh.triangles.size());
  EXPECT_EQ(s.texels, 1024u * 512u);
  EXPECT_EQ(s.point_lights, 1u);
  EXPECT_EQ(s.directional_lights, 1u);
  MemoryRequest r = request(64, 64, true);
  const MemoryEstimate bare = estimate_memory(r);
  r.scene = s;
  const MemoryEstimate with = estimate_memory(r);
  EXPECT_GT(with.scene, bare.scene + 1024u * 512u * 4u);  // at least the decoded texels
  EXPECT_GT(with.snapshot, bare.snapshot);                // a shadow cube and a sun map more
}

TEST(MemoryEstimate, DescribesThePartsLargestFirst) {
  const MemoryEstimate e = estimate_memory(request(8192, 8192, true));
  const std::string d = e.describe();
  EXPECT_NE(d.find("image and features "), std::string::npos) << d;
  EXPECT_NE(d.find("snapshot "), std::string::npos) << d;
  EXPECT_NE(d.find("saliency "), std::string::npos) << d;
  EXPECT_LT(d.find("image and features"), d.find("saliency")) << d;
  EXPECT_EQ(format_bytes(uint64_t(4) << 30), "4.0 GiB");
  EXPECT_EQ(format_bytes(uint64_t(512) << 20), "512 MiB");
  EXPECT_EQ(format_bytes(uint64_t(10) << 30) , "10.0 GiB");
}

}  // namespace
}  // namespace sel::selective
