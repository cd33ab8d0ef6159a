// Every material's sampling routine draws from the density it reports (chi-square goodness of
// fit, after pbrt's BSDF tests), conserves energy, and the delta lobes behave as the formulas say.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "tracer/bsdf.h"

namespace sel {
namespace {

// Regularised lower incomplete gamma P(a, x): series below a + 1, continued fraction above.
double gamma_p(double a, double x) {
  if (x <= 0) return 0;
  const double ln_pre = -x + a * std::log(x) - std::lgamma(a);
  if (x < a + 1) {
    double term = 1 / a, sum = term;
    for (int n = 1; n < 10000; ++n) {
      term *= x / (a + n);
      sum += term;
      if (std::abs(term) < std::abs(sum) * 1e-15) break;
    }
    return sum * std::exp(ln_pre);
  }
  // Lentz's method for the continued fraction of Q(a, x).
  double b = x + 1 - a, c = 1e300, d = 1 / b, h = d;
  for (int i = 1; i < 10000; ++i) {
    const double an = -i * (i - a);
    b += 2;
    d = an * d + b;
    if (std::abs(d) < 1e-300) d = 1e-300;
    c = b + an / c;
    if (std::abs(c) < 1e-300) c = 1e-300;
    d = 1 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1) < 1e-15) break;
  }
  return 1 - std::exp(ln_pre) * h;
}

// The polynomial sin and cos of the concentric mapping against libm over their whole range,
// and the mapping against its definition (radius max(|a|, |b|), angle from the ratio).
TEST(ConcentricDisk, PolynomialSinCosMatchLibm) {
  for (int i = 0; i <= 100000; ++i) {
    const float t = (float(i) / 100000.f * 2.f - 1.f) * (kPi / 4.f);
    const vec2 sc = sincos_quarter(t);
    ASSERT_NEAR(sc.x, std::sin(t), 2e-7f) << t;
    ASSERT_NEAR(sc.y, std::cos(t), 2e-7f) << t;
  }
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> uni(0.f, 1.f);
  for (int i = 0; i < 100000; ++i) {
    const vec2 u(uni(rng), uni(rng));
    const float a = 2.f * u.x - 1.f, b = 2.f * u.y - 1.f;
    const float r = std::max(std::abs(a), std::abs(b));
    const double phi = std::abs(a) > std::abs(b) ? kPi / 4.0 * (double(b) / a)
                                                 : kPi / 2.0 - kPi / 4.0 * (double(a) / b);
    const float rs = std::abs(a) > std::abs(b) ? a : b;  // signed radius, as Shirley and Chiu
    const vec2 d = square_to_disk(u);
    ASSERT_NEAR(d.x, rs * std::cos(phi), 3e-7f);
    ASSERT_NEAR(d.y, rs * std::sin(phi), 3e-7f);
    ASSERT_LE(glm::length(d), r * (1.f + 1e-6f) + 1e-7f);
  }
}

TEST(GammaP, MatchesKnownValues) {
  // P(1, x) = 1 - e^-x; chi-square with 2 dof at 5.991 has p = 0.05.
  EXPECT_NEAR(gamma_p(1.0, 2.0), 1 - std::exp(-2.0), 1e-12);
  EXPECT_NEAR(1 - gamma_p(1.0, 5.991 / 2), 0.05, 1e-4);
  EXPECT_NEAR(1 - gamma_p(5.0, 18.307 / 2), 0.05, 1e-4);  // 10 dof
}

constexpr int kThetaRes = 16;
constexpr int kPhiRes = 32;
constexpr int kSamples = 1000000;

vec3 spherical(double theta, double phi) {
  return vec3(float(std::sin(theta) * std::cos(phi)), float(std::sin(theta) * std::sin(phi)),
              float(std::cos(theta)));
}

