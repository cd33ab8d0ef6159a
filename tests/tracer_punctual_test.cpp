// Textures and punctual lights in the path tracer, against closed forms: a diffuse plane seen
// from straight above, lit by a point, directional or spot light, reflects
// kd(uv) I cos / (pi d^2) or kd(uv) E cos / pi. The only other geometry is black or emits, and
// the background is black, so every sample of a pixel is the direct light at a point of its
// footprint: the estimate's only spread is over the footprint, and the expected value is the
// closed form averaged over an 8x8 grid of points in the pixel. The 1 % tolerances are then far
// above the noise (the measured errors are a few 1e-4) and far below what a wrong cosine,
// distance or texel (tens of per cent) would give.
//
// The reference colours come from the sRGB transfer function written out here, not from
// Texture, whose own tests are in core_texture_test.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

#include "tracer/tracer.h"
#include "tracer_test_scenes.h"

namespace sel {
namespace {

double srgb_to_linear(int code) {
  const double c = code / 255.0;
  return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}

using Rgb8 = std::array<uint8_t, 3>;

// An n x n checker: texel (x, y) is `a` where x + y is even, else `b`. Nearest filtering, so
// the colour is constant over each texel and the closed form needs no filter.
struct Checker {
  int n = 4;
  Rgb8 a{255, 128, 32};
  Rgb8 b{32, 200, 128};

