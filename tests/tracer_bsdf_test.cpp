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

// ---- GGX directional albedo: a reference independent of the product ----------------------------
// EnergyIsConserved above is only an upper bound: a glossy or metal lobe that returned half its
// energy would pass it. The lower bound needs the lobe's true albedo
//   E(wo) = integral over wi of f(wo, wi) cos_i,  f = D G2 / (4 cos_o cos_i)
// for the lobe bsdf.h documents and smooth_lobes computes: GGX D (Walter et al. 2007), the
// height-correlated Smith G2 = 1 / (1 + Lambda_o + Lambda_i) with GGX's
// Lambda = (sqrt(1 + alpha^2 tan^2) - 1) / 2 (Heitz 2014, "Understanding the masking-shadowing
// function"), alpha = roughness, no Fresnel (F = 1, as Radiance's plastic and metal), and no
// multiple-scattering compensation (bsdf.h and the integrator have none).
// The reference is independent of the product: the formulas are written out here again from
// the papers (D in its tan^2 form, not the product's (a^2 - 1) cos^2 + 1 form), in double, and
// integrated by a deterministic midpoint rule over the hemisphere, where the product's estimate
// is the mean of its visible-normal sampling weights G2 / G1. A shared mistake would need the
// same wrong formula in two different forms, and the identities checked below pin D and Lambda.

double ref_ggx_d(double cos_h, double alpha) {
  if (cos_h <= 0) return 0;
  const double c2 = cos_h * cos_h, tan2 = (1 - c2) / c2, a2 = alpha * alpha;
  return a2 / (M_PI * c2 * c2 * (a2 + tan2) * (a2 + tan2));
}

double ref_lambda(double cos_t, double alpha) {
  const double c2 = cos_t * cos_t, tan2 = (1 - c2) / c2;
  return (std::sqrt(1 + alpha * alpha * tan2) - 1) / 2;
}

enum class G2Form { kHeightCorrelated, kSeparable };

double ref_g2(double cos_o, double cos_i, double alpha, G2Form form) {
  const double lo = ref_lambda(cos_o, alpha), li = ref_lambda(cos_i, alpha);
  return form == G2Form::kHeightCorrelated ? 1 / (1 + lo + li) : 1 / ((1 + lo) * (1 + li));
}

// What the midpoint rule integrates at one half vector h: "albedo" is f cos_i over wi, carried
// to h by dwi = 4 (wo . h) dh; "normalisation" is D cos_h, whose integral is 1 for any
// microfacet D (Walter et al.); "weak furnace" is G1(wo) D (wo . h)+ / cos_o, the distribution of
// visible normals, whose integral is 1 exactly when Lambda is D's own (Heitz 2014), so it checks
// D and Lambda against each other.
enum class Integrand { kAlbedo, kNormalisation, kWeakFurnace };

// The integral over the half-vector hemisphere, wo = (sin_o, 0, cos_o), on an n x 2n midpoint
// grid in t and phi with theta_h = atan(alpha tan t). The map only spaces the nodes so that a
// narrow lobe gets enough of them; its Jacobian is written out and D evaluated, nothing is
// sampled. wo is in the xz plane, so phi covers [0, pi) and the sum is doubled.
double ref_hemisphere(double cos_o, double alpha, int n, Integrand what,
                      G2Form form = G2Form::kHeightCorrelated) {
  const double sin_o = std::sqrt(std::max(0.0, 1 - cos_o * cos_o));
  const double g1_o = 1 / (1 + ref_lambda(cos_o, alpha));
  const double dt = (M_PI / 2) / n, dphi = M_PI / (2 * n);  // phi in [0, pi), doubled by symmetry
  std::vector<double> cos_phi(size_t(2 * n));
  for (int b = 0; b < 2 * n; ++b) cos_phi[size_t(b)] = std::cos((b + 0.5) * dphi);
  double sum = 0;
  for (int a = 0; a < n; ++a) {
    const double t = (a + 0.5) * dt, tan_t = std::tan(t);
    const double theta_h = std::atan(alpha * tan_t);
    const double dtheta_dt =
        alpha / (std::cos(t) * std::cos(t) * (1 + alpha * alpha * tan_t * tan_t));
    const double ch = std::cos(theta_h), sh = std::sin(theta_h);
    const double dh = sh * dtheta_dt * dt * dphi;  // solid angle of the node
    const double d = ref_ggx_d(ch, alpha);
    for (int b = 0; b < 2 * n; ++b) {
      const double hx = sh * cos_phi[size_t(b)], hz = ch;
      const double oh = sin_o * hx + cos_o * hz;
      double v = 0;
      if (what == Integrand::kNormalisation) {
        v = d * ch;
      } else if (oh > 0) {
        if (what == Integrand::kWeakFurnace) {
          v = g1_o * d * oh / cos_o;
        } else {
          const double cos_i = 2 * oh * hz - cos_o;  // reflect(-wo, h).z
          if (cos_i > 0) {
            const double f = d * ref_g2(cos_o, cos_i, alpha, form) / (4 * cos_o * cos_i);
            v = f * cos_i * 4 * oh;  // f cos_i |dwi / dh|
          }
        }
      }
      sum += v * dh;
    }
  }
  return 2 * sum;
}

