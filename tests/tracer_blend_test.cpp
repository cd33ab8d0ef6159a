// glTF's metallic-roughness blend in the path tracer (Material::blended, bsdf.h's blend_at):
// metallic-roughness and normal maps, the glass share, and rough glass, each against a closed
// form or a second construction that takes another code path:
// - a diffuse texel under a sun reflects kd E cos / pi (the dielectric's kd = colour (1 - F0)
//   (1 - metallic)), with the metallic read from the map's blue as linear data;
// - a flat quad with a normal map shades as the displaced surface it encodes, and both as
//   kd E (n . l) / pi with the surface's analytic normal;
// - a glass share t shows t of what glass shows, and metallic 1 leaves no glass;
// - rough glass loses little in a white furnace and its light sampling agrees with BSDF
//   sampling alone.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>

#include "tracer/bsdf.h"
#include "tracer/tracer.h"
#include "tracer_test_scenes.h"

namespace sel {
namespace {

constexpr float kHalf = 1.f;  // the floor is |x|, |z| <= 1 at y = 0

// The floor facing up, uv = ((x + 1) / 2, (z + 1) / 2): u along +x, v along +z, so the
// tangent is +x and the bitangent (towards decreasing v) -z. With normals (+y) and tangents.
Mesh uv_floor(uint32_t material, int cells = 1,
              const std::function<float(float, float)>& height = nullptr,
              const std::function<vec3(float, float)>& normal = nullptr) {
  Mesh m;
  const int n = cells;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const float u = float(i) / float(n), v = float(j) / float(n);
      const float x = -kHalf + 2.f * kHalf * u, z = -kHalf + 2.f * kHalf * v;
      m.positions.push_back({x, height ? height(x, z) : 0.f, z});
      m.normals.push_back(normal ? normal(x, z) : vec3(0.f, 1.f, 0.f));
      m.uvs.push_back({u, v});
    }
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const uint32_t a = uint32_t(j * (n + 1) + i), b = a + 1, c = a + uint32_t(n + 1),
                     d = c + 1;
      // Counter-clockwise seen from +y: a (x, z), c (x, z + dz), d, b.
      m.triangles.push_back({a, c, d});
      m.triangles.push_back({a, d, b});
      m.material.insert(m.material.end(), {material, material});
    }
  compute_tangents(&m);
  return m;
}

// A linear (data) texture from one RGB triple per texel, rows top to bottom.
Texture data_texture(int w, int h, const std::function<glm::u8vec3(int, int)>& texel) {
  Texture t;
  t.name = "data";
  t.width = w;
  t.height = h;
  t.linear = true;
  t.rgba.resize(size_t(w * h * 4));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const glm::u8vec3 c = texel(x, y);
      uint8_t* p = &t.rgba[size_t((y * w + x) * 4)];
      p[0] = c.x, p[1] = c.y, p[2] = c.z, p[3] = 255;
    }
  return t;
}

PunctualLight sun(vec3 irradiance, vec3 travel) {
  PunctualLight l;
  l.name = "sun";
  l.type = PunctualType::kDirectional;
  l.intensity = irradiance;
  Transform t;
  const vec3 a(0.f, 0.f, -1.f), d = glm::normalize(travel);
  const vec3 axis = glm::cross(a, d);
  t.rotate = glm::angleAxis(std::atan2(glm::length(axis), glm::dot(a, d)), glm::normalize(axis));
  l.track.keys.push_back({0.f, t});
  return l;
}

// Looking straight down at the floor from height 10, seeing |x|, |z| <= 1.
Scene floor_scene(const Material& m) {
  Scene s;
  s.name = "blend";
  s.materials.push_back(m);
  const float fov = 2.f * std::atan(kHalf / 10.f) * 180.f / kPi;
  s.camera.keys.push_back({0.f, Camera{vec3(0.f, 10.f, 0.f), vec3(0.f), vec3(0.f, 0.f, 1.f), fov}});
  return s;
}

// The floor point (x, z) at the centre of pixel (px, py).
vec2 floor_at(const Scene& s, int w, int h, int px, int py) {
  const CameraBasis cam(s.camera.at(0), w, h);
  const vec3 d = cam.direction(float(px) + 0.5f, float(py) + 0.5f);
  const float t = -cam.eye.y / d.y;
  const vec3 p = cam.eye + t * d;
  return {p.x, p.z};
}