  Texture texture() const {
    Texture t;
    t.name = "checker";
    t.width = t.height = n;
    t.nearest = true;
    t.rgba.resize(size_t(n * n * 4));
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const Rgb8& c = (x + y) % 2 == 0 ? a : b;
        uint8_t* p = &t.rgba[size_t((y * n + x) * 4)];
        p[0] = c[0], p[1] = c[1], p[2] = c[2], p[3] = 255;
      }
    return t;
  }
  glm::dvec3 linear(const Rgb8& c) const {
    return {srgb_to_linear(c[0]), srgb_to_linear(c[1]), srgb_to_linear(c[2])};
  }
  // glTF's convention: u right, v down the rows, uv (0, 0) the top-left corner of texel (0, 0).
  glm::ivec2 texel_at(double u, double v) const {
    return {std::clamp(int(std::floor(u * n)), 0, n - 1),
            std::clamp(int(std::floor(v * n)), 0, n - 1)};
  }
  glm::dvec3 colour(double u, double v) const {
    const glm::ivec2 t = texel_at(u, v);
    return linear((t.x + t.y) % 2 == 0 ? a : b);
  }
  glm::dvec3 mean() const { return 0.5 * (linear(a) + linear(b)); }  // n even
};

// Quad a-b-c-d (counter-clockwise from the front) with uvs.
void add_uv_quad(Mesh& mesh, vec3 a, vec3 b, vec3 c, vec3 d, vec2 ua, vec2 ub, vec2 uc, vec2 ud,
                 uint32_t material) {
  test::add_quad(mesh, a, b, c, d, material);
  mesh.uvs.insert(mesh.uvs.end(), {ua, ub, uc, ud});
}

// The square |x|, |z| <= half at height y, facing +y (up) or -y, with uv = ((x + half) / 2 half,
// (z + half) / 2 half).
Mesh uv_square(float half, float y, bool up, uint32_t material) {
  Mesh m;
  const float h = half;
  if (up)
    add_uv_quad(m, {-h, y, -h}, {-h, y, h}, {h, y, h}, {h, y, -h}, {0, 0}, {0, 1}, {1, 1}, {1, 0},
                material);
  else
    add_uv_quad(m, {-h, y, -h}, {h, y, -h}, {h, y, h}, {-h, y, h}, {0, 0}, {1, 0}, {1, 1}, {0, 1},
                material);
  return m;
}

vec2 square_uv(float half, double x, double z) {
  return vec2(float((x + half) / (2 * half)), float((z + half) / (2 * half)));
}

// Looking straight down at the origin from height `height`, seeing |x|, |z| <= half_view.
Camera camera_down(float height, float half_view) {
  const float fov = 2.f * std::atan(half_view / height) * 180.f / kPi;
  return Camera{vec3(0.f, height, 0.f), vec3(0.f), vec3(0.f, 0.f, 1.f), fov};
}

// The rotation that turns the light's -z axis to `d`.
quat aim(vec3 d) {
  const vec3 a(0.f, 0.f, -1.f);
  d = glm::normalize(d);
  const vec3 axis = glm::cross(a, d);
  const float s = glm::length(axis), c = glm::dot(a, d);
  if (s < 1e-6f) return c > 0.f ? quat(1.f, 0.f, 0.f, 0.f) : quat(0.f, 1.f, 0.f, 0.f);
  return glm::angleAxis(std::atan2(s, c), axis / s);
}

PunctualLight punctual(PunctualType type, vec3 intensity, vec3 position, vec3 direction) {
  PunctualLight l;
  l.name = punctual_type_name(type);
  l.type = type;
  l.intensity = intensity;
  Transform t;
  t.translate = position;
  t.rotate = aim(direction);
  l.track.keys.push_back({0.f, t});
  return l;
}

// A diffuse floor |x|, |z| <= 1.4 at y = 0, colour `colour` times the checker (when textured),
// seen from (0, 2, 0) over |x|, |z| <= 1. Its texels (0.7 wide, 16.8 pixels of 48) do not line
// up with the pixels, so some pixels straddle texel edges and are left out of the comparisons.
struct Floor {
  Scene scene;
  Checker checker;
  float half = 1.4f;
  vec3 colour{0.8f};
  bool textured = true;
  glm::dvec3 kd(double x, double z) const {
    const vec2 uv = square_uv(half, x, z);
    return glm::dvec3(colour) * (textured ? checker.colour(uv.x, uv.y) : glm::dvec3(1.0));
  }
};

Floor make_floor(bool textured) {
  Floor f;
  f.textured = textured;
  Scene& s = f.scene;
  s.name = "floor";
  Material m = test::plastic(f.colour);
  if (textured) {
    s.textures.push_back(f.checker.texture());
    m.colour_texture = 0;
  }
  const uint32_t mat = test::add_material(s, m);
  s.objects.push_back(test::make_object("floor", uv_square(f.half, 0.f, true, mat)));
  s.camera.keys.push_back({0.f, camera_down(2.f, 1.f)});
  return f;
}

// The plane point y = 0 seen through raster position (px, py).
glm::dvec2 floor_point(const CameraBasis& cam, double px, double py) {
  const vec3 d = cam.direction(float(px), float(py));
  const double t = -double(cam.eye.y) / double(d.y);
  return {cam.eye.x + t * d.x, cam.eye.z + t * d.z};
}

// Pixel (x, y)'s expected value: `radiance(x, z)` averaged over an 8x8 grid of its footprint.
template <class F>
glm::dvec3 pixel_expected(const CameraBasis& cam, int x, int y, const F& radiance) {
  glm::dvec3 sum(0.0);
  for (int j = 0; j < 8; ++j)
    for (int i = 0; i < 8; ++i) {
      const glm::dvec2 p = floor_point(cam, x + (i + 0.5) / 8, y + (j + 0.5) / 8);
      sum += radiance(p.x, p.y);
    }
  return sum / 64.0;
}

// Whether pixel (x, y)'s footprint lies within one texel of the floor's checker.
bool inside_one_texel(const Floor& f, const CameraBasis& cam, int x, int y) {
  glm::ivec2 first(-1);
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 2; ++i) {
      // Corners nudged inwards: a corner exactly on a texel edge belongs to both.
      const glm::dvec2 p = floor_point(cam, x + 0.01 + 0.98 * i, y + 0.01 + 0.98 * j);
      const vec2 uv = square_uv(f.half, p.x, p.y);
      const glm::ivec2 t = f.checker.texel_at(uv.x, uv.y);
      if (i == 0 && j == 0) first = t;
      if (t != first) return false;
    }
  return true;
}

struct Comparison {
  int pixels = 0;
  double max_rel_error = 0;
};

// Every pixel for which `use` holds against the closed form, per channel.
template <class F, class U>
Comparison compare(const ImageRGB& img, const CameraBasis& cam, const F& radiance, const U& use) {
  Comparison c;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      if (!use(x, y)) continue;
      const glm::dvec3 e = pixel_expected(cam, x, y, radiance);
      const vec3 v = img.at(x, y);
      for (int ch = 0; ch < 3; ++ch) {
        const double err = std::abs(double(v[ch]) - e[ch]) / e[ch];
        c.max_rel_error = std::max(c.max_rel_error, err);
        EXPECT_LT(err, 0.01) << "pixel " << x << ", " << y << " channel " << ch << ": " << v[ch]
                             << " against " << e[ch];
      }
      ++c.pixels;
    }
  return c;
}

