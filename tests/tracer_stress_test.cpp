// Numerical stress for the tracer (issue 8): the same room at scales 1e-3 to 1e5 and far from
// the origin gives the same image up to noise (means and a per-pixel test on independent seeds);
// grazing light on a large plane matches the closed form (self-intersection would darken it);
// degenerate geometry, cameras and lights inside objects, and emitters from 1e-6 to 1e6 in size
// and radiance give finite, non-negative images; a sample that is not finite is dropped, counted
// and located.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "tracer/tracer.h"
#include "tracer_test_scenes.h"

namespace sel {
namespace {

using test::add_material;
using test::add_quad;
using test::light;
using test::make_object;
using test::plastic;
using test::stress_room;
using test::transformed;

struct PixelStats {
  std::vector<double> mean;  // per pixel and channel (luminance-free: red, green, blue)
  std::vector<double> var_of_mean;
  double image_mean = 0;
  double image_se = 0;  // standard error of image_mean, from the spread across seeds
  uint64_t nonfinite = 0;
};

// `runs` renders with independent seeds; per pixel their mean and the variance of that mean.
PixelStats render_runs(const Scene& scene, int w, int h, int spp, int runs) {
  Tracer tracer(scene);
  std::vector<ImageRGB> images;
  PixelStats st;
  for (int r = 0; r < runs; ++r) {
    TraceOptions opt;
    opt.seed = 100 + uint32_t(r);
    TraceStats ts;
    images.push_back(tracer.render_uniform(w, h, spp, opt, &ts));
    st.nonfinite += ts.nonfinite_samples;
  }
  const size_t n = size_t(w) * size_t(h) * 3;
  st.mean.assign(n, 0.0);
  st.var_of_mean.assign(n, 0.0);
  std::vector<double> run_means(size_t(runs), 0.0);
  for (int r = 0; r < runs; ++r)
    for (size_t i = 0; i < n; ++i) {
      const double v = images[size_t(r)].pixels[i / 3][int(i % 3)];
      st.mean[i] += v / runs;
      run_means[size_t(r)] += v / double(n);
    }
  for (int r = 0; r < runs; ++r)
    for (size_t i = 0; i < n; ++i) {
      const double d = images[size_t(r)].pixels[i / 3][int(i % 3)] - st.mean[i];
      st.var_of_mean[i] += d * d / (runs - 1) / runs;
    }
  for (double m : run_means) st.image_mean += m / runs;
  double v = 0;
  for (double m : run_means) v += (m - st.image_mean) * (m - st.image_mean) / (runs - 1);
  st.image_se = std::sqrt(v / runs);
  return st;
}

// The same room at other scales and far from the origin: the per-pixel means agree with scale
// 1's within their noise (|z| > 4 on at most 0.5 % of the values: Student's t with 14 degrees
// of freedom exceeds 4 with probability 0.0013), and so do the image means.
void expect_same_image(float scale, vec3 offset) {
  constexpr int kW = 40, kH = 30, kSpp = 8, kRuns = 8;
  static const PixelStats base = render_runs(stress_room(1.f, vec3(0.f)), kW, kH, kSpp, kRuns);
  const PixelStats other = render_runs(stress_room(scale, offset), kW, kH, kSpp, kRuns);
  EXPECT_EQ(base.nonfinite, 0u);
  EXPECT_EQ(other.nonfinite, 0u);
  size_t outliers = 0;
  for (size_t i = 0; i < base.mean.size(); ++i) {
    ASSERT_TRUE(std::isfinite(other.mean[i])) << i;
    const double var = base.var_of_mean[i] + other.var_of_mean[i];
    const double diff = std::abs(other.mean[i] - base.mean[i]);
    // Pixels without noise (background, the lamp seen directly) must agree to float rounding.
    if (var < 1e-12 ? diff > 1e-4 * std::max(1.0, base.mean[i]) : diff > 4 * std::sqrt(var))
      ++outliers;
  }
  EXPECT_LE(double(outliers), 0.005 * double(base.mean.size()))
      << outliers << " of " << base.mean.size() << " values differ beyond their noise";
  const double se = std::hypot(base.image_se, other.image_se);
  EXPECT_NEAR(other.image_mean, base.image_mean, 4 * se + 1e-3 * base.image_mean);
}

TEST(ScaleInvariance, Millimetres) { expect_same_image(1e-3f, vec3(0.f)); }
TEST(ScaleInvariance, Kilometres) { expect_same_image(1e3f, vec3(0.f)); }
TEST(ScaleInvariance, HundredKilometres) { expect_same_image(1e5f, vec3(0.f)); }
TEST(ScaleInvariance, FarFromTheOrigin) { expect_same_image(1.f, vec3(1e5f, 1e5f, -1e5f)); }

// A square light 0.1 above a plane 2e4 wide, seen where its light arrives at grazing angles
// (cosines 0.03 to 0.2): the mean radiance matches the closed form within 2 %. Offsets scaled
// to the plane's extent and not to the hit point would leak light or shadow it away here.
TEST(GrazingLight, LargePlaneMatchesTheClosedForm) {
  test::PlaneUnderLight p = test::plane_under_light(1.f);
  p.light_half = 0.05f;
  p.light_height = 0.1f;
  Scene& s = p.scene;
  s.objects.clear();
  const uint32_t fm = 0, lm = 1;  // plane_under_light's floor and lamp materials
  const float f = 1e4f, a = p.light_half, h = p.light_height;
  Mesh plane, lamp;
  add_quad(plane, {-f, 0, -f}, {-f, 0, f}, {f, 0, f}, {f, 0, -f}, fm);
  add_quad(lamp, {-a, h, -a}, {a, h, -a}, {a, h, a}, {-a, h, a}, lm);
  s.objects.push_back(make_object("floor", std::move(plane)));
  s.objects.push_back(make_object("light", std::move(lamp)));
  s.camera.keys = {{0.f, Camera{vec3(0.f, 0.8f, -0.3f), vec3(0.f, 0.f, 1.6f),
                                vec3(0.f, 1.f, 0.f), 40.f}}};
  const int w = 48, hgt = 36;
  Tracer tracer(s);
  TraceOptions opt;
  opt.max_depth = 1;  // direct light only: the closed form has no interreflection
  std::vector<ImageRGB> img;
  for (uint32_t seed : {5u, 6u}) {
    opt.seed = seed;
    img.push_back(tracer.render_uniform(w, hgt, 64, opt));
  }
  const CameraBasis cam(s.camera.at(0), w, hgt);
  double expected = 0;
  for (int y = 0; y < hgt; ++y)
    for (int x = 0; x < w; ++x)
      for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 4; ++i) {
          const vec3 d = cam.direction(x + (i + 0.5f) / 4, y + (j + 0.5f) / 4);
          if (d.y >= 0) continue;  // above the horizon: background, 0
          const double t = -double(cam.eye.y) / d.y;
          expected += test::floor_radiance(p, cam.eye.x + t * d.x, cam.eye.z + t * d.z) / 16;
        }
  const double n = double(w) * hgt;
  expected /= n;
  double sum = 0, d2 = 0;
  for (size_t i = 0; i < img[0].size(); ++i) {
    sum += 0.5 * (img[0].pixels[i].x + img[1].pixels[i].x);
    const double d = img[0].pixels[i].x - img[1].pixels[i].x;
    d2 += d * d;
  }
  const double mean = sum / n, se = std::sqrt(d2 / n) / (2 * std::sqrt(n));
  ASSERT_LT(4 * se, 0.02 * expected) << "too few samples for a 2 % test";
  EXPECT_NEAR(mean, expected, 0.02 * expected);
}

struct ImageCheck {
  uint64_t nonfinite_samples = 0;
  double mean = 0;
};

// Renders and requires every pixel finite and non-negative.
ImageCheck expect_finite(const Scene& s, int spp = 4) {
  Tracer tracer(s);
  TraceOptions opt;
  TraceStats st;
  const ImageRGB img = tracer.render_uniform(32, 24, spp, opt, &st);
  ImageCheck c;
  c.nonfinite_samples = st.nonfinite_samples;
  for (const vec3& p : img.pixels) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_TRUE(std::isfinite(p[k])) << p[k];
      EXPECT_GE(p[k], 0.f);
    }
    c.mean += (double(p.x) + p.y + p.z) / (3.0 * double(img.size()));
  }
  return c;
}