// p-value of the hypothesis that bsdf_sample draws from bsdf_pdf for this wo.
// `reported` (default: m itself) supplies the density the histogram is compared with.
double chi2_pvalue(const ShadingMaterial& m, const vec3& wo, uint32_t seed,
                   const ShadingMaterial* reported = nullptr) {
  const ShadingMaterial& pdf_m = reported ? *reported : m;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> uni(0.f, 1.f);
  std::vector<double> observed(kThetaRes * kPhiRes, 0.0), expected(kThetaRes * kPhiRes, 0.0);
  for (int i = 0; i < kSamples; ++i) {
    BsdfSample s;
    const vec2 u(uni(rng), uni(rng));
    if (!bsdf_sample(m, wo, true, u, uni(rng), &s)) continue;
    EXPECT_FALSE(s.delta);
    const double theta = std::acos(std::clamp(double(s.wi.z), -1.0, 1.0));
    double phi = std::atan2(double(s.wi.y), double(s.wi.x));
    if (phi < 0) phi += 2 * M_PI;
    const int ti = std::min(kThetaRes - 1, int(theta / M_PI * kThetaRes));
    const int pi = std::min(kPhiRes - 1, int(phi / (2 * M_PI) * kPhiRes));
    observed[ti * kPhiRes + pi] += 1;
  }
  // Expected counts: the reported density integrated over each bin. Midpoint rule, 16x16 per
  // bin: it never evaluates on a bin edge, where the density jumps at the horizon.
  constexpr int kSub = 16;
  for (int ti = 0; ti < kThetaRes; ++ti)
    for (int pi = 0; pi < kPhiRes; ++pi) {
      const double dt = M_PI / kThetaRes / kSub, dp = 2 * M_PI / kPhiRes / kSub;
      double sum = 0;
      for (int a = 0; a < kSub; ++a)
        for (int b = 0; b < kSub; ++b) {
          const double th = (ti * kSub + a + 0.5) * dt, ph = (pi * kSub + b + 0.5) * dp;
          sum += bsdf_pdf(pdf_m, wo, spherical(th, ph)) * std::sin(th);
        }
      expected[ti * kPhiRes + pi] = sum * dt * dp * kSamples;
    }
  // Pool cells with small expected counts so the chi-square approximation holds.
  double chi2 = 0, pooled_obs = 0, pooled_exp = 0;
  int dof = -1;
  for (size_t i = 0; i < observed.size(); ++i) {
    if (expected[i] < 5) {
      pooled_obs += observed[i];
      pooled_exp += expected[i];
      continue;
    }
    chi2 += (observed[i] - expected[i]) * (observed[i] - expected[i]) / expected[i];
    ++dof;
  }
  if (pooled_exp > 5) {
    chi2 += (pooled_obs - pooled_exp) * (pooled_obs - pooled_exp) / pooled_exp;
    ++dof;
  } else if (pooled_obs > 50) {
    return 0;  // many samples where the reported density is ~0
  }
  return 1 - gamma_p(dof / 2.0, chi2 / 2.0);
}

Material make(MaterialType type, vec3 colour, float spec, float rough) {
  Material m;
  m.type = type;
  m.colour = colour;
  m.specularity = spec;
  m.roughness = rough;
  return m;
}

struct LobeCase {
  const char* name;
  Material material;
};

std::vector<LobeCase> smooth_cases() {
  return {
      {"diffuse", make(MaterialType::Plastic, vec3(0.7f), 0.f, 0.f)},
      {"plastic_rough", make(MaterialType::Plastic, vec3(0.6f, 0.3f, 0.2f), 0.3f, 0.5f)},
      {"plastic_glossy", make(MaterialType::Plastic, vec3(0.6f), 0.5f, 0.1f)},
      {"metal_rough", make(MaterialType::Metal, vec3(0.9f, 0.7f, 0.3f), 1.f, 0.4f)},
      {"metal_glossy", make(MaterialType::Metal, vec3(0.95f), 0.9f, 0.05f)},
  };
}