constexpr int kSize = 48;
constexpr int kSpp = 1024;

TEST(PunctualLights, TexturedPlaneUnderAPointLightIsKdICosOverPiD2) {
  Floor f = make_floor(true);
  const vec3 I(2.f, 3.f, 4.f);
  const vec3 lp(0.3f, 1.f, -0.2f);
  f.scene.lights.push_back(punctual(PunctualType::kPoint, I, lp, vec3(0.f, -1.f, 0.f)));
  // Lit by the point light alone: next-event estimation must run without emissive triangles.
  ASSERT_EQ(f.scene.emissive_triangle_count(), 0u);
  Tracer tracer(f.scene);
  TraceOptions opt;
  opt.seed = 5;
  TraceStats stats;
  const ImageRGB img = tracer.render_uniform(kSize, kSize, kSpp, opt, &stats);
  EXPECT_EQ(stats.nonfinite_samples, 0u);
  const CameraBasis cam(f.scene.camera.at(0), kSize, kSize);
  const auto radiance = [&](double x, double z) {
    const glm::dvec3 d = glm::dvec3(lp) - glm::dvec3(x, 0.0, z);
    const double d2 = glm::dot(d, d), cos = d.y / std::sqrt(d2);
    return f.kd(x, z) / M_PI * glm::dvec3(I) * cos / d2;
  };
  const Comparison c =
      compare(img, cam, radiance, [&](int x, int y) { return inside_one_texel(f, cam, x, y); });
  EXPECT_GT(c.pixels, kSize * kSize / 2);
  std::printf("point light: %d pixels, max relative error %.2e\n", c.pixels, c.max_rel_error);
  // What the docs claim (measured 1.2e-4: the texture's 8-bit codes and float sums), with room
  // for another machine's rounding.
  EXPECT_LT(c.max_rel_error, 5e-4);
}

TEST(PunctualLights, TexturedPlaneUnderADirectionalLightIsKdECosOverPi) {
  Floor f = make_floor(true);
  const vec3 E(1.5f, 1.f, 0.5f);
  const vec3 d = glm::normalize(vec3(0.3f, -1.f, 0.2f));
  f.scene.lights.push_back(punctual(PunctualType::kDirectional, E, vec3(0.f, 5.f, 0.f), d));
  ASSERT_LT(glm::length(f.scene.frame_view(0).lights[0].direction - d), 1e-5f);
  Tracer tracer(f.scene);
  TraceOptions opt;
  opt.seed = 6;
  const ImageRGB img = tracer.render_uniform(kSize, kSize, kSpp, opt);
  const CameraBasis cam(f.scene.camera.at(0), kSize, kSize);
  const double cos = -double(d.y);
  const auto radiance = [&](double x, double z) { return f.kd(x, z) / M_PI * glm::dvec3(E) * cos; };
  const Comparison c =
      compare(img, cam, radiance, [&](int x, int y) { return inside_one_texel(f, cam, x, y); });
  EXPECT_GT(c.pixels, kSize * kSize / 2);
  std::printf("directional light: %d pixels, max relative error %.2e\n", c.pixels, c.max_rel_error);
  EXPECT_LT(c.max_rel_error, 1e-6);  // the docs' claim (measured 7e-8)
}

TEST(PunctualLights, MeshWithoutUvsTakesTheTexturesMeanColour) {
  Floor f = make_floor(true);
  f.scene.objects[0].mesh.uvs.clear();
  const vec3 E(1.f);
  const vec3 d(0.f, -1.f, 0.f);
  f.scene.lights.push_back(punctual(PunctualType::kDirectional, E, vec3(0.f), d));
  Tracer tracer(f.scene);
  const ImageRGB img = tracer.render_uniform(16, 16, 4, TraceOptions{});
  const glm::dvec3 expected = glm::dvec3(f.colour) * f.checker.mean() / M_PI;
  for (const vec3& v : img.pixels)
    for (int ch = 0; ch < 3; ++ch) ASSERT_NEAR(v[ch], expected[ch], 1e-4 * expected[ch]) << ch;
}