TEST(DegenerateGeometry, CoplanarAndCoincidentSurfaces) {
  Scene s = stress_room(1.f, vec3(0.f));
  const uint32_t other = add_material(s, plastic(vec3(0.1f, 0.6f, 0.1f)));
  Mesh coplanar;  // a second floor in the same plane, and a copy of the box on the box
  add_quad(coplanar, {-1, 0, -1}, {-1, 0, 1}, {1, 0, 1}, {1, 0, -1}, other);
  s.objects.push_back(make_object("coplanar floor", std::move(coplanar)));
  s.objects.push_back(make_object("same box", make_box(vec3(0.6f), vec3(-0.5f, 0.3f, 0.5f), other)));
  const ImageCheck c = expect_finite(s);
  EXPECT_EQ(c.nonfinite_samples, 0u);
  EXPECT_GT(c.mean, 0.0);
}

TEST(DegenerateGeometry, NeedleAndZeroAreaTrianglesGivenToTheTracer) {
  // The loader drops zero-area triangles (tested there); the tracer must survive them anyway.
  Scene s = stress_room(1.f, vec3(0.f));
  Mesh bad;
  bad.positions = {{-1, 0.5f, 0}, {1, 0.5f, 0}, {0, 0.5f + 1e-7f, 0},   // needle, 2 x 1e-7
                   {0, 1, 0},     {0, 1, 0},    {0, 1, 0},              // one point
                   {-1, 1, 1},    {0, 1, 1},    {1, 1, 1}};             // collinear
  bad.triangles = {{0, 1, 2}, {3, 4, 5}, {6, 7, 8}, {0, 0, 1}};
  bad.material.assign(bad.triangles.size(), 0);
  s.objects.push_back(make_object("bad", std::move(bad)));
  EXPECT_EQ(expect_finite(s).nonfinite_samples, 0u);
}