TEST(BsdfSampling, ChiSquareMatchesReportedDensity) {
  const float angles_deg[] = {5.f, 45.f, 80.f};
  const auto cases = smooth_cases();
  const int tests = int(cases.size()) * 3;
  const double significance = 1 - std::pow(1 - 0.01, 1.0 / tests);  // Sidak-corrected 1 %
  uint32_t seed = 1;
  for (const LobeCase& c : cases) {
    const ShadingMaterial m = make_shading_material(c.material);
    for (float a : angles_deg) {
      const float t = glm::radians(a);
      const vec3 wo(std::sin(t) * 0.6f, std::sin(t) * 0.8f, std::cos(t));
      const double p = chi2_pvalue(m, glm::normalize(wo), seed++);
      EXPECT_GT(p, significance) << c.name << " at " << a << " deg";
    }
  }
}

// A deliberately wrong density must be caught: the test can fail for the right reason.
TEST(BsdfSampling, ChiSquareDetectsAWrongDensity) {
  const ShadingMaterial sampled =
      make_shading_material(make(MaterialType::Plastic, vec3(0.6f), 0.5f, 0.3f));
  ShadingMaterial reported = sampled;
  reported.alpha = 0.25f;
  const vec3 wo = glm::normalize(vec3(0.3f, 0.1f, 0.9f));
  EXPECT_LT(chi2_pvalue(sampled, wo, 7, &reported), 1e-6);
}

TEST(BsdfSampling, EnergyIsConserved) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> uni(0.f, 1.f);
  auto cases = smooth_cases();
  cases.push_back({"plastic_ideal", make(MaterialType::Plastic, vec3(0.5f), 0.4f, 0.f)});
  cases.push_back({"white_metal_rough", make(MaterialType::Metal, vec3(1.f), 1.f, 1.f)});
  cases.push_back({"mirror", make(MaterialType::Mirror, vec3(1.f), 0.f, 0.f)});
  constexpr int kN = 200000;
  for (const LobeCase& c : cases) {
    const ShadingMaterial m = make_shading_material(c.material);
    for (float a : {0.f, 30.f, 60.f, 85.f}) {
      const float t = glm::radians(a);
      const vec3 wo(std::sin(t), 0.f, std::cos(t));
      double sum[3] = {0, 0, 0}, sum2[3] = {0, 0, 0};
      for (int i = 0; i < kN; ++i) {
        BsdfSample s;
        if (!bsdf_sample(m, wo, true, vec2(uni(rng), uni(rng)), uni(rng), &s)) continue;
        for (int k = 0; k < 3; ++k) {
          sum[k] += s.weight[k];
          sum2[k] += double(s.weight[k]) * s.weight[k];
        }
      }
      for (int k = 0; k < 3; ++k) {
        const double mean = sum[k] / kN;
        const double se = std::sqrt(std::max(0.0, sum2[k] / kN - mean * mean) / kN);
        EXPECT_LE(mean, 1.0 + 4 * se) << c.name << " at " << a << " deg, channel " << k;
        // ...and never more than the lobes' combined reflectance kd + ks.
        EXPECT_LE(mean, m.kd[k] + m.ks[k] + 4 * se + 1e-6) << c.name << " channel " << k;
      }
    }
  }
}

TEST(BsdfSampling, DiffuseAlbedoEqualsColour) {
  const ShadingMaterial m = make_shading_material(make(MaterialType::Plastic, vec3(0.7f), 0, 0));
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> uni(0.f, 1.f);
  BsdfSample s;
  ASSERT_TRUE(bsdf_sample(m, vec3(0, 0, 1), true, vec2(uni(rng), uni(rng)), uni(rng), &s));
  // Cosine sampling of a Lambertian lobe has zero variance: every weight is the albedo.
  EXPECT_NEAR(s.weight.x, 0.7f, 1e-5f);
}

TEST(BsdfEval, Reciprocal) {
  const ShadingMaterial m =
      make_shading_material(make(MaterialType::Metal, vec3(0.8f, 0.6f, 0.4f), 0.7f, 0.3f));
  const vec3 a = glm::normalize(vec3(0.3f, 0.2f, 0.9f)),
             b = glm::normalize(vec3(-0.5f, 0.1f, 0.4f));
  const vec3 fab = bsdf_eval(m, a, b) / b.z, fba = bsdf_eval(m, b, a) / a.z;
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(fab[k], fba[k], 1e-5f * std::max(1.f, fab[k]));
}