// cos at which a spot pointing straight down at a plane at distance h gives half its centre
// value: the plane's irradiance is I falloff(cos) cos^3 / h^2, falloff Blender's (measured in
// Cycles 3.4.1): cos smoothstep(t), t = (cos - cos_outer) / ((1 - cos_outer)(1 - inner / outer))
// clamped to [0, 1]. Increasing in cos, so bisection.
double half_value_cos(double inner, double outer) {
  const double cos_outer = std::cos(outer);
  const double smooth = (1.0 - cos_outer) * (1.0 - inner / outer);
  const auto g = [&](double c) {
    const double t = std::clamp((c - cos_outer) / smooth, 0.0, 1.0);
    return t * t * (3.0 - 2.0 * t) * c * c * c * c;
  };
  double lo = cos_outer, hi = 1.0;
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (lo + hi);
    (g(mid) < 0.5 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

TEST(PunctualLights, SpotFallsToHalfWhereTheConePredictsAndIsDarkOutside) {
  Floor f = make_floor(false);
  const float h = 1.f;
  const float inner = 15.f * kPi / 180.f, outer = 40.f * kPi / 180.f;
  PunctualLight spot =
      punctual(PunctualType::kSpot, vec3(3.f), vec3(0.f, h, 0.f), vec3(0.f, -1.f, 0.f));
  spot.inner_cone = inner;
  spot.outer_cone = outer;
  f.scene.lights.push_back(spot);
  ASSERT_LT(glm::length(f.scene.frame_view(0).lights[0].direction - vec3(0.f, -1.f, 0.f)), 1e-5f);
  // An odd size puts pixel 24's centre on the axis; the view is 2 wide, so a pixel is 2/49.
  const int size = 49, c0 = size / 2;
  const double pixel = 2.0 / size;
  Tracer tracer(f.scene);
  TraceOptions opt;
  opt.seed = 7;
  const ImageRGB img = tracer.render_uniform(size, size, 256, opt);
  const double centre = double(f.colour.x) * 3.0 / (M_PI * h * h);
  EXPECT_NEAR(img.at(c0, c0).x, centre, 0.01 * centre);
  const double c_half = half_value_cos(inner, outer);
  const double r_half_px = h * std::tan(std::acos(c_half)) / pixel;
  // Along the four half-axes from the centre: where the profile crosses half the centre value,
  // interpolated between pixel centres.
  const int steps[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
  for (const auto& s : steps) {
    double crossing = -1;
    for (int i = 0; i + 1 <= c0; ++i) {
      const double a = img.at(c0 + s[0] * i, c0 + s[1] * i).x;
      const double b = img.at(c0 + s[0] * (i + 1), c0 + s[1] * (i + 1)).x;
      if (a >= 0.5 * centre && b < 0.5 * centre) {
        crossing = i + (a - 0.5 * centre) / (a - b);
        break;
      }
    }
    EXPECT_NEAR(crossing, r_half_px, 1.0) << "direction " << s[0] << ", " << s[1];
    std::printf("spot: half value at %.2f px, predicted %.2f px\n", crossing, r_half_px);
  }
  // Outside the outer cone nothing: a pixel whose nearest point is beyond the cone is black.
  const double r_outer = h * std::tan(double(outer));
  int outside = 0;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const glm::dvec2 p =
          floor_point(CameraBasis(f.scene.camera.at(0), size, size), x + 0.5, y + 0.5);
      if (glm::length(p) - pixel * M_SQRT1_2 <= r_outer) continue;
      ++outside;
      EXPECT_EQ(img.at(x, y), vec3(0.f)) << x << ", " << y;
    }
  EXPECT_GT(outside, 100);
}

TEST(PunctualLights, OccluderCastsAShadow) {
  Floor f = make_floor(false);
  // A black square (nothing reflects from it) at height 0.5 between the light and the floor;
  // from the light at (0.8, 1, 0) its shadow is the square |x|, |z| <= 0.2 on the floor, and
  // the camera sees the square itself at x in [0.4, 0.67].
  const uint32_t black = test::add_material(f.scene, test::plastic(vec3(0.f)));
  Mesh occluder;
  test::add_quad(occluder, {0.3f, 0.5f, -0.1f}, {0.3f, 0.5f, 0.1f}, {0.5f, 0.5f, 0.1f},
                 {0.5f, 0.5f, -0.1f}, black);
  f.scene.objects.push_back(test::make_object("occluder", std::move(occluder)));
  const vec3 I(2.f);
  const vec3 lp(0.8f, 1.f, 0.f);
  f.scene.lights.push_back(punctual(PunctualType::kPoint, I, lp, vec3(0.f, -1.f, 0.f)));
  Tracer tracer(f.scene);
  TraceOptions opt;
  opt.seed = 8;
  const ImageRGB img = tracer.render_uniform(kSize, kSize, 64, opt);
  const CameraBasis cam(f.scene.camera.at(0), kSize, kSize);
  int umbra = 0;
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      bool inside = true;
      for (int j = 0; j < 2; ++j)
        for (int i = 0; i < 2; ++i) {
          const glm::dvec2 p = floor_point(cam, x + i, y + j);
          inside = inside && std::abs(p.x) < 0.2 && std::abs(p.y) < 0.2;
        }
      if (!inside) continue;
      ++umbra;
      EXPECT_EQ(img.at(x, y), vec3(0.f)) << x << ", " << y;
    }
  EXPECT_GT(umbra, 50);
  // The left half, far from shadow and occluder, is lit as without them.
  const auto radiance = [&](double x, double z) {
    const glm::dvec3 d = glm::dvec3(lp) - glm::dvec3(x, 0.0, z);
    const double d2 = glm::dot(d, d), cos = d.y / std::sqrt(d2);
    return f.kd(x, z) / M_PI * glm::dvec3(I) * cos / d2;
  };
  const Comparison c = compare(img, cam, radiance, [&](int x, int y) {
    return floor_point(cam, x + 1, y + 0.5).x < -0.3 && floor_point(cam, x, y + 0.5).x < -0.3;
  });
  EXPECT_GT(c.pixels, 100);
}

TEST(PunctualLights, AnimatedPointLightMovesItsHighlight) {
  Floor f = make_floor(false);
  PunctualLight l =
      punctual(PunctualType::kPoint, vec3(1.f), vec3(-0.5f, 0.5f, 0.f), vec3(0.f, -1.f, 0.f));
  Transform end = l.track.keys[0].transform;
  end.translate = vec3(0.5f, 0.5f, 0.f);
  l.track.keys.push_back({10.f, end});
  f.scene.lights.push_back(l);
  f.scene.frame_count = 11;
  Tracer tracer(f.scene);
  const int size = 49;
  const CameraBasis cam(f.scene.camera.at(0), size, size);
  for (int frame : {0, 5, 10, 0}) {
    tracer.set_frame(f.scene.frame_view(frame));
    const ImageRGB img = tracer.render_uniform(size, size, 4, TraceOptions{});
    // The brightest pixel is under the light, where cos^3 / h^2 peaks.
    int best = 0;
    for (int i = 1; i < int(img.size()); ++i)
      if (img.pixels[size_t(i)].x > img.pixels[size_t(best)].x) best = i;
    const glm::dvec2 p = floor_point(cam, best % size + 0.5, best / size + 0.5);
    const double light_x = -0.5 + frame / 10.0;
    EXPECT_NEAR(p.x, light_x, 2 * 2.0 / size) << "frame " << frame;
    EXPECT_NEAR(p.y, 0.0, 2 * 2.0 / size) << "frame " << frame;
  }
}

// A point light beside an emissive square: the light table now holds both, and the square's
// MIS weights (which use its selection probability) must still add up to its own closed form.
// The floor's radiance is the square's (point-to-rectangle form factor) plus the point light's
// kd I cos / (pi d^2), checked as an image mean from two renders against the mean of the closed
// form over every pixel's footprint, at 4 standard errors under 1 %.
TEST(PunctualLights, PointLightBesideAnAreaLightAddsItsClosedForm) {
  test::PlaneUnderLight p = test::plane_under_light(1.f);
  const vec3 I(0.3f);
  const vec3 lp(0.4f, 0.7f, 0.3f);
  p.scene.lights.push_back(punctual(PunctualType::kPoint, I, lp, vec3(0.f, -1.f, 0.f)));
  Tracer tracer(p.scene);
  const int w = 48, h = 48;
  TraceOptions opt;
  opt.seed = 11;
  const ImageRGB a = tracer.render_uniform(w, h, 64, opt);
  opt.seed = 12;
  const ImageRGB b = tracer.render_uniform(w, h, 64, opt);
  const CameraBasis cam(p.scene.camera.at(0), w, h);
  double expected = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      expected += pixel_expected(cam, x, y, [&](double px, double pz) {
                    const glm::dvec3 d = glm::dvec3(lp) - glm::dvec3(px, 0.0, pz);
                    const double d2 = glm::dot(d, d), cos = d.y / std::sqrt(d2);
                    const double point = p.albedo / M_PI * I.x * cos / d2;
                    return glm::dvec3(test::floor_radiance(p, px, pz) + point);
                  }).x;
  expected /= w * h;
  double sum = 0, d2 = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    sum += 0.5 * (a.pixels[i].x + b.pixels[i].x);
    const double d = a.pixels[i].x - b.pixels[i].x;
    d2 += d * d;
  }
  const double n = double(a.size());
  const double mean = sum / n, se = std::sqrt(d2 / n) / (2 * std::sqrt(n));
  ASSERT_LT(4 * se, 0.01 * expected) << "too few samples for a 1 % test";
  EXPECT_NEAR(mean, expected, 0.01 * expected);
  std::printf("area + point light: mean %.5f, closed form %.5f (%.2f se)\n", mean, expected,
              (mean - expected) / se);
}