// The albedo again by the plain definition, a midpoint rule over wi in (theta_i, phi_i) with no
// change of variables: slow to converge for narrow lobes, so only a cross-check of the mapped
// rule at moderate roughness.
double ref_albedo_plain(double cos_o, double alpha, int n) {
  const double sin_o = std::sqrt(std::max(0.0, 1 - cos_o * cos_o));
  const double dth = (M_PI / 2) / n, dphi = M_PI / (2 * n);
  double sum = 0;
  for (int a = 0; a < n; ++a) {
    const double th = (a + 0.5) * dth, ci = std::cos(th), si = std::sin(th);
    for (int b = 0; b < 2 * n; ++b) {
      const double phi = (b + 0.5) * dphi;
      const double wx = si * std::cos(phi), wy = si * std::sin(phi);
      const double hx = sin_o + wx, hy = wy, hz = cos_o + ci;
      const double hl = std::sqrt(hx * hx + hy * hy + hz * hz);
      const double f = ref_ggx_d(hz / hl, alpha) *
                       ref_g2(cos_o, ci, alpha, G2Form::kHeightCorrelated) / (4 * cos_o * ci);
      sum += f * ci * si * dth * dphi;
    }
  }
  return 2 * sum;
}

// The reference and a bound on its error: the midpoint rule is of second order, so the fine
// rule (800) is about four times closer than the coarse one (400) and their difference
// overstates the fine one's error.
struct RefAlbedo {
  double value, error;
};
RefAlbedo ggx_albedo(double cos_o, double alpha, G2Form form = G2Form::kHeightCorrelated) {
  const double coarse = ref_hemisphere(cos_o, alpha, 400, Integrand::kAlbedo, form);
  const double fine = ref_hemisphere(cos_o, alpha, 800, Integrand::kAlbedo, form);
  return {fine, std::abs(fine - coarse)};
}

// The quadrature is right before anything is compared with it: D integrates to 1 over projected
// area and the visible normals to 1 (both exact for GGX), and the mapped rule agrees with the
// plain one where the plain one converges.
TEST(GgxReference, QuadratureReproducesTheMicrofacetIdentities) {
  for (double alpha : {0.02, 0.05, 0.2, 0.5, 1.0})
    for (double deg : {0.0, 30.0, 60.0, 80.0}) {
      const double co = std::cos(deg * M_PI / 180);
      EXPECT_NEAR(ref_hemisphere(co, alpha, 400, Integrand::kNormalisation), 1, 1e-4)
          << "alpha " << alpha << " at " << deg;
      EXPECT_NEAR(ref_hemisphere(co, alpha, 400, Integrand::kWeakFurnace), 1, 1e-4)
          << "alpha " << alpha << " at " << deg;
      const RefAlbedo e = ggx_albedo(co, alpha);
      EXPECT_LT(e.error, 2e-4) << "alpha " << alpha << " at " << deg;
      EXPECT_LE(e.value, 1 + 1e-4);
    }
  for (double alpha : {0.5, 1.0})
    for (double deg : {0.0, 45.0, 75.0}) {
      const double co = std::cos(deg * M_PI / 180);
      EXPECT_NEAR(ref_albedo_plain(co, alpha, 600), ggx_albedo(co, alpha).value, 5e-4)
          << "alpha " << alpha << " at " << deg;
    }
}

struct SampledAlbedo {
  double mean[3], se[3];
};

// The product's albedo: the mean of bsdf_sample's weights (a failed sample counts 0).
SampledAlbedo sampled_albedo(const ShadingMaterial& m, const vec3& wo, uint32_t seed, int n) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> uni(0.f, 1.f);
  double sum[3] = {0, 0, 0}, sum2[3] = {0, 0, 0};
  for (int i = 0; i < n; ++i) {
    BsdfSample s;
    if (!bsdf_sample(m, wo, true, vec2(uni(rng), uni(rng)), uni(rng), &s)) continue;
    for (int k = 0; k < 3; ++k) {
      sum[k] += s.weight[k];
      sum2[k] += double(s.weight[k]) * s.weight[k];
    }
  }
  SampledAlbedo r;
  for (int k = 0; k < 3; ++k) {
    r.mean[k] = sum[k] / n;
    r.se[k] = std::sqrt(std::max(0.0, sum2[k] / n - r.mean[k] * r.mean[k]) / (n - 1));
  }
  return r;
}