// Mean of channel c over the pixels whose floor point passes `where`.
double region_mean(const ImageRGB& img, const Scene& s, int c,
                   const std::function<bool(vec2)>& where) {
  double sum = 0;
  int n = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      if (where(floor_at(s, img.width, img.height, x, y))) sum += img.at(x, y)[c], ++n;
  EXPECT_GT(n, 50);
  return n ? sum / n : 0.0;
}

constexpr int kSize = 96;

Material blended_plastic(vec3 colour) {
  Material m;
  m.name = "pbr";
  m.type = MaterialType::Plastic;
  m.colour = colour;
  m.specularity = 0.04f;
  return m;
}

// A map whose thirds are metal (blue 255), half metal (blue 128, linear 0.502; as sRGB it
// would be 0.216) and dielectric (blue 0), green the perceptual roughness. Under a sun 45
// degrees off the view, the dielectric third reflects kd E cos / pi with kd = colour 0.96; the
// half-metal third kd (1 - 128/255); the smooth metal third almost nothing (its lobe points
// away), a rough one plenty: the map's green is its roughness.
TEST(MetallicRoughnessMap, ThirdsOfMetalHalfMetalAndDielectricShadeAsTheirShares) {
  const vec3 colour(0.8f, 0.5f, 0.2f);
  const vec3 E(2.f);
  const vec3 travel = glm::normalize(vec3(1.f, -1.f, 0.f));
  const double cos_i = -double(travel.y);
  const auto render = [&](uint8_t green) {
    Material m = blended_plastic(colour);
    m.metallic = 1.f;   // the factors multiply the map
    m.roughness = 1.f;  // perceptual 1
    m.metal_rough_texture = 0;
    Scene s = floor_scene(m);
    Texture t = data_texture(3, 1, [&](int x, int) {
      return glm::u8vec3(0, green, x == 0 ? 255 : x == 1 ? 128 : 0);
    });
    t.nearest = true;
    s.textures.push_back(t);
    s.objects.push_back(test::make_object("floor", uv_floor(0)));
    s.lights.push_back(sun(E, travel));
    Tracer tracer(s);
    TraceOptions opt;
    opt.seed = 3;
    return std::make_pair(tracer.render_uniform(kSize, kSize, 16, opt), s);
  };
  const auto [smooth, s] = render(51);  // perceptual 0.2: alpha 0.04
  const auto third = [](int k) {
    return [k](vec2 p) {
      const float u = (p.x + kHalf) / (2 * kHalf) * 3.f;  // the texel under the point
      return u > float(k) + 0.05f && u < float(k) + 0.95f && std::abs(p.y) < 0.9f;
    };
  };
  for (int c = 0; c < 3; ++c) {
    const double diffuse = colour[c] * 0.96 / M_PI * E[c] * cos_i;
    const double dielectric = region_mean(smooth, s, c, third(2));
    const double half = region_mean(smooth, s, c, third(1));
    const double metal = region_mean(smooth, s, c, third(0));
    EXPECT_NEAR(dielectric, diffuse, 0.01 * diffuse) << c;
    // The blend is linear in its metallic share m: (1 - m) of the dielectric's diffuse, plus m
    // of the metal's glossy reflection (measured on the metal third).
    const double m = 128.0 / 255.0;
    EXPECT_NEAR(half, diffuse * (1.0 - m) + m * metal, 0.015 * diffuse) << c;
    EXPECT_LT(metal, 0.05 * diffuse) << c;
    std::printf("channel %d: dielectric %.4f (closed form %.4f), half %.4f, metal %.4f\n", c,
                dielectric, diffuse, half, metal);
  }
  const auto [rough, s2] = render(255);
  const double rough_metal = region_mean(rough, s2, 0, third(0));
  const double smooth_metal = region_mean(smooth, s, 0, third(0));
  EXPECT_GT(rough_metal, 3.0 * smooth_metal);
}