// The camera looks down at a square of emission `le` times a 4x4 checker (nearest).
Floor emissive_floor(vec3 le) {
  Floor f;
  Scene& s = f.scene;
  s.name = "emitter";
  s.textures.push_back(f.checker.texture());
  Material m = test::light(le);
  m.emission_texture = 0;
  f.colour = le;
  const uint32_t mat = test::add_material(s, m);
  s.objects.push_back(test::make_object("emitter", uv_square(f.half, 0.f, true, mat)));
  s.camera.keys.push_back({0.f, camera_down(2.f, 1.f)});
  return f;
}

TEST(TexturedEmission, SeenDirectlyShowsTheTexture) {
  const Floor f = emissive_floor(vec3(3.f, 2.f, 1.f));
  Tracer tracer(f.scene);
  const ImageRGB img = tracer.render_uniform(kSize, kSize, 16, TraceOptions{});
  const CameraBasis cam(f.scene.camera.at(0), kSize, kSize);
  int pixels = 0;
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      if (!inside_one_texel(f, cam, x, y)) continue;
      ++pixels;
      const glm::dvec2 p = floor_point(cam, x + 0.5, y + 0.5);
      const glm::dvec3 e = f.kd(p.x, p.y);  // emission times the checker
      for (int ch = 0; ch < 3; ++ch)
        ASSERT_NEAR(img.at(x, y)[ch], e[ch], 1e-5 * e[ch]) << x << ", " << y << " ch " << ch;
    }
  EXPECT_GT(pixels, kSize * kSize / 2);
}