TEST(BsdfSampling, IdealPlasticLobeProbabilities) {
  // Roughness 0: the specular lobe is an ideal mirror picked with probability p_spec.
  const ShadingMaterial m = make_shading_material(make(MaterialType::Plastic, vec3(0.5f), 0.4f, 0));
  const vec3 wo = glm::normalize(vec3(0.4f, 0.f, 1.f));
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> uni(0.f, 1.f);
  int delta = 0;
  constexpr int kN = 100000;
  for (int i = 0; i < kN; ++i) {
    BsdfSample s;
    ASSERT_TRUE(bsdf_sample(m, wo, true, vec2(uni(rng), uni(rng)), uni(rng), &s));
    if (s.delta) {
      ++delta;
      EXPECT_NEAR(s.wi.x, -wo.x, 1e-6f);
      EXPECT_NEAR(s.wi.z, wo.z, 1e-6f);
    }
  }
  const double p = m.p_spec, sigma = std::sqrt(p * (1 - p) / kN);
  EXPECT_NEAR(double(delta) / kN, p, 4 * sigma);
}

TEST(BsdfSampling, GlassFollowsFresnelAndSnell) {
  Material g;
  g.type = MaterialType::Glass;
  g.ior = 1.5f;
  g.colour = vec3(1.f);
  const ShadingMaterial m = make_shading_material(g);
  std::mt19937 rng(13);
  std::uniform_real_distribution<float> uni(0.f, 1.f);
  for (bool front : {true, false}) {
    for (float a : {0.f, 30.f, 40.f, 60.f, 85.f}) {
      const float t = glm::radians(a);
      const vec3 wo(std::sin(t), 0.f, std::cos(t));
      const float eta = front ? 1.5f : 1.f / 1.5f;
      const float fresnel = fresnel_dielectric(wo.z, eta);
      constexpr int kN = 40000;
      int reflected = 0;
      for (int i = 0; i < kN; ++i) {
        BsdfSample s;
        ASSERT_TRUE(bsdf_sample(m, wo, front, vec2(uni(rng), uni(rng)), uni(rng), &s));
        ASSERT_TRUE(s.delta);
        if (s.wi.z > 0) {
          ++reflected;
          EXPECT_NEAR(s.wi.x, -wo.x, 1e-6f);
          EXPECT_FLOAT_EQ(s.weight.x, 1.f);
        } else {
          // Snell: eta_i sin_i = eta_t sin_t, in the plane of incidence, on the far side.
          const float sin_t = std::sqrt(s.wi.x * s.wi.x + s.wi.y * s.wi.y);
          EXPECT_NEAR(sin_t * eta, std::sin(t), 1e-5f);
          EXPECT_LE(s.wi.x, 0.f);
          // Energy (not radiance) is conserved: weight * eta^2 is the transmitted fraction's 1.
          EXPECT_NEAR(s.weight.x * eta * eta, 1.f, 1e-5f);
        }
      }
      const double sigma = std::sqrt(fresnel * (1 - fresnel) / kN) + 1e-9;
      EXPECT_NEAR(double(reflected) / kN, fresnel, 4 * sigma + 1e-9)
          << (front ? "entering" : "leaving") << " at " << a;
    }
  }
  // Published values: normal incidence on n = 1.5 reflects 4 %; total internal reflection past
  // the critical angle asin(1/1.5) = 41.8 deg when leaving.
  EXPECT_NEAR(fresnel_dielectric(1.f, 1.5f), 0.04f, 1e-6f);
  EXPECT_EQ(fresnel_dielectric(std::cos(glm::radians(45.f)), 1.f / 1.5f), 1.f);
}

}  // namespace
}  // namespace sel