// A height field h(s) = A sin(2 pi s / P) along one floor axis (x, or z for the map's green),
// its slope at most 0.19 (11 degrees), lit by a sun 30 degrees off the vertical, seen from
// above. Three renders: the flat floor with the normal map of h (a 256 x 1 or 1 x 256 data
// texture, bilinear), the floor displaced by h on 512 cells with h's analytic normals, and the
// flat floor without the map. The first two must both follow kd E (n . l) / pi per band of
// the axis, within 2 %: the map's 8 bits give the normal to 0.4 %, the displacement shifts a
// point by at most 0.3 % of the view, and the bands average the pixel jitter. The plain floor
// differs by over 5 %, so the test can tell.
void normal_map_matches_bumps(bool along_x) {
  const float A = 0.03f, P = 1.f;
  const float k = 2.f * kPi / P;
  const auto h = [&](float s) { return A * std::sin(k * (s + kHalf)); };
  const auto dh = [&](float s) { return A * k * std::cos(k * (s + kHalf)); };
  // World normal of the bumped surface at floor point (x, z).
  const auto normal = [&](float x, float z) {
    return along_x ? glm::normalize(vec3(-dh(x), 1.f, 0.f))
                   : glm::normalize(vec3(0.f, 1.f, -dh(z)));
  };
  const vec3 colour(0.7f);
  const vec3 E(1.5f);
  const vec3 travel =
      along_x ? glm::normalize(vec3(0.5f, -0.866f, 0.f)) : glm::normalize(vec3(0.f, -0.866f, 0.5f));
  const int N = 256;
  // Tangent space: x along the tangent (+x), y along the bitangent (-z), z the normal (+y).
  Texture map = data_texture(along_x ? N : 1, along_x ? 1 : N, [&](int i, int j) {
    const float s = -kHalf + 2.f * kHalf * (float(along_x ? i : j) + 0.5f) / float(N);
    const vec3 n = along_x ? normal(s, 0.f) : normal(0.f, s);
    const vec3 t(n.x, -n.z, n.y);
    const vec3 code = glm::round((t * 0.5f + 0.5f) * 255.f);
    return glm::u8vec3(code);
  });
  const auto render = [&](int variant) {  // 0: mapped, 1: displaced, 2: plain
    Material m = blended_plastic(colour);
    m.specularity = 0.f;
    if (variant == 0) m.normal_texture = 0;
    Scene s = floor_scene(m);
    s.textures.push_back(map);
    const auto height = [&](float x, float z) { return h(along_x ? x : z); };
    s.objects.push_back(test::make_object(
        "floor", variant == 1 ? uv_floor(0, 512, height, normal) : uv_floor(0)));
    s.lights.push_back(sun(E, travel));
    Tracer tracer(s);
    TraceOptions opt;
    opt.seed = 5;
    return std::make_pair(tracer.render_uniform(kSize, kSize, 16, opt), s);
  };
  const auto [mapped, s] = render(0);
  const auto [bumped, sb] = render(1);
  const auto [plain, sp] = render(2);
  double plain_error = 0;
  const int bands = 12;
  for (int b = 0; b < bands; ++b) {
    const float lo = -0.9f + 1.8f * float(b) / bands, hi = lo + 1.8f / bands;
    const auto in_band = [&](vec2 p) {
      const float s = along_x ? p.x : p.y, other = along_x ? p.y : p.x;
      return s >= lo && s < hi && std::abs(other) < 0.9f;
    };
    double expected = 0;
    const int steps = 200;
    for (int i = 0; i < steps; ++i) {
      const float s = lo + (hi - lo) * (float(i) + 0.5f) / steps;
      const vec3 n = along_x ? normal(s, 0.f) : normal(0.f, s);
      expected += colour.x / M_PI * E.x * std::max(0.f, glm::dot(n, -travel)) / steps;
    }
    const double got = region_mean(mapped, s, 0, in_band);
    const double geo = region_mean(bumped, sb, 0, in_band);
    const double flat = region_mean(plain, sp, 0, in_band);
    EXPECT_NEAR(got, expected, 0.02 * expected) << "band " << b;
    EXPECT_NEAR(geo, expected, 0.02 * expected) << "band " << b;
    plain_error = std::max(plain_error, std::abs(flat - expected) / expected);
    std::printf("band %2d: normal map %.4f, displaced %.4f, closed form %.4f, plain %.4f\n", b, got,
                geo, expected, flat);
  }
  EXPECT_GT(plain_error, 0.05);
}