TEST(TexturedEmission, WithoutUvsShowsTheMean) {
  Floor f = emissive_floor(vec3(3.f, 2.f, 1.f));
  f.scene.objects[0].mesh.uvs.clear();
  Tracer tracer(f.scene);
  const ImageRGB img = tracer.render_uniform(16, 16, 1, TraceOptions{});
  const glm::dvec3 e = glm::dvec3(f.colour) * f.checker.mean();
  for (const vec3& v : img.pixels)
    for (int ch = 0; ch < 3; ++ch) ASSERT_NEAR(v[ch], e[ch], 1e-5 * e[ch]);
}

// A mirror's reflectance is colour times the texture (bsdf_sample of a textured lane): the
// camera sees, in a textured mirror floor, a uniform emitter overhead times the texture.
TEST(TexturedReflectance, MirrorReflectsColourTimesTexture) {
  Floor f;
  Scene& s = f.scene;
  s.textures.push_back(f.checker.texture());
  Material mirror;
  mirror.name = "mirror";
  mirror.type = MaterialType::Mirror;
  mirror.colour = vec3(0.9f, 0.7f, 0.5f);
  mirror.colour_texture = 0;
  f.colour = mirror.colour;
  const vec3 le(2.f);
  const uint32_t mm = test::add_material(s, mirror), lm = test::add_material(s, test::light(le));
  s.objects.push_back(test::make_object("mirror", uv_square(f.half, 0.f, true, mm)));
  s.objects.push_back(test::make_object("sky", uv_square(20.f, 3.f, false, lm)));
  s.camera.keys.push_back({0.f, camera_down(2.f, 1.f)});
  Tracer tracer(s);
  const ImageRGB img = tracer.render_uniform(kSize, kSize, 16, TraceOptions{});
  const CameraBasis cam(s.camera.at(0), kSize, kSize);
  int pixels = 0;
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      if (!inside_one_texel(f, cam, x, y)) continue;
      ++pixels;
      const glm::dvec2 p = floor_point(cam, x + 0.5, y + 0.5);
      const glm::dvec3 e = f.kd(p.x, p.y) * glm::dvec3(le);
      for (int ch = 0; ch < 3; ++ch)
        ASSERT_NEAR(img.at(x, y)[ch], e[ch], 1e-5 * e[ch]) << x << ", " << y << " ch " << ch;
    }
  EXPECT_GT(pixels, kSize * kSize / 2);
}