TEST(DegenerateGeometry, CameraInsideAnObject) {
  Scene s = stress_room(1.f, vec3(0.f));
  s.camera.keys[0].camera.eye = vec3(-0.5f, 0.3f, 0.5f);  // the box's centre
  s.camera.keys[0].camera.look_at = vec3(0.f, 0.3f, 2.f);
  EXPECT_EQ(expect_finite(s).nonfinite_samples, 0u);
}

TEST(DegenerateGeometry, LightInsideAClosedObject) {
  Scene s = stress_room(1.f, vec3(0.f));
  const uint32_t lamp = add_material(s, light(vec3(50.f)));
  Mesh inner;
  add_quad(inner, {-0.6f, 0.2f, 0.4f}, {-0.4f, 0.2f, 0.4f}, {-0.4f, 0.2f, 0.6f},
           {-0.6f, 0.2f, 0.6f}, lamp);  // inside the box, facing up at its lid
  s.objects.push_back(make_object("trapped light", std::move(inner)));
  EXPECT_EQ(expect_finite(s).nonfinite_samples, 0u);
}

// An animated object whose scale passes through 0 (keys at 1 and -1: a mirror flip, or an
// animation that hides it) has no inverse at that frame, which Embree's instancing needs: the
// tracer leaves it out of that frame instead of stopping, and has it back at the next.
TEST(DegenerateGeometry, InstanceScaledToZeroIsLeftOutOfThatFrame) {
  Scene s = stress_room(1.f, vec3(0.f));
  const uint32_t grey = add_material(s, plastic(vec3(0.5f)));
  Mesh card;
  add_quad(card, {-0.3f, 0.5f, 1.f}, {0.3f, 0.5f, 1.f}, {0.3f, 1.1f, 1.f}, {-0.3f, 1.1f, 1.f},
           grey);
  Object o = make_object("flipping card", std::move(card));
  Transform a, b;
  b.scale = vec3(-1.f, 1.f, 1.f);
  o.track.keys = {{0.f, a}, {2.f, b}};  // frame 1: x scale 0
  s.objects.push_back(std::move(o));
  s.frame_count = 3;
  Tracer tracer(s);
  const ImageU8 spp(16, 16, 4);
  std::vector<double> means;
  for (int f = 0; f < 3; ++f) {
    tracer.set_frame(s.frame_view(f));
    TraceStats st;
    const ImageRGB img = tracer.render(spp, TraceOptions{}, &st);
    EXPECT_EQ(st.nonfinite_samples, 0u) << "frame " << f;
    double sum = 0;
    for (const vec3& c : img.pixels) sum += double(luminance(c));
    means.push_back(sum);
    const std::vector<Tracer::PrimaryHit> hits = tracer.primary_hits(16, 16);
    int card = 0;
    for (const Tracer::PrimaryHit& h : hits) card += h.object == int(s.objects.size()) - 1;
    if (f == 1)
      EXPECT_EQ(card, 0) << "no card at the frame of zero scale";
    else
      EXPECT_GT(card, 0) << "the card is seen at frame " << f;
  }
  EXPECT_GT(means[1], 0.0);
}