TEST(NormalMap, FlatQuadShadesLikeTheBumpedSurfaceAlongTheTangent) { normal_map_matches_bumps(true); }
TEST(NormalMap, FlatQuadShadesLikeTheBumpedSurfaceAlongTheBitangent) {
  normal_map_matches_bumps(false);
}

// Looking down through a floor of glass at a red lamp below: glass shows the lamp, metal (a
// mirror of the black sky) does not. A glass share of t shows t of what all glass shows;
// metallic 1 (the map's blue) with transmission 1 is metal.
TEST(GlassShare, TransmissionMixesGlassAndMetallicOneLeavesNone) {
  const auto render = [&](float transmission, bool metal_third) {
    Material m = blended_plastic(vec3(1.f));
    m.transmission = transmission;
    m.roughness = 0.f;
    if (metal_third) {
      m.metallic = 1.f;
      m.metal_rough_texture = 0;
    }
    Scene s = floor_scene(m);
    s.textures.push_back(data_texture(2, 1, [](int x, int) {
      return glm::u8vec3(0, 0, x == 0 ? 255 : 0);
    }));
    s.textures.back().nearest = true;
    s.objects.push_back(test::make_object("floor", uv_floor(0)));
    const uint32_t li = test::add_material(s, test::light(vec3(1.f, 0.f, 0.f)));
    Mesh below;
    test::add_quad(below, {-5, -1, -5}, {-5, -1, 5}, {5, -1, 5}, {5, -1, -5}, li);
    s.objects.push_back(test::make_object("lamp", below));
    Tracer tracer(s);
    TraceOptions opt;
    opt.seed = 8;
    return std::make_pair(tracer.render_uniform(kSize, kSize, 64, opt), s);
  };
  const auto all = [](vec2 p) { return std::abs(p.x) < 0.9f && std::abs(p.y) < 0.9f; };
  const auto [glass, s] = render(1.f, false);
  const auto [share, s2] = render(0.4f, false);
  const double g = region_mean(glass, s, 0, all), t = region_mean(share, s2, 0, all);
  // Smooth glass at normal incidence passes 0.96 of the lamp, over 1.5^2 inside the medium.
  EXPECT_GT(g, 0.3);
  EXPECT_NEAR(t, 0.4 * g, 0.03 * g);
  const auto [mixed, s3] = render(1.f, true);
  const auto left = [](vec2 p) { return p.x < -0.1f && p.x > -0.9f && std::abs(p.y) < 0.9f; };
  const auto right = [](vec2 p) { return p.x > 0.1f && p.x < 0.9f && std::abs(p.y) < 0.9f; };
  EXPECT_LT(region_mean(mixed, s3, 0, left), 0.01 * g);    // metal: no lamp
  EXPECT_NEAR(region_mean(mixed, s3, 0, right), g, 0.03 * g);  // glass
  std::printf("glass %.4f, share 0.4: %.4f, metal half %.4f\n", g, t,
              region_mean(mixed, s3, 0, left));
}

// A rough glass sphere (alpha 0.25) in a white furnace (background 1, nothing else): energy
// is only lost to the microfacet model's missing multiple scattering, a few per cent at this
// roughness, and never gained. Smooth glass loses nothing.
TEST(RoughGlass, WhiteFurnaceLosesLittleAndGainsNothing) {
  for (float roughness : {0.f, 0.25f}) {
    Scene s;
    s.name = "furnace";
    s.materials.push_back(test::glass(roughness));
    s.objects.push_back(test::make_object("ball", make_sphere(1.f, vec3(0.f), 64, 32, 0)));
    s.background = vec3(1.f);
    s.camera.keys.push_back({0.f, Camera{vec3(0, 0, 5), vec3(0.f), vec3(0, 1, 0), 20.f}});
    Tracer tracer(s);
    TraceOptions opt;
    opt.seed = 4;
    opt.max_depth = 64;
    const ImageRGB img = tracer.render_uniform(48, 48, 64, opt);
    // The pixels well inside the sphere's outline (radius 1 at distance 5: 11.5 degrees of 20).
    double sum = 0, sum2 = 0;
    int n = 0;
    for (int y = 0; y < 48; ++y)
      for (int x = 0; x < 48; ++x) {
        const double r = std::hypot(x + 0.5 - 24, y + 0.5 - 24) / 24.0;
        if (r > 0.45) continue;
        const double v = img.at(x, y).x;
        sum += v, sum2 += v * v, ++n;
      }
    const double mean = sum / n, se = std::sqrt((sum2 / n - mean * mean) / (n - 1));
    std::printf("roughness %.2f: furnace %.4f +- %.4f over %d pixels\n", roughness, mean, se, n);
    EXPECT_LT(mean, 1.0 + 3 * se + 1e-4);
    // The rough sphere's loss is the single-scattering model's (RoughDielectric.SamplingMatches
    // TheBsdfIntegral checks the sampling against its integral): 11 % through two interfaces
    // and the internal bounces at alpha 0.25.
    EXPECT_GT(mean, roughness > 0.f ? 0.85 : 0.995);
    EXPECT_LT(se, 0.01);
  }
}