// A grey floor lit by a square emitter overhead whose emission is a 2x2 texture with one bright
// texel: next-event estimation (which samples the texture at the point it picks on the light)
// and BSDF sampling alone (which sees it where its rays hit) are independent estimators of the
// same image. Compared in 4x4 blocks, each block's standard error from two renders of different
// seeds; the bright texel makes the image lopsided, so sampling the light as its mean colour
// would fail in the blocks under it.
TEST(TexturedEmission, NextEventEstimationAgreesWithBsdfSampling) {
  Scene s;
  s.name = "lopsided";
  Texture t;
  t.width = t.height = 2;
  t.nearest = true;
  t.rgba = {255, 255, 255, 255, 24, 24, 24, 255, 24, 24, 24, 255, 24, 24, 24, 255};
  s.textures.push_back(t);
  Material lamp = test::light(vec3(4.f));
  lamp.emission_texture = 0;
  const uint32_t fm = test::add_material(s, test::plastic(vec3(0.5f)));
  const uint32_t lm = test::add_material(s, lamp);
  s.objects.push_back(test::make_object("floor", uv_square(2.f, 0.f, true, fm)));
  s.objects.push_back(test::make_object("lamp", uv_square(0.4f, 0.5f, false, lm)));
  s.camera.keys.push_back({0.f, camera_down(2.f, 1.2f)});
  Tracer tracer(s);
  const int size = 32, block = 8, blocks = size / block;
  const auto render = [&](LightSampling ls, int spp, uint32_t seed) {
    TraceOptions opt;
    opt.light_sampling = ls;
    opt.seed = seed;
    return tracer.render_uniform(size, size, spp, opt);
  };
  const ImageRGB nee[2] = {render(LightSampling::kNeeMis, 128, 1),
                           render(LightSampling::kNeeMis, 128, 2)};
  const ImageRGB bsdf[2] = {render(LightSampling::kBsdfOnly, 1024, 3),
                            render(LightSampling::kBsdfOnly, 1024, 4)};
  // Block mean of the two renders and its standard error, std(a - b) / (2 sqrt(P)).
  const auto block_mean = [&](const ImageRGB* im, int bx, int by, double* se) {
    double sum = 0, d2 = 0;
    for (int y = by * block; y < (by + 1) * block; ++y)
      for (int x = bx * block; x < (bx + 1) * block; ++x) {
        sum += 0.5 * (im[0].at(x, y).x + im[1].at(x, y).x);
        const double d = im[0].at(x, y).x - im[1].at(x, y).x;
        d2 += d * d;
      }
    const double n = block * block;
    *se = std::sqrt(d2 / n) / (2 * std::sqrt(n));
    return sum / n;
  };
  double lo = INFINITY, hi = 0, worst_se = 0, worst_z = 0;
  for (int by = 0; by < blocks; ++by)
    for (int bx = 0; bx < blocks; ++bx) {
      double se_n, se_b;
      const double mn = block_mean(nee, bx, by, &se_n), mb = block_mean(bsdf, bx, by, &se_b);
      lo = std::min(lo, mn), hi = std::max(hi, mn);
      const double se = std::sqrt(se_n * se_n + se_b * se_b);
      worst_se = std::max(worst_se, se);
      worst_z = std::max(worst_z, std::abs(mn - mb) / se);
      // 4.5 sigma: 16 blocks at a two-sided 7e-6 each.
      EXPECT_LT(std::abs(mn - mb), 4.5 * se)
          << "block " << bx << ", " << by << ": NEE " << mn << ", BSDF " << mb << ", se " << se;
    }
  EXPECT_GT(hi, 3 * lo) << "the bright texel should make the floor lopsided";
  // Sampling the light as its mean colour would move the brightest blocks by tens of per cent.
  EXPECT_LT(4.5 * worst_se, 0.05 * hi) << "too few samples for the comparison to mean much";
  std::printf("NEE against BSDF: worst |z| %.2f, worst se %.2f %% of the brightest block\n",
              worst_z, 100 * worst_se / hi);
}

}  // namespace
}  // namespace sel