// Emitters 1e-6 and 1e6 across and of radiance 1e-6, 1e6 and 1e38 (the loader takes any
// finite float), beside the room's lamp (light selection by power then spans 1e36 and more).
// Up to 1e6 no sample overflows; at 1e38 some do, and are dropped and counted, but 255 finite
// ones near FLT_MAX must not add up to infinity in a pixel (the sum is in double).
TEST(ExtremeEmitters, TinyAndHugeInSizeAndRadiance) {
  for (float size : {1e-6f, 1.f, 1e6f})
    for (float radiance : {1e-6f, 1e6f, 1e38f}) {
      SCOPED_TRACE("size " + std::to_string(size) + ", radiance " + std::to_string(radiance));
      Scene s = stress_room(1.f, vec3(0.f));
      const uint32_t lamp = add_material(s, light(vec3(radiance)));
      const float a = 0.5f * size;
      Mesh m;
      add_quad(m, {-a, 1.5f, -a}, {a, 1.5f, -a}, {a, 1.5f, a}, {-a, 1.5f, a}, lamp);
      // A huge emitter above everything, facing down.
      if (size > 1.f) m = transformed(m, 1.f, vec3(0.f, 1e3f, 0.f));
      s.objects.push_back(make_object("extreme light", std::move(m)));
      const ImageCheck c = expect_finite(s, radiance > 1e30f ? 64 : 4);
      if (radiance <= 1e6f) {
        EXPECT_EQ(c.nonfinite_samples, 0u);
      }
      EXPECT_GT(c.mean, 0.0);
    }
}

// A material that turns every path that touches it into NaN: those samples are dropped,
// counted and located (the first pixel in scanline order), and nothing non-finite is written.
TEST(NonFiniteGuard, DroppedCountedAndLocated) {
  Scene s = stress_room(1.f, vec3(0.f));
  // Infinite emission (the loader refuses it; built here to reach the guard), found by BSDF
  // sampling only so that the light table's sums stay out of it: every path that reaches the
  // box carries infinity.
  Material poison = light(vec3(INFINITY));
  const uint32_t pm = add_material(s, poison);
  s.objects.push_back(make_object("poison", make_box(vec3(0.8f), vec3(0.f, 1.1f, 0.8f), pm)));
  Tracer tracer(s);
  TraceOptions opt;
  opt.light_sampling = LightSampling::kBsdfOnly;
  TraceStats st;
  const int w = 32, h = 24;
  const ImageRGB img = tracer.render_uniform(w, h, 4, opt, &st);
  for (const vec3& p : img.pixels)
    for (int k = 0; k < 3; ++k) ASSERT_TRUE(std::isfinite(p[k]));
  EXPECT_GT(st.nonfinite_samples, 0u);
  EXPECT_GT(st.nonfinite_pixels, 0u);
  EXPECT_LE(st.nonfinite_pixels, st.nonfinite_samples);
  ASSERT_GE(st.first_nonfinite_x, 0);
  ASSERT_GE(st.first_nonfinite_y, 0);
  // The first reported pixel sees the poisoned box, and no pixel above it in scanline order
  // sees it through its centre.
  // The first pixel whose 3x3 neighbourhood all sees the box loses every sample, so the
  // first reported pixel is at or before it; and the box is in the image at all.
  const std::vector<Tracer::PrimaryHit> hits = tracer.primary_hits(w, h);
  const int32_t poison_object = int32_t(s.objects.size() - 1);
  const auto sees = [&](int x, int y) { return hits[size_t(y) * w + size_t(x)].object == poison_object; };
  size_t interior = SIZE_MAX;
  for (int y = 1; y + 1 < h && interior == SIZE_MAX; ++y)
    for (int x = 1; x + 1 < w && interior == SIZE_MAX; ++x) {
      bool all = true;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) all = all && sees(x + dx, y + dy);
      if (all) interior = size_t(y) * w + size_t(x);
    }
  ASSERT_NE(interior, SIZE_MAX) << "the box must cover a 3x3 block";
  EXPECT_LE(size_t(st.first_nonfinite_y) * w + size_t(st.first_nonfinite_x), interior);
  // Without the poison, nothing is dropped.
  s.objects.pop_back();
  Tracer clean(s);
  TraceStats cs;
  clean.render_uniform(w, h, 4, opt, &cs);
  EXPECT_EQ(cs.nonfinite_samples, 0u);
  EXPECT_EQ(cs.first_nonfinite_x, -1);
}

}  // namespace
}  // namespace sel