// Rough glass reflects an area lamp; its reflection is weighed between light sampling and BSDF
// sampling (the density F D G1 / (4 cos_o) in both), so the two estimators must agree. The lamp
// is above and to the side, the camera on the mirror side, the background black.
TEST(RoughGlass, LightSamplingAgreesWithBsdfSamplingOnly) {
  Scene s;
  s.name = "rough glass";
  s.materials.push_back(test::glass(0.2f));
  s.objects.push_back(test::make_object("floor", uv_floor(0)));
  Material lamp = test::light(vec3(20.f));
  lamp.two_sided = true;
  const uint32_t li = test::add_material(s, lamp);
  Mesh panel;
  test::add_quad(panel, {-3.f, 2.f, -1.f}, {-3.f, 2.f, 1.f}, {-1.f, 2.f, 1.f}, {-1.f, 2.f, -1.f},
                 li);
  s.objects.push_back(test::make_object("lamp", panel));
  s.camera.keys.push_back({0.f, Camera{vec3(2.f, 2.f, 0.f), vec3(0.f), vec3(0, 1, 0), 40.f}});
  Tracer tracer(s);
  TraceOptions a;
  a.seed = 1;
  a.max_depth = 6;
  TraceOptions b = a;
  b.seed = 2;
  b.light_sampling = LightSampling::kBsdfOnly;
  const ImageRGB ia = tracer.render_uniform(32, 32, 256, a);
  const ImageRGB ib = tracer.render_uniform(32, 32, 256, b);
  double mean_a = 0;
  for (const vec3& v : ia.pixels) mean_a += v.x / double(ia.size());
  const test::PairedDifference d = test::paired_difference(ia, ib, 0);
  const double mean_d = d.mean, se_d = d.se;
  std::printf("NEE %.4f, difference %.5f +- %.5f\n", mean_a, mean_d, se_d);
  EXPECT_GT(mean_a, 0.05);           // the reflection is there
  EXPECT_LT(se_d, 0.05 * mean_a);    // and measured finely enough to tell a wrong density
  EXPECT_LT(std::abs(mean_d), 3 * se_d);
}