// Plastic and metal reflect kd + ks E(wo): the sampled albedo must equal it, from below as well
// as from above, per channel, at roughnesses from glossy to fully rough and from normal to
// grazing incidence.
TEST(BsdfSampling, AlbedoEqualsTheGgxDirectionalAlbedo) {
  struct Case {
    const char* name;
    Material material;
  };
  const Case cases[] = {
      {"metal_glossy", make(MaterialType::Metal, vec3(0.95f, 0.8f, 0.6f), 1.f, 0.05f)},
      {"metal_mid", make(MaterialType::Metal, vec3(0.9f, 0.7f, 0.3f), 1.f, 0.2f)},
      {"metal_rough", make(MaterialType::Metal, vec3(0.8f), 0.9f, 0.5f)},
      {"metal_full", make(MaterialType::Metal, vec3(1.f, 0.6f, 0.4f), 1.f, 1.f)},
      {"plastic_glossy", make(MaterialType::Plastic, vec3(0.6f, 0.3f, 0.2f), 0.5f, 0.1f)},
      {"plastic_rough", make(MaterialType::Plastic, vec3(0.5f), 0.3f, 0.7f)},
  };
  constexpr int kN = 200000;
  uint32_t seed = 101;
  for (const Case& c : cases) {
    const ShadingMaterial m = make_shading_material(c.material);
    ASSERT_TRUE(m.ggx) << c.name;
    for (float deg : {0.f, 30.f, 60.f, 80.f}) {
      const float t = glm::radians(deg);
      const vec3 wo(std::sin(t), 0.f, std::cos(t));
      const RefAlbedo e = ggx_albedo(wo.z, m.alpha);
      const SampledAlbedo s = sampled_albedo(m, wo, seed++, kN);
      for (int k = 0; k < 3; ++k) {
        const double expected = m.kd[k] + m.ks[k] * e.value;
        const double tol = 4 * s.se[k] + m.ks[k] * e.error + 1e-4;
        // Power: the bound must see a lobe 2 % of the albedo short.
        ASSERT_LT(tol, 0.02 * expected) << c.name << " at " << deg << ": too noisy to test";
        EXPECT_NEAR(s.mean[k], expected, tol) << c.name << " at " << deg << " deg, channel " << k
                                              << " (E = " << e.value << ", se " << s.se[k] << ")";
      }
    }
  }
}

// White furnace of the GGX lobe alone: a metal with colour 1 and specularity 1 (F = 1, kd 0).
// The tracer does not compensate multiple scattering between microfacets, so its albedo is the
// single-scattering E(wo), short of 1 by what a rough surface sends into itself: that much it
// must lose, and no more. Smooth, it must be nearly lossless.
TEST(BsdfSampling, WhiteMetalFurnaceIsTheSingleScatteringAlbedo) {
  constexpr int kN = 200000;
  uint32_t seed = 301;
  for (float rough : {0.05f, 0.3f, 0.6f, 1.f}) {
    const ShadingMaterial m =
        make_shading_material(make(MaterialType::Metal, vec3(1.f), 1.f, rough));
    ASSERT_EQ(m.kd, vec3(0.f));
    ASSERT_EQ(m.ks, vec3(1.f));
    for (float deg : {0.f, 30.f, 60.f, 80.f}) {
      const float t = glm::radians(deg);
      const vec3 wo(std::sin(t), 0.f, std::cos(t));
      const RefAlbedo e = ggx_albedo(wo.z, m.alpha);
      const SampledAlbedo s = sampled_albedo(m, wo, seed++, kN);
      const double tol = 4 * s.se[0] + e.error + 1e-4;
      ASSERT_LT(tol, 0.02 * e.value) << rough << " at " << deg << ": too noisy to test";
      EXPECT_NEAR(s.mean[0], e.value, tol) << "roughness " << rough << " at " << deg << " deg";
      if (rough <= 0.05f && deg <= 60.f) {
        EXPECT_GT(s.mean[0], 0.98) << deg;
      }
      if (rough >= 1.f) {
        // The loss is real at full roughness (so matching E is not matching 1)...
        EXPECT_LT(e.value, 0.9) << deg;
        EXPECT_LT(s.mean[0], 1 - 0.05) << deg;
      }
    }
  }
}

// The comparison can tell the tracer's G2 from the separable G1 G1 of Walter et al.: at full
// roughness and grazing incidence the two albedos differ by far more than the tolerances above
// (0.668 and 0.523), so a product that switched forms would fail.
TEST(GgxReference, HeightCorrelatedAndSeparableG2AreDistinguishable) {
  const double co = std::cos(80 * M_PI / 180);
  const double hc = ggx_albedo(co, 1.0).value;
  const double sep = ggx_albedo(co, 1.0, G2Form::kSeparable).value;
  EXPECT_GT(hc - sep, 0.02 * hc) << hc << " vs " << sep;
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