// The rough dielectric's sampling (bsdf_sample: a visible normal, then Fresnel's choice, weight
// G2 / G1) against the integral of Walter et al.'s BRDF and BTDF written out here: for each
// wo, the mean weight of many samples must be the integral of f |cos_i| over the sphere,
//   f_r = F D G2 / (4 |cos_o cos_i|),
//   f_t = |wi.h| |wo.h| / |cos_i cos_o| (1 - F) D G2 / (eta (wi.h) + (wo.h))^2,
// h the half vector of each (for refraction -(wo + eta wi), turned to the normal's side), and
// eta the index wi's side has over wo's (which also carries the radiance compression 1 / eta^2
// the sampling applies). A midpoint rule on 1600 x 400 cells in (theta, phi).
TEST(RoughDielectric, SamplingMatchesTheBsdfIntegral) {
  for (const float alpha : {0.2f, 0.5f})
    for (const bool front : {true, false})
      for (const float theta_o : {0.3f, 1.0f, 1.4f}) {
        const ShadingMaterial m = make_shading_material(test::glass(alpha));
        const double eta = front ? 1.5 : 1.0 / 1.5;
        const vec3 wo(std::sin(theta_o), 0.f, std::cos(theta_o));
        const auto D = [&](const glm::dvec3& h) {
          const double a2 = double(alpha) * alpha, c2 = h.z * h.z;
          const double d = c2 * (a2 - 1.0) + 1.0;
          return a2 / (M_PI * d * d);
        };
        const auto lambda = [&](double c) {
          const double t2 = (1.0 - c * c) / (c * c);
          return 0.5 * (-1.0 + std::sqrt(1.0 + double(alpha) * alpha * t2));
        };
        const auto fresnel = [&](double c) {
          const double s2 = (1.0 - c * c) / (eta * eta);
          if (s2 >= 1.0) return 1.0;
          const double ct = std::sqrt(1.0 - s2);
          const double rp = (eta * c - ct) / (eta * c + ct), rs = (c - eta * ct) / (c + eta * ct);
          return 0.5 * (rp * rp + rs * rs);
        };
        const glm::dvec3 o(wo);
        double integral = 0;
        const int nt = 1600, np = 400;
        for (int i = 0; i < nt; ++i) {
          const double th = M_PI * (i + 0.5) / nt;
          for (int j = 0; j < np; ++j) {
            const double ph = 2 * M_PI * (j + 0.5) / np;
            const glm::dvec3 wi(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph),
                                std::cos(th));
            const double dw = std::sin(th) * (M_PI / nt) * (2 * M_PI / np);
            const double g2 = 1.0 / (1.0 + lambda(o.z) + lambda(std::abs(wi.z)));
            if (wi.z > 0) {
              const glm::dvec3 h = glm::normalize(o + wi);
              integral += fresnel(glm::dot(o, h)) * D(h) * g2 / (4 * o.z) * dw;
            } else {
              glm::dvec3 h = -(o + eta * wi);
              if (glm::length(h) < 1e-9) continue;
              h = glm::normalize(h);
              if (h.z < 0) h = -h;
              const double oh = glm::dot(o, h), ih = glm::dot(wi, h);
              if (oh <= 0 || ih >= 0) continue;  // not a refraction through h
              const double den = eta * ih + oh;
              integral += std::abs(ih) * oh / o.z * (1 - fresnel(oh)) * D(h) * g2 / (den * den) *
                          dw;
            }
          }
        }
        // Its sampling, with numbers from a generator of its own.
        uint32_t state = 12345u + uint32_t(theta_o * 1000);
        const auto next = [&]() {
          state = state * 1664525u + 1013904223u;
          return float(state >> 8) * 0x1p-24f;
        };
        double sum = 0;
        const int n = 400000;
        for (int k = 0; k < n; ++k) {
          BsdfSample bs;
          const float u0 = next(), u1 = next(), ul = next();
          if (bsdf_sample(m, wo, front, {u0, u1}, ul, &bs)) sum += bs.weight.x;
        }
        const double mc = sum / n;
        std::printf("alpha %.1f %s theta %.1f: sampled %.4f, integral %.4f\n", alpha,
                    front ? "outside" : "inside", theta_o, mc, integral);
        EXPECT_NEAR(mc, integral, 0.005 + 0.005 * integral);
      }
}

// compute_tangents: on the floor, +x with handedness +1 (bitangent -z, towards decreasing v);
// mirrored uvs (u along -x) flip the tangent, and the bitangent stays along decreasing v.
TEST(Tangents, FollowIncreasingUAndDecreasingV) {
  Mesh m = uv_floor(0, 2);
  ASSERT_EQ(m.tangents.size(), m.positions.size());
  for (const glm::vec4& t : m.tangents) {
    EXPECT_NEAR(t.x, 1.f, 1e-5f);
    EXPECT_NEAR(t.w, 1.f, 0.f);
  }
  for (vec2& uv : m.uvs) uv.x = 1.f - uv.x;
  compute_tangents(&m);
  for (size_t i = 0; i < m.tangents.size(); ++i) {
    const glm::vec4& t = m.tangents[i];
    EXPECT_NEAR(t.x, -1.f, 1e-5f);
    const vec3 b = t.w * glm::cross(m.normals[i], vec3(t));
    EXPECT_NEAR(b.z, -1.f, 1e-5f);
  }
  m.uvs.clear();
  compute_tangents(&m);
  EXPECT_TRUE(m.tangents.empty());
}

}  // namespace
}  // namespace sel
