// Tests of the saliency engine against the contract in saliency/saliency.h. Every expected value
// comes from this file: the sRGB transfer, the Gaussian pyramid, the bilinear sampling, the
// centre-surround formulas, the Sobel edges and the model-space fall-offs are re-implemented
// here, straightforwardly and in double precision, from the header's text.
#include "saliency/saliency.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace sel::saliency {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// ---------------------------------------------------------------------------------------------
// Reference implementation (independent of the engine)

// IEC 61966-2-1 sRGB transfer.
double srgb_encode_ref(double x) {
  return x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1.0 / 2.4) - 0.055;
}
double srgb_decode_ref(double v) {
  return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4);
}
// display = sRGB-encode(clamp(exposure * linear, 0, 1)); NaN -> 0.
double tonemap_ref(double linear, double exposure) {
  if (std::isnan(linear)) return 0.0;
  const double x = exposure * linear;
  return srgb_encode_ref(x < 0.0 ? 0.0 : (x > 1.0 ? 1.0 : x));
}
// Linear value whose display value (exposure 1) is `display`.
float linear_for_display(double display) { return float(srgb_decode_ref(display)); }
vec3 linear_for_display(double r, double g, double b) {
  return vec3(linear_for_display(r), linear_for_display(g), linear_for_display(b));
}

double lum_ref(const glm::dvec3& c) { return 0.64 * c.x + 0.32 * c.y + 0.04 * c.z; }

constexpr double kBinomial[4] = {1.0 / 8, 3.0 / 8, 3.0 / 8, 1.0 / 8};
constexpr int kPairs[6][2] = {{2, 5}, {2, 6}, {3, 6}, {3, 7}, {4, 7}, {4, 8}};

struct RefLevel {
  int w = 0, h = 0;
  std::vector<glm::dvec3> p;
  const glm::dvec3& at(int x, int y) const { return p[size_t(y) * w + x]; }
  glm::dvec3& at(int x, int y) { return p[size_t(y) * w + x]; }
};

int clampi(int v, int lo, int hi) { return v < lo ? lo : (v > hi ? hi : v); }

// Level L+1 pixel i = sum_k w_k * level-L pixel clamp(2i - 1 + k), separably in x then y.
RefLevel ref_downsample(const RefLevel& a) {
  const int nw = a.w / 2, nh = a.h / 2;
  RefLevel tmp{nw, a.h, std::vector<glm::dvec3>(size_t(nw) * a.h)};
  for (int y = 0; y < a.h; ++y)
    for (int i = 0; i < nw; ++i) {
      glm::dvec3 s(0.0);
      for (int k = 0; k < 4; ++k) s += kBinomial[k] * a.at(clampi(2 * i - 1 + k, 0, a.w - 1), y);
      tmp.at(i, y) = s;
    }
  RefLevel b{nw, nh, std::vector<glm::dvec3>(size_t(nw) * nh)};
  for (int j = 0; j < nh; ++j)
    for (int i = 0; i < nw; ++i) {
      glm::dvec3 s(0.0);
      for (int k = 0; k < 4; ++k) s += kBinomial[k] * tmp.at(i, clampi(2 * j - 1 + k, 0, a.h - 1));
      b.at(i, j) = s;
    }
  return b;
}

// Full-resolution pixel X samples level L at u = (X + 0.5) / 2^L - 0.5, clamped to [0, w_L - 1].
glm::dvec3 ref_sample(const RefLevel& lv, int level, int X, int Y) {
  const double s = std::ldexp(1.0, level);
  const double u = std::clamp((X + 0.5) / s - 0.5, 0.0, double(lv.w - 1));
  const double v = std::clamp((Y + 0.5) / s - 0.5, 0.0, double(lv.h - 1));
  const int x0 = int(std::floor(u)), y0 = int(std::floor(v));
  const int x1 = std::min(x0 + 1, lv.w - 1), y1 = std::min(y0 + 1, lv.h - 1);
  const double fx = u - x0, fy = v - y0;
  return (1 - fy) * ((1 - fx) * lv.at(x0, y0) + fx * lv.at(x1, y0)) +
         fy * ((1 - fx) * lv.at(x0, y1) + fx * lv.at(x1, y1));
}

struct Frame {
  int w = 0, h = 0;
  std::vector<vec3> rgb;
  std::vector<float> depth;
  std::vector<vec2> motion;
  std::vector<uint32_t> ids;
  std::vector<float> times;
  bool still = false;

  Frame(int w_, int h_, vec3 fill = vec3(0.f)) : w(w_), h(h_), rgb(size_t(w_) * h_, fill) {}
  size_t idx(int x, int y) const { return size_t(y) * w + x; }
  vec3& px(int x, int y) { return rgb[idx(x, y)]; }
  Input input() const {
    Input in;
    in.width = w;
    in.height = h;
    in.rgb = rgb;
    in.depth = depth;
    in.motion = motion;
    in.object_id = ids;
    in.screen_time = times;
    in.still = still;
    return in;
  }
};

std::vector<RefLevel> ref_pyramid(const Frame& f, double exposure) {
  std::vector<RefLevel> lv;
  RefLevel l0{f.w, f.h, std::vector<glm::dvec3>(f.rgb.size())};
  for (size_t i = 0; i < f.rgb.size(); ++i)
    l0.p[i] = glm::dvec3(tonemap_ref(f.rgb[i].x, exposure), tonemap_ref(f.rgb[i].y, exposure),
                         tonemap_ref(f.rgb[i].z, exposure));
  lv.push_back(std::move(l0));
  while (lv.size() < 9 && lv.back().w / 2 >= 1 && lv.back().h / 2 >= 1) {
    RefLevel next = ref_downsample(lv.back());
    lv.push_back(std::move(next));
  }
  return lv;
}

struct RefCS {
  int levels = 0, pairs = 0;
  std::vector<double> rg, by, lum;
};

RefCS ref_centre_surround(const Frame& f, double exposure, Opponency op) {
  const std::vector<RefLevel> lv = ref_pyramid(f, exposure);
  RefCS r;
  r.levels = int(lv.size());
  const size_t n = size_t(f.w) * f.h;
  r.rg.assign(n, 0.0);
  r.by.assign(n, 0.0);
  r.lum.assign(n, 0.0);
  for (const auto& pr : kPairs)
    if (pr[1] < r.levels) ++r.pairs;
  if (r.pairs == 0) return r;
  for (int y = 0; y < f.h; ++y)
    for (int x = 0; x < f.w; ++x) {
      double rg = 0, by = 0, lu = 0;
      for (const auto& pr : kPairs) {
        if (pr[1] >= r.levels) continue;
        const glm::dvec3 C = ref_sample(lv[pr[0]], pr[0], x, y);
        const glm::dvec3 S = ref_sample(lv[pr[1]], pr[1], x, y);
        const double Cr = C.x, Cg = C.y, Cb = C.z, Sr = S.x, Sg = S.y, Sb = S.z;
        if (op == Opponency::kItti) {
          rg += std::abs((Cr - Cg) - (Sg - Sr));
          by += std::abs((Cb - (Cr + Cg) / 2) - ((Sr + Sg) / 2 - Sb));
        } else {
          rg += std::abs(std::abs(Cg - Sr) - std::abs(Cr - Sg));
          by += std::abs(std::abs(Cb - (Sg + Sr) / 2) - std::abs((Cg + Cr) / 2 - Sb));
        }
        lu += std::abs(lum_ref(S) - lum_ref(C));
      }
      const size_t i = f.idx(x, y);
      r.rg[i] = rg / r.pairs;
      r.by[i] = by / r.pairs;
      r.lum[i] = lu / r.pairs;
    }
  return r;
}

// |Sobel_x| + |Sobel_y| (unscaled 3x3 kernels, clamped indices) of the level-1 luminance,
// bilinear to full resolution.
std::vector<double> ref_edges(const Frame& f, double exposure) {
  const std::vector<RefLevel> lv = ref_pyramid(f, exposure);
  const RefLevel& l1 = lv.at(1);
  auto L = [&](int x, int y) { return lum_ref(l1.at(clampi(x, 0, l1.w - 1), clampi(y, 0, l1.h - 1))); };
  RefLevel e{l1.w, l1.h, std::vector<glm::dvec3>(l1.p.size())};
  for (int y = 0; y < l1.h; ++y)
    for (int x = 0; x < l1.w; ++x) {
      const double sx = (L(x + 1, y - 1) + 2 * L(x + 1, y) + L(x + 1, y + 1)) -
                        (L(x - 1, y - 1) + 2 * L(x - 1, y) + L(x - 1, y + 1));
      const double sy = (L(x - 1, y + 1) + 2 * L(x, y + 1) + L(x + 1, y + 1)) -
                        (L(x - 1, y - 1) + 2 * L(x, y - 1) + L(x + 1, y - 1));
      e.at(x, y) = glm::dvec3(std::abs(sx) + std::abs(sy));
    }
  std::vector<double> out(size_t(f.w) * f.h);
  for (int y = 0; y < f.h; ++y)
    for (int x = 0; x < f.w; ++x) out[f.idx(x, y)] = ref_sample(e, 1, x, y).x;
  return out;
}

// Model-space fall-offs as the header writes them.
double gauss_ref(double v, double a, double s) { return std::exp(-(v / a) * (v / a) / (2 * s * s)); }
double motion_ref(double v, const Options& o) {
  return v < o.stationary ? 0.0 : gauss_ref(v, o.motion_a, o.motion_m);
}
double depth_ref(double d, const Options& o) { return gauss_ref(d, o.depth_a, o.depth_d); }
double habituation_ref(double t, const Options& o) {
  return gauss_ref(t, o.habituation_a, o.habituation_h);
}

// ---------------------------------------------------------------------------------------------
// Helpers

struct Result {
  Maps maps;
  Stats stats;
};

Result run(const Frame& f, const Options& o = Options::classic()) {
  Engine e;
  Result r;
  e.compute(f.input(), o, &r.maps, &r.stats);
  return r;
}

const ImageF& ch(const Result& r, Channel c) { return r.maps.channel[int(c)]; }
ChannelState state(const Result& r, Channel c) { return r.stats.state[int(c)]; }

float max_of(const ImageF& m) { return *std::max_element(m.pixels.begin(), m.pixels.end()); }
float min_of(const ImageF& m) { return *std::min_element(m.pixels.begin(), m.pixels.end()); }
bool all_finite(const ImageF& m) {
  return std::all_of(m.pixels.begin(), m.pixels.end(), [](float v) { return std::isfinite(v); });
}
std::pair<int, int> argmax(const ImageF& m) {
  const size_t i = size_t(std::max_element(m.pixels.begin(), m.pixels.end()) - m.pixels.begin());
  return {int(i % m.width), int(i / m.width)};
}

// Every computed channel and the composite are finite, of the frame's size, in [0, 1].
void expect_maps_sane(const Result& r, int w, int h, const std::string& what) {
  EXPECT_EQ(r.maps.width, w) << what;
  EXPECT_EQ(r.maps.height, h) << what;
  ASSERT_EQ(r.maps.composite.width, w) << what;
  ASSERT_EQ(r.maps.composite.height, h) << what;
  ASSERT_EQ(r.maps.composite.size(), size_t(w) * h) << what;
  EXPECT_TRUE(all_finite(r.maps.composite)) << what << ": composite";
  EXPECT_GE(min_of(r.maps.composite), 0.f) << what;
  EXPECT_LE(max_of(r.maps.composite), 1.f + 1e-6f) << what;
  for (int c = 0; c < kChannelCount; ++c) {
    const ImageF& m = r.maps.channel[c];
    if (r.stats.state[c] == ChannelState::kComputed) {
      ASSERT_EQ(m.width, w) << what << ": " << kChannelNames[c];
      ASSERT_EQ(m.height, h) << what << ": " << kChannelNames[c];
      ASSERT_EQ(m.size(), size_t(w) * h) << what << ": " << kChannelNames[c];
      EXPECT_TRUE(all_finite(m)) << what << ": " << kChannelNames[c];
      EXPECT_GE(min_of(m), 0.f) << what << ": " << kChannelNames[c];
      EXPECT_LE(max_of(m), 1.f + 1e-6f) << what << ": " << kChannelNames[c];
    } else {
      EXPECT_TRUE(m.empty()) << what << ": " << kChannelNames[c] << " not computed but not empty";
    }
  }
}

// The engine's raw value (channel * max(raw_max, noise_floor)) equals `ref` at every pixel, and
// raw_max is ref's maximum.
void expect_raw_matches(const Result& r, Channel c, const std::vector<double>& ref, int w,
                        float noise_floor, const std::string& what) {
  const ImageF& m = ch(r, c);
  ASSERT_EQ(state(r, c), ChannelState::kComputed) << what;
  ASSERT_EQ(m.size(), ref.size()) << what;
  const double ref_max = *std::max_element(ref.begin(), ref.end());
  const double raw_max = r.stats.raw_max[int(c)];
  EXPECT_NEAR(raw_max, ref_max, std::max(1e-6, 1e-4 * ref_max))
      << what << " " << kChannelNames[int(c)] << ": stats.raw_max";
  const double scale = std::max(raw_max, double(noise_floor));
  int bad = 0;
  double worst = 0, worst_ref = 0, worst_eng = 0;
  int wx = -1, wy = -1;
  for (size_t i = 0; i < ref.size(); ++i) {
    const double eng = double(m.pixels[i]) * scale;
    const double err = std::abs(eng - ref[i]);
    const double tol = std::max(1e-6, 1e-4 * std::abs(ref[i]));
    if (!(err <= tol)) {
      ++bad;
      if (!(err <= worst)) {
        worst = err;
        worst_ref = ref[i];
        worst_eng = eng;
        wx = int(i % w);
        wy = int(i / w);
      }
    }
  }
  EXPECT_EQ(bad, 0) << what << " " << kChannelNames[int(c)] << ": " << bad << " of " << ref.size()
                    << " pixels differ; worst at (" << wx << ", " << wy << "): engine raw "
                    << worst_eng << ", expected " << worst_ref << " (raw_max " << raw_max
                    << ", reference max " << ref_max << ")";
}

// A 64x64-proportioned test picture: smooth colour gradients plus coloured rectangles (one
// brighter than white, which the tone map clips).
Frame structured(int w, int h) {
  Frame f(w, h);
  auto sx = [&](double v) { return int(v * w / 64.0); };
  auto sy = [&](double v) { return int(v * h / 64.0); };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double X = x * 64.0 / w, Y = y * 64.0 / h;
      f.px(x, y) = vec3(float(0.15 + 0.1 * std::sin(X * 0.2)), float(0.2 + 0.1 * std::cos(Y * 0.15)),
                        float(0.1 + 0.05 * std::sin((X + Y) * 0.1)));
    }
  auto rect = [&](int x0, int y0, int x1, int y1, vec3 c) {
    for (int y = sy(y0); y < sy(y1); ++y)
      for (int x = sx(x0); x < sx(x1); ++x) f.px(x, y) = c;
  };
  rect(8, 10, 20, 26, vec3(0.9f, 0.1f, 0.05f));   // red
  rect(36, 30, 56, 44, vec3(0.05f, 0.1f, 0.8f));  // blue
  rect(20, 44, 30, 60, vec3(0.8f, 0.7f, 0.05f));  // yellow
  rect(44, 6, 52, 14, vec3(2.0f, 1.8f, 1.5f));    // over-exposed
  return f;
}

// Adds depth, motion, object ids and screen times to a frame (background: left 10 % of columns).
void add_model_buffers(Frame& f) {
  const size_t n = size_t(f.w) * f.h;
  f.depth.assign(n, kInf);
  f.motion.assign(n, vec2(0.f));
  f.ids.assign(n, 0u);
  f.times = {0.f, 2.5f, 30.f};
  for (int y = 0; y < f.h; ++y)
    for (int x = 0; x < f.w; ++x) {
      const size_t i = f.idx(x, y);
      if (x < std::max(1, f.w / 10)) continue;  // background
      f.ids[i] = x < f.w / 2 ? 1u : (y < f.h / 2 ? 2u : 3u);
      f.depth[i] = 2.f + 0.1f * x + 0.05f * y;
      f.motion[i] = vec2(0.02f * float(x - f.w / 2), 0.015f * float(y - f.h / 2));
    }
}

double dist(double x0, double y0, double x1, double y1) { return std::hypot(x0 - x1, y0 - y1); }

// ---------------------------------------------------------------------------------------------
// Tests

// channel_index and state_name map names both ways as the header lists them.
TEST(SaliencyEngine, ChannelNamesAndStates) {
  for (int c = 0; c < kChannelCount; ++c) EXPECT_EQ(channel_index(kChannelNames[c]), c);
  EXPECT_EQ(channel_index("rg"), 0);
  EXPECT_EQ(channel_index("habituation"), 7);
  EXPECT_EQ(channel_index("centre"), 8);
  EXPECT_EQ(channel_index("orientation"), -1);
  EXPECT_EQ(channel_index(""), -1);
  EXPECT_TRUE(is_image_space(Channel::kEdges));
  EXPECT_FALSE(is_image_space(Channel::kMotion));
  for (ChannelState s : {ChannelState::kComputed, ChannelState::kZeroWeight, ChannelState::kStill,
                         ChannelState::kNoInput, ChannelState::kImageTooSmall})
    EXPECT_FALSE(state_name(s).empty());
}

// tonemap_display is sRGB-encode(clamp(exposure * x, 0, 1)) with NaN -> 0 (to 3e-5 display
// units, 1/130 of an 8-bit step: the header gives no precision, and the engine may tabulate).
TEST(SaliencyEngine, TonemapDisplayMatchesSrgbFormula) {
  for (float e : {1.f, 0.5f, 2.f, 7.3f})
    for (float x : {0.f, 1e-4f, 0.002f, 0.0031308f, 0.01f, 0.05f, 0.18f, 0.5f, 0.9f, 1.f, 1.5f,
                    100.f, -0.3f, kInf, -kInf})
      EXPECT_NEAR(tonemap_display(x, e), tonemap_ref(x, e), 3e-5) << "x " << x << " exposure " << e;
  // Dense sweep over [0, 1.1].
  double worst = 0, worst_x = 0;
  for (int i = 0; i <= 110000; ++i) {
    const float x = float(i) / 100000.f;
    const double err = std::abs(tonemap_display(x, 1.f) - tonemap_ref(x, 1.0));
    if (err > worst) worst = err, worst_x = x;
  }
  EXPECT_LT(worst, 3e-5) << "at x " << worst_x;
  EXPECT_EQ(tonemap_display(0.f, 1.f), 0.f);
  EXPECT_EQ(tonemap_display(1.f, 1.f), 1.f);
  EXPECT_EQ(tonemap_display(kInf, 1.f), 1.f);
  EXPECT_EQ(tonemap_display(kNaN, 1.f), 0.f);
  EXPECT_NEAR(tonemap_display(0.214041f, 1.f), 0.5f, 1e-5);  // sRGB 0.5 = linear 0.214041
}

// Colour pop-out: among equal-luminance grey discs one red disc is the most salient, in the
// composite and in R-G, with both opponency readings.
TEST(SaliencyEngine, ColourPopOutRedAmongEqualLuminanceGreys) {
  const int W = 256, H = 256;
  const double R = 12;
  const double grey_display = 0.64 * 0.8 + 0.32 * 0.2 + 0.04 * 0.2;  // = red's luminance, 0.584
  const vec3 bg = linear_for_display(0.05, 0.05, 0.05);
  const vec3 grey = linear_for_display(grey_display, grey_display, grey_display);
  const vec3 red = linear_for_display(0.8, 0.2, 0.2);
  // Sanity of the construction: equal luminance of display values.
  {
    auto disp = [](vec3 c) {
      return glm::dvec3(tonemap_ref(c.x, 1), tonemap_ref(c.y, 1), tonemap_ref(c.z, 1));
    };
    ASSERT_NEAR(lum_ref(disp(grey)), lum_ref(disp(red)), 1e-6);
  }
  Frame f(W, H, bg);
  const double rx = 208, ry = 128;
  for (double cy : {48.0, 128.0, 208.0})
    for (double cx : {48.0, 128.0, 208.0}) {
      const vec3 c = (cx == rx && cy == ry) ? red : grey;
      for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x)
          if (dist(x + 0.5, y + 0.5, cx, cy) <= R) f.px(x, y) = c;
    }
  for (Opponency op : {Opponency::kItti, Opponency::kPrinted}) {
    const std::string what = op == Opponency::kItti ? "kItti" : "kPrinted";
    Options o = Options::classic();
    o.opponency = op;
    const Result r = run(f, o);
    expect_maps_sane(r, W, H, what);
    ASSERT_EQ(state(r, Channel::kRG), ChannelState::kComputed);
    EXPECT_EQ(r.stats.pyramid_levels, 9) << what;
    EXPECT_EQ(r.stats.pairs_used, 6) << what;
    const auto [cx, cy] = argmax(r.maps.composite);
    EXPECT_LE(dist(cx + 0.5, cy + 0.5, rx, ry), R + 2)
        << what << ": composite maximum at (" << cx << ", " << cy << "), value "
        << r.maps.composite.at(cx, cy) << "; red disc at (" << rx << ", " << ry << ")";
    const auto [gx, gy] = argmax(ch(r, Channel::kRG));
    EXPECT_LE(dist(gx + 0.5, gy + 0.5, rx, ry), R + 2)
        << what << ": R-G maximum at (" << gx << ", " << gy << ")";
  }
}

// Brightness pop-out: a bright square on mid grey holds the composite's maximum.
TEST(SaliencyEngine, BrightSquarePopsOut) {
  const int W = 256, H = 256;
  Frame f(W, H, vec3(0.2f));
  const int x0 = 150, x1 = 174, y0 = 60, y1 = 84;  // [x0, x1) x [y0, y1)
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) f.px(x, y) = vec3(1.f);
  const Result r = run(f);
  expect_maps_sane(r, W, H, "square");
  const auto [mx, my] = argmax(r.maps.composite);
  const int dx = std::max({x0 - mx, 0, mx - (x1 - 1)});
  const int dy = std::max({y0 - my, 0, my - (y1 - 1)});
  EXPECT_LE(std::max(dx, dy), 2) << "composite maximum at (" << mx << ", " << my << ")";
  EXPECT_GT(max_of(r.maps.composite), 0.f);
}

// Constant images give a flat composite and finite maps; achromatic ones (constant or not) keep
// R-G and B-Y near zero instead of stretching rounding noise to full strength.
TEST(SaliencyEngine, ConstantAndAchromaticImages) {
  struct Case {
    std::string name;
    vec3 colour;
    bool achromatic;
  };
  for (const Case& c : {Case{"grey 0.3", vec3(0.3f), true}, Case{"black", vec3(0.f), true},
                        Case{"white", vec3(1.f), true},
                        Case{"coloured", vec3(0.4f, 0.1f, 0.25f), false}}) {
    for (auto [w, h] : {std::pair{64, 64}, std::pair{96, 80}}) {
      const Frame f(w, h, c.colour);
      const Result r = run(f);
      const std::string what = c.name + " " + std::to_string(w) + "x" + std::to_string(h);
      expect_maps_sane(r, w, h, what);
      EXPECT_LT(max_of(r.maps.composite) - min_of(r.maps.composite), 1e-6f) << what;
      if (c.achromatic) {
        ASSERT_EQ(state(r, Channel::kRG), ChannelState::kComputed) << what;
        ASSERT_EQ(state(r, Channel::kBY), ChannelState::kComputed) << what;
        EXPECT_LT(max_of(ch(r, Channel::kRG)), 1e-3f) << what;
        EXPECT_LT(max_of(ch(r, Channel::kBY)), 1e-3f) << what;
      }
    }
  }
  // Achromatic but structured: grey checkerboard and grey gradient.
  for (int kind = 0; kind < 2; ++kind) {
    Frame f(64, 64);
    for (int y = 0; y < 64; ++y)
      for (int x = 0; x < 64; ++x)
        f.px(x, y) = vec3(kind == 0 ? (((x / 8) + (y / 8)) % 2 ? 0.6f : 0.1f) : float(x) / 63.f);
    const std::string what = kind == 0 ? "grey checkerboard" : "grey gradient";
    const Result r = run(f);
    expect_maps_sane(r, 64, 64, what);
    EXPECT_LT(max_of(ch(r, Channel::kRG)), 1e-3f) << what;
    EXPECT_LT(max_of(ch(r, Channel::kBY)), 1e-3f) << what;
    EXPECT_LT(r.stats.raw_max[int(Channel::kRG)], 1e-4f) << what;
    EXPECT_LT(r.stats.raw_max[int(Channel::kBY)], 1e-4f) << what;
    EXPECT_GT(r.stats.raw_max[int(Channel::kLuminance)], Options::classic().noise_floor) << what;
    EXPECT_GT(max_of(ch(r, Channel::kLuminance)), 0.5f) << what;
  }
}

// Centre-surround R-G, B-Y and luminance equal a hand-built pyramid + bilinear + formula
// computation at every pixel (raw = channel * max(raw_max, noise_floor)).
TEST(SaliencyEngine, CentreSurroundMatchesHandComputation) {
  struct Case {
    int w, h;
    float exposure;
    Opponency op;
  };
  const Case cases[] = {{64, 64, 1.f, Opponency::kItti},    {64, 64, 1.f, Opponency::kPrinted},
                        {64, 64, 1.7f, Opponency::kItti},   {100, 80, 1.f, Opponency::kItti},
                        {100, 80, 0.6f, Opponency::kPrinted}, {128, 128, 1.f, Opponency::kItti},
                        {256, 200, 1.f, Opponency::kItti},  {256, 256, 1.f, Opponency::kPrinted}};
  for (const Case& c : cases) {
    const Frame f = structured(c.w, c.h);
    Options o = Options::classic();
    o.exposure = c.exposure;
    o.opponency = c.op;
    const Result r = run(f, o);
    const RefCS ref = ref_centre_surround(f, c.exposure, c.op);
    const std::string what = std::to_string(c.w) + "x" + std::to_string(c.h) + " exposure " +
                             std::to_string(c.exposure) +
                             (c.op == Opponency::kItti ? " kItti" : " kPrinted");
    EXPECT_EQ(r.stats.pyramid_levels, ref.levels) << what;
    EXPECT_EQ(r.stats.pairs_used, ref.pairs) << what;
    expect_maps_sane(r, c.w, c.h, what);
    expect_raw_matches(r, Channel::kRG, ref.rg, c.w, o.noise_floor, what);
    expect_raw_matches(r, Channel::kBY, ref.by, c.w, o.noise_floor, what);
    expect_raw_matches(r, Channel::kLuminance, ref.lum, c.w, o.noise_floor, what);
  }
  // The 64x64 case the brief singles out: 7 levels, pairs (2,5), (2,6), (3,6); two pixels
  // spelled out.
  const Frame f = structured(64, 64);
  const Result r = run(f);
  const RefCS ref = ref_centre_surround(f, 1.0, Opponency::kItti);
  EXPECT_EQ(r.stats.pyramid_levels, 7);
  EXPECT_EQ(r.stats.pairs_used, 3);
  EXPECT_EQ(ref.pairs, 3);
  const float nf = Options::classic().noise_floor;
  for (auto [x, y] : {std::pair{14, 18}, std::pair{45, 37}, std::pair{31, 50}}) {
    for (Channel c : {Channel::kRG, Channel::kBY, Channel::kLuminance}) {
      const std::vector<double>& rv =
          c == Channel::kRG ? ref.rg : (c == Channel::kBY ? ref.by : ref.lum);
      const double expected = rv[f.idx(x, y)];
      const double raw = double(ch(r, c).at(x, y)) * std::max(r.stats.raw_max[int(c)], nf);
      EXPECT_NEAR(raw, expected, std::max(1e-6, 1e-4 * expected))
          << kChannelNames[int(c)] << " at (" << x << ", " << y << ")";
    }
  }
}

// Normalisation by max(raw_max, noise_floor): a faintly coloured image's R-G peaks below 1
// (raw_max / noise_floor), matching the hand computation; a larger noise floor scales it down.
TEST(SaliencyEngine, NoiseFloorKeepsWeakChannelsWeak) {
  Frame f(64, 64, linear_for_display(0.5, 0.5, 0.5));
  for (int y = 20; y < 36; ++y)
    for (int x = 24; x < 40; ++x) f.px(x, y) = linear_for_display(0.51, 0.5, 0.5);
  const RefCS ref = ref_centre_surround(f, 1.0, Opponency::kItti);
  const double ref_max = *std::max_element(ref.rg.begin(), ref.rg.end());
  ASSERT_GT(ref_max, 1e-4);
  ASSERT_LT(ref_max, 0.02);  // the case under test: below the default noise floor
  for (float nf : {0.02f, 0.05f}) {
    Options o = Options::classic();
    o.noise_floor = nf;
    const Result r = run(f, o);
    expect_raw_matches(r, Channel::kRG, ref.rg, 64, nf, "faint red, noise_floor " + std::to_string(nf));
    EXPECT_NEAR(max_of(ch(r, Channel::kRG)), ref_max / nf, 1e-3 * ref_max / nf) << nf;
    // Luminance (a 0.0064 display step) is below the floor too.
    const double lum_max = *std::max_element(ref.lum.begin(), ref.lum.end());
    ASSERT_LT(lum_max, 0.02);
    expect_raw_matches(r, Channel::kLuminance, ref.lum, 64, nf,
                       "faint red, noise_floor " + std::to_string(nf));
    EXPECT_NEAR(max_of(ch(r, Channel::kLuminance)), lum_max / nf, 1e-3 * lum_max / nf) << nf;
  }
}

// Edges: proportional to |Sobel_x| + |Sobel_y| of the level-1 luminance, bilinear to full
// resolution (checked away from the border, where the header leaves the handling open).
TEST(SaliencyEngine, EdgesAreSobelOfLevelOneLuminance) {
  for (auto [w, h] : {std::pair{64, 64}, std::pair{100, 80}}) {
    const Frame f = structured(w, h);
    const Result r = run(f);
    ASSERT_EQ(state(r, Channel::kEdges), ChannelState::kComputed);
    const std::vector<double> ref = ref_edges(f, 1.0);
    const ImageF& e = ch(r, Channel::kEdges);
    ASSERT_EQ(e.size(), ref.size());
    EXPECT_NEAR(max_of(e), 1.f, 1e-5f);  // plenty of signal: normalised to peak 1
    // Least-squares scale over the interior, then every interior pixel must follow it.
    double num = 0, den = 0, ref_max = 0;
    const int m = 8;
    for (int y = m; y < h - m; ++y)
      for (int x = m; x < w - m; ++x) {
        num += double(e.at(x, y)) * ref[f.idx(x, y)];
        den += ref[f.idx(x, y)] * ref[f.idx(x, y)];
        ref_max = std::max(ref_max, ref[f.idx(x, y)]);
      }
    ASSERT_GT(den, 0);
    const double k = num / den;
    int bad = 0;
    double worst = 0;
    int wx = -1, wy = -1;
    for (int y = m; y < h - m; ++y)
      for (int x = m; x < w - m; ++x) {
        const double err = std::abs(double(e.at(x, y)) - k * ref[f.idx(x, y)]);
        if (err > 1e-4 * k * ref_max + 1e-6) {
          ++bad;
          if (err > worst) worst = err, wx = x, wy = y;
        }
      }
    EXPECT_EQ(bad, 0) << w << "x" << h << ": edges not proportional to the Sobel reference; worst "
                      << worst << " at (" << wx << ", " << wy << ")";
  }
}

// Model-space fall-offs: the three functions and the engine's maps follow the header's formulas.
TEST(SaliencyEngine, ModelSpaceFormulas) {
  // The single-value functions, default and changed constants.
  Options d = Options::classic();
  Options c = Options::classic();
  c.motion_m = 0.8f;
  c.motion_a = 10.f;
  c.stationary = 0.5f;
  c.depth_d = 0.3f;
  c.depth_a = 1.f;
  c.habituation_h = 0.255f;
  c.habituation_a = 25.f;
  for (const Options* o : {&d, &c}) {
    for (float v : {0.2f, 0.6f, 1.f, 5.f, 10.f, 20.f, 40.f, 100.f})
      EXPECT_NEAR(motion_saliency(v, *o), motion_ref(v, *o), 1e-6) << "v " << v;
    for (float z : {0.f, 0.1f, 0.25f, 0.5f, 1.f, 2.f, 5.f})
      EXPECT_NEAR(depth_saliency(z, *o), depth_ref(z, *o), 1e-6) << "D " << z;
    for (float t : {0.f, 1.f, 6.f, 20.f, 60.f, 188.4f, 600.f})
      EXPECT_NEAR(habituation_saliency(t, *o), habituation_ref(t, *o), 1e-6) << "t " << t;
    EXPECT_EQ(motion_saliency(0.f, *o), 0.f);
    EXPECT_EQ(motion_saliency(o->stationary * 0.99f, *o), 0.f);
    EXPECT_NEAR(motion_saliency(o->stationary * 1.01f, *o), motion_ref(o->stationary * 1.01, *o), 1e-6);
    EXPECT_GT(motion_saliency(o->stationary * 1.01f, *o), 0.9f);
    EXPECT_FLOAT_EQ(depth_saliency(0.f, *o), 1.f);
    EXPECT_FLOAT_EQ(habituation_saliency(0.f, *o), 1.f);
  }
  EXPECT_NEAR(motion_saliency(20.f, d), std::exp(-1.0 / (2 * 0.16)), 1e-6);  // v = A_M
  EXPECT_NEAR(depth_saliency(1.5f, d), std::exp(-1.0 / (2 * 0.36)), 1e-6);   // D = A_D

  // The engine's maps, per pixel.
  Frame f(40, 30, vec3(0.3f));
  add_model_buffers(f);
  f.motion[f.idx(10, 3)] = vec2(0.008f, 0.f);   // 0.144 deg/s with the defaults: still
  f.motion[f.idx(11, 3)] = vec2(0.0087f, 0.f);  // 0.1566 deg/s: moving
  f.motion[f.idx(12, 3)] = vec2(0.f, -0.0087f);
  Options o2 = Options::classic();
  o2.degrees_per_pixel = 0.033f;
  o2.fps = 30.f;
  o2.motion_m = 0.8f;
  o2.motion_a = 10.f;
  o2.stationary = 0.05f;
  o2.depth_d = 0.3f;
  o2.depth_a = 1.f;
  o2.habituation_h = 0.255f;
  Options o3 = Options::classic();
  o3.view_angle = 60.f;
  o3.depth_unit = 4.f;
  o3.habituation_a = 5.f;
  int case_no = 0;
  for (const Options& o : {Options::classic(), o2, o3}) {
    ++case_no;
    const Result r = run(f, o);
    const std::string what = "options case " + std::to_string(case_no);
    expect_maps_sane(r, f.w, f.h, what);
    ASSERT_EQ(state(r, Channel::kMotion), ChannelState::kComputed) << what;
    ASSERT_EQ(state(r, Channel::kDepth), ChannelState::kComputed) << what;
    ASSERT_EQ(state(r, Channel::kHabituation), ChannelState::kComputed) << what;
    const double dpp = o.degrees_per_pixel > 0 ? o.degrees_per_pixel : o.view_angle / f.w;
    double zmin = INFINITY, zmax = -INFINITY;
    for (float z : f.depth)
      if (std::isfinite(z)) zmin = std::min(zmin, double(z)), zmax = std::max(zmax, double(z));
    int bad_m = 0, bad_d = 0, bad_h = 0;
    for (int y = 0; y < f.h; ++y)
      for (int x = 0; x < f.w; ++x) {
        const size_t i = f.idx(x, y);
        const double v = std::hypot(double(f.motion[i].x), double(f.motion[i].y)) * dpp * o.fps;
        if (std::abs(v - o.stationary) > 1e-3 * o.stationary) {
          const double em = motion_ref(v, o);
          if (std::abs(ch(r, Channel::kMotion).at(x, y) - em) > 1e-5) {
            if (++bad_m <= 5)
              ADD_FAILURE() << what << " motion at (" << x << ", " << y << "): v " << v
                            << " deg/s, engine " << ch(r, Channel::kMotion).at(x, y)
                            << ", expected " << em;
          }
        }
        const float z = f.depth[i];
        double ed = 0;
        if (std::isfinite(z))
          ed = depth_ref(o.depth_unit > 0 ? z / o.depth_unit : (z - zmin) / (zmax - zmin), o);
        if (std::abs(ch(r, Channel::kDepth).at(x, y) - ed) > 1e-5) {
          if (++bad_d <= 5)
            ADD_FAILURE() << what << " depth at (" << x << ", " << y << "): z " << z << ", engine "
                          << ch(r, Channel::kDepth).at(x, y) << ", expected " << ed;
        }
        const uint32_t id = f.ids[i];
        const double eh = id == 0 ? 0.0 : habituation_ref(f.times[id - 1], o);
        if (std::abs(ch(r, Channel::kHabituation).at(x, y) - eh) > 1e-5) {
          if (++bad_h <= 5)
            ADD_FAILURE() << what << " habituation at (" << x << ", " << y << "): id " << id
                          << ", engine " << ch(r, Channel::kHabituation).at(x, y) << ", expected "
                          << eh;
        }
      }
    EXPECT_EQ(bad_m + bad_d + bad_h, 0) << what;
    // Background gives 0 in every model channel.
    EXPECT_EQ(ch(r, Channel::kDepth).at(0, 0), 0.f) << what;
    EXPECT_EQ(ch(r, Channel::kHabituation).at(0, 0), 0.f) << what;
    EXPECT_EQ(ch(r, Channel::kMotion).at(0, 0), 0.f) << what;
  }
  // The stationary threshold with the defaults (0.75 deg/px * 24 fps = 18 deg/s per px/frame).
  const Result r = run(f);
  EXPECT_EQ(ch(r, Channel::kMotion).at(10, 3), 0.f);
  EXPECT_NEAR(ch(r, Channel::kMotion).at(11, 3), motion_ref(0.0087 * 0.75 * 24, Options::classic()), 1e-5);
  EXPECT_GT(ch(r, Channel::kMotion).at(11, 3), 0.99f);
  EXPECT_NEAR(ch(r, Channel::kMotion).at(12, 3), motion_ref(0.0087 * 0.75 * 24, Options::classic()), 1e-5);
  EXPECT_EQ(ch(r, Channel::kMotion).at(f.w / 2, f.h / 2), 0.f);  // motion exactly 0
  // Nearest visible pixel has D = 0 -> 1; farthest D = 1.
  EXPECT_NEAR(ch(r, Channel::kDepth).at(f.w / 10, 0), 1.f, 1e-6);
  EXPECT_NEAR(ch(r, Channel::kDepth).at(f.w - 1, f.h - 1), depth_ref(1.0, Options::classic()), 1e-5);
}

// Habituation curve: 50 % at A_H h sqrt(2 ln 2): 188.4 s with the printed constants, ~6 s with
// h = 0.255.
TEST(SaliencyEngine, HabituationHalfLife) {
  const Options d = Options::classic();
  const double t50 = 20.0 * 8.0 * std::sqrt(2.0 * std::log(2.0));  // 188.386
  EXPECT_NEAR(habituation_saliency(float(t50), d), 0.5f, 1e-5);
  EXPECT_NEAR(habituation_saliency(188.4f, d), 0.5f, 1e-4);
  EXPECT_GT(habituation_saliency(150.f, d), 0.5f);
  EXPECT_LT(habituation_saliency(230.f, d), 0.5f);
  EXPECT_GT(habituation_saliency(6.f, d), 0.99f);  // the printed constants barely habituate in 6 s
  Options fast = Options::classic();
  fast.habituation_h = 0.255f;
  const double t50f = 20.0 * 0.255 * std::sqrt(2.0 * std::log(2.0));  // 6.005
  EXPECT_NEAR(t50f, 6.0, 0.01);
  EXPECT_NEAR(habituation_saliency(float(t50f), fast), 0.5f, 1e-5);
  EXPECT_NEAR(habituation_saliency(6.f, fast), 0.5f, 2e-3);
  EXPECT_GT(habituation_saliency(5.f, fast), 0.5f);
  EXPECT_LT(habituation_saliency(7.f, fast), 0.5f);
  // Monotone non-increasing.
  float prev = 2.f;
  for (float t = 0.f; t < 400.f; t += 0.5f) {
    const float s = habituation_saliency(t, d);
    EXPECT_LE(s, prev) << t;
    prev = s;
  }
}

// Still frames skip motion and habituation, weight-0 channels are skipped, missing buffers give
// kNoInput, and the composite is the weighted mean of the computed channels.
TEST(SaliencyEngine, ChannelStatesAndWeightedComposite) {
  Frame f = structured(64, 64);
  add_model_buffers(f);
  auto expect_weighted_mean = [](const Result& r, const Options& o, const std::string& what) {
    int bad = 0;
    for (int y = 0; y < r.maps.height; ++y)
      for (int x = 0; x < r.maps.width; ++x) {
        double num = 0, den = 0;
        for (int c = 0; c < kChannelCount; ++c)
          if (r.stats.state[c] == ChannelState::kComputed) {
            num += double(o.weights[c]) * r.maps.channel[c].at(x, y);
            den += o.weights[c];
          }
        const double expected = num / den;
        if (std::abs(r.maps.composite.at(x, y) - expected) > 1e-5 && ++bad <= 5)
          ADD_FAILURE() << what << ": composite at (" << x << ", " << y << ") "
                        << r.maps.composite.at(x, y) << ", weighted mean " << expected;
      }
    EXPECT_EQ(bad, 0) << what;
  };

  // Still frame: motion and habituation skipped.
  f.still = true;
  const Result still = run(f);
  expect_maps_sane(still, 64, 64, "still");
  EXPECT_EQ(state(still, Channel::kMotion), ChannelState::kStill);
  EXPECT_EQ(state(still, Channel::kHabituation), ChannelState::kStill);
  EXPECT_TRUE(ch(still, Channel::kMotion).empty());
  EXPECT_TRUE(ch(still, Channel::kHabituation).empty());
  for (Channel c : {Channel::kRG, Channel::kBY, Channel::kLuminance, Channel::kEdges, Channel::kDepth})
    EXPECT_EQ(state(still, c), ChannelState::kComputed) << kChannelNames[int(c)];
  expect_weighted_mean(still, Options::classic(), "still, equal weights");

  // Moving frame with unequal weights and edges switched off.
  f.still = false;
  Options o = Options::classic();
  o.weights = {2.f, 1.f, 0.5f, 0.f, 0.f, 1.5f, 1.f, 3.f, 0.f};
  const Result moving = run(f, o);
  expect_maps_sane(moving, 64, 64, "weighted");
  EXPECT_EQ(state(moving, Channel::kEdges), ChannelState::kZeroWeight);
  EXPECT_TRUE(ch(moving, Channel::kEdges).empty());
  for (Channel c : {Channel::kRG, Channel::kBY, Channel::kLuminance, Channel::kMotion,
                    Channel::kDepth, Channel::kHabituation})
    EXPECT_EQ(state(moving, c), ChannelState::kComputed) << kChannelNames[int(c)];
  expect_weighted_mean(moving, o, "weighted, edges off");
  // Three pixels spelled out.
  for (auto [x, y] : {std::pair{14, 18}, std::pair{45, 37}, std::pair{3, 3}}) {
    double num = 0;
    for (Channel c : {Channel::kRG, Channel::kBY, Channel::kLuminance, Channel::kMotion,
                      Channel::kDepth, Channel::kHabituation})
      num += double(o.weights[int(c)]) * ch(moving, c).at(x, y);
    EXPECT_NEAR(moving.maps.composite.at(x, y), num / 9.0, 1e-5) << x << ", " << y;
  }
  // Skipping a channel does not change the others.
  const ImageF& d_still = ch(still, Channel::kDepth);
  const ImageF& d_moving = ch(moving, Channel::kDepth);
  ASSERT_EQ(d_still.size(), d_moving.size());
  for (size_t i = 0; i < d_still.size(); ++i) ASSERT_NEAR(d_still.pixels[i], d_moving.pixels[i], 1e-6);

  // Only rgb: the model channels have no input.
  const Frame plain = structured(64, 64);
  const Result pr = run(plain);
  expect_maps_sane(pr, 64, 64, "rgb only");
  EXPECT_EQ(state(pr, Channel::kMotion), ChannelState::kNoInput);
  EXPECT_EQ(state(pr, Channel::kDepth), ChannelState::kNoInput);
  EXPECT_EQ(state(pr, Channel::kHabituation), ChannelState::kNoInput);
  EXPECT_TRUE(ch(pr, Channel::kDepth).empty());
  expect_weighted_mean(pr, Options::classic(), "rgb only");
}

// Itti's N(.): a map with one peak keeps most of its weight, one with sixteen equal peaks
// loses nearly all of it ((1 - m)^2 with m, the other maxima's mean over the top one, near 1);
// the composite is then the weighted mean with each weight times its factor.
TEST(SaliencyEngine, IttiNormalizationKeepsOnePeakAndDampsMany) {
  const int W = 256, H = 256;
  Frame one(W, H, vec3(0.2f)), many(W, H, vec3(0.2f));
  const auto square = [](Frame& f, int x0, int y0) {
    for (int y = y0; y < y0 + 12; ++y)
      for (int x = x0; x < x0 + 12; ++x) f.px(x, y) = vec3(1.f);
  };
  square(one, 120, 120);
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i) square(many, 26 + 64 * i, 26 + 64 * j);
  Options o = Options::classic();
  o.normalization = Normalization::kItti;
  const Result r1 = run(one, o), r16 = run(many, o);
  const int lum = int(Channel::kLuminance);
  EXPECT_GT(r1.stats.factor[lum], 0.5f);
  EXPECT_LT(r16.stats.factor[lum], 0.05f);
  for (const Result* r : {&r1, &r16}) {
    int bad = 0;
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        double num = 0, den = 0;
        for (int c = 0; c < kChannelCount; ++c)
          if (r->stats.state[c] == ChannelState::kComputed) {
            EXPECT_GE(r->stats.factor[c], 0.f);
            EXPECT_LE(r->stats.factor[c], 1.f);
            num += double(r->stats.factor[c]) * r->maps.channel[c].at(x, y);
            den += 1.0;
          }
        if (std::abs(r->maps.composite.at(x, y) - num / den) > 1e-5) ++bad;
      }
    EXPECT_EQ(bad, 0);
  }
  // kMax leaves every factor at 1.
  const Result plain = run(many);
  for (int c = 0; c < kChannelCount; ++c)
    if (plain.stats.state[c] == ChannelState::kComputed) EXPECT_EQ(plain.stats.factor[c], 1.f);
}

// kModulate: the image-space weighted mean times the model-space one, at every pixel; with no
// model-space input it is the image-space mean alone.
TEST(SaliencyEngine, ModulateMultipliesImageAndModelMeans) {
  Frame f = structured(64, 64);
  add_model_buffers(f);
  f.still = false;
  Options o = Options::classic();
  o.combination = Combination::kModulate;
  o.weights = {2.f, 1.f, 0.5f, 1.f, 0.f, 1.5f, 1.f, 3.f, 0.f};
  const Result r = run(f, o);
  expect_maps_sane(r, 64, 64, "modulate");
  int bad = 0;
  double largest = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      double img = 0, img_w = 0, model = 0, model_w = 0;
      for (int c = 0; c < kChannelCount; ++c) {
        if (r.stats.state[c] != ChannelState::kComputed) continue;
        const double v = r.maps.channel[c].at(x, y);
        if (is_image_space(Channel(c))) {
          img += o.weights[c] * v;
          img_w += o.weights[c];
        } else {
          model += o.weights[c] * v;
          model_w += o.weights[c];
        }
      }
      ASSERT_GT(model_w, 0.0);
      const double expected = img / img_w * (model / model_w);
      largest = std::max(largest, expected);
      if (std::abs(r.maps.composite.at(x, y) - expected) > 1e-5) ++bad;
    }
  EXPECT_EQ(bad, 0);
  EXPECT_GT(largest, 0.05);  // the check above is not on a map of zeros
  const Frame plain = structured(64, 64);
  const Result modulated = run(plain, o);
  Options mean_weights = o;
  mean_weights.combination = Combination::kMean;
  const Result same = run(plain, mean_weights);
  ASSERT_EQ(modulated.maps.composite.size(), same.maps.composite.size());
  for (size_t i = 0; i < same.maps.composite.size(); ++i)
    ASSERT_NEAR(modulated.maps.composite.pixels[i], same.maps.composite.pixels[i], 1e-6);
}

// Odd and tiny sizes: finite maps of the right size, a pyramid of floor(log2(min(w, h))) + 1
// levels (at most 9), the pairs that fit, and kImageTooSmall where no pair or no level 1 exists.
// Skipping changes nothing beyond float rounding: the map of a still frame (motion and
// habituation not computed) equals the map computed with everything on and those channels'
// weights set to 0; and a channel left out by weight 0 leaves the same composite as computing
// all and re-weighting by hand.
TEST(SaliencyEngine, SkippedChannelsGiveTheMapOfZeroWeights) {
  Frame f = structured(96, 80);
  add_model_buffers(f);
  f.still = true;
  const Result skipped = run(f);
  ASSERT_EQ(state(skipped, Channel::kMotion), ChannelState::kStill);
  f.still = false;
  Options zero = Options::classic();
  zero.weights[int(Channel::kMotion)] = 0.f;
  zero.weights[int(Channel::kHabituation)] = 0.f;
  const Result weighted = run(f, zero);
  ASSERT_EQ(state(weighted, Channel::kMotion), ChannelState::kZeroWeight);
  ASSERT_EQ(skipped.maps.composite.size(), weighted.maps.composite.size());
  for (size_t i = 0; i < skipped.maps.composite.size(); ++i)
    ASSERT_NEAR(skipped.maps.composite.pixels[i], weighted.maps.composite.pixels[i], 1e-6) << i;

  // Everything computed, then the edges' weight set to 0 by hand from the channel maps.
  const Result all = run(f);
  Options no_edges = Options::classic();
  no_edges.weights[int(Channel::kEdges)] = 0.f;
  const Result without = run(f, no_edges);
  EXPECT_TRUE(ch(without, Channel::kEdges).empty());
  for (size_t i = 0; i < all.maps.composite.size(); i += 7) {
    double num = 0;
    int n = 0;
    for (int c = 0; c < kChannelCount; ++c)
      if (c != int(Channel::kEdges) && all.stats.state[c] == ChannelState::kComputed) {
        num += all.maps.channel[c].pixels[i];
        ++n;
      }
    ASSERT_NEAR(without.maps.composite.pixels[i], num / n, 1e-5) << i;
  }
}

TEST(SaliencyEngine, OddSizesAndTinyImages) {
  const std::pair<int, int> sizes[] = {{37, 23}, {1, 1}, {3, 200}, {200, 3}, {17, 17}, {16, 16},
                                       {2, 2},   {33, 65}, {255, 129}, {5, 1}};
  for (auto [w, h] : sizes) {
    for (bool full : {false, true}) {
      Frame f(w, h);
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
          f.px(x, y) = vec3(float((x * 7 + y * 3) % 11) / 10.f, float((x + 2 * y) % 5) / 4.f,
                            float((x * y) % 3) / 2.f);
      if (full) add_model_buffers(f);
      const std::string what = std::to_string(w) + "x" + std::to_string(h) + (full ? " full" : "");
      Result r;
      ASSERT_NO_THROW(r = run(f)) << what;
      expect_maps_sane(r, w, h, what);
      const int levels = std::min(9, int(std::floor(std::log2(double(std::min(w, h))))) + 1);
      int pairs = 0;
      for (const auto& p : kPairs) pairs += p[1] < levels;
      EXPECT_EQ(r.stats.pyramid_levels, levels) << what;
      EXPECT_EQ(r.stats.pairs_used, pairs) << what;
      const ChannelState cs = pairs > 0 ? ChannelState::kComputed : ChannelState::kImageTooSmall;
      EXPECT_EQ(state(r, Channel::kRG), cs) << what;
      EXPECT_EQ(state(r, Channel::kBY), cs) << what;
      EXPECT_EQ(state(r, Channel::kLuminance), cs) << what;
      EXPECT_EQ(state(r, Channel::kEdges),
                levels >= 2 ? ChannelState::kComputed : ChannelState::kImageTooSmall)
          << what;
      if (full) {
        EXPECT_EQ(state(r, Channel::kMotion), ChannelState::kComputed) << what;
        EXPECT_EQ(state(r, Channel::kDepth), ChannelState::kComputed) << what;
        EXPECT_EQ(state(r, Channel::kHabituation), ChannelState::kComputed) << what;
      }
    }
  }
  // 16x16 in particular: no pair, composite still finite and made of the edges channel.
  const Frame f = structured(16, 16);
  const Result r = run(f);
  EXPECT_EQ(r.stats.pyramid_levels, 5);
  EXPECT_EQ(r.stats.pairs_used, 0);
  EXPECT_EQ(state(r, Channel::kRG), ChannelState::kImageTooSmall);
  EXPECT_TRUE(ch(r, Channel::kRG).empty());
  ASSERT_EQ(state(r, Channel::kEdges), ChannelState::kComputed);
  for (size_t i = 0; i < r.maps.composite.size(); ++i)
    ASSERT_NEAR(r.maps.composite.pixels[i], ch(r, Channel::kEdges).pixels[i], 1e-6) << i;
}

// One engine reused over changing sizes and options gives the same maps as a fresh engine (its
// scratch buffers carry no state between calls).
TEST(SaliencyEngine, ReuseAcrossSizes) {
  Engine shared;
  for (auto [w, h] : {std::pair{64, 64}, std::pair{37, 23}, std::pair{128, 96}, std::pair{64, 64}}) {
    Frame f = structured(w, h);
    add_model_buffers(f);
    Maps a;
    Stats sa;
    shared.compute(f.input(), Options::classic(), &a, &sa);
    const Result b = run(f);
    ASSERT_EQ(a.composite.size(), b.maps.composite.size());
    for (size_t i = 0; i < a.composite.size(); ++i)
      ASSERT_NEAR(a.composite.pixels[i], b.maps.composite.pixels[i], 1e-6) << w << "x" << h;
    EXPECT_EQ(sa.pyramid_levels, b.stats.pyramid_levels);
  }
}

// NaN and inf inputs are sanitised as documented (colour NaN -> 0, inf clamped by the tone map,
// depth NaN -> background, motion NaN/inf -> 0) and counted.
TEST(SaliencyEngine, NonFiniteInputsAreSanitisedAndCounted) {
  Frame f = structured(64, 64);
  add_model_buffers(f);
  // Colour: one bad component per pixel, so that per-pixel and per-value counts agree; a NaN
  // pixel's other components are 0, so that "NaN -> 0" means the same per value and per pixel.
  f.px(5, 5) = vec3(kNaN, 0.f, 0.f);
  f.px(10, 20).y = kInf;
  f.px(30, 40).z = -kInf;
  f.px(50, 50) = vec3(0.f, 0.f, kNaN);
  // Depth NaN on four foreground pixels (no other non-finite depth except the +inf background).
  for (auto [x, y] : {std::pair{20, 20}, std::pair{21, 20}, std::pair{40, 10}, std::pair{60, 60}})
    f.depth[f.idx(x, y)] = kNaN;
  // Motion: one bad component per pixel, the other 0 (so "-> 0" means the same per component
  // and per vector).
  f.motion[f.idx(30, 30)] = vec2(kNaN, 0.f);
  f.motion[f.idx(31, 30)] = vec2(0.f, kInf);
  f.motion[f.idx(32, 30)] = vec2(-kInf, 0.f);

  const Result r = run(f);
  expect_maps_sane(r, 64, 64, "non-finite");
  EXPECT_EQ(r.stats.nonfinite_rgb, 4u);
  EXPECT_EQ(r.stats.nonfinite_motion, 3u);

  // Image space equals the hand computation on the sanitised picture (tonemap_ref maps NaN to
  // 0 and clamps +-inf).
  const RefCS ref = ref_centre_surround(f, 1.0, Opponency::kItti);
  expect_raw_matches(r, Channel::kRG, ref.rg, 64, Options::classic().noise_floor, "non-finite rgb");
  expect_raw_matches(r, Channel::kBY, ref.by, 64, Options::classic().noise_floor, "non-finite rgb");
  expect_raw_matches(r, Channel::kLuminance, ref.lum, 64, Options::classic().noise_floor, "non-finite rgb");

  // Depth: NaN pixels are background (0), the range comes from the finite pixels.
  double zmin = INFINITY, zmax = -INFINITY;
  for (float z : f.depth)
    if (std::isfinite(z)) zmin = std::min(zmin, double(z)), zmax = std::max(zmax, double(z));
  const Options o = Options::classic();
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const float z = f.depth[f.idx(x, y)];
      const double e = std::isfinite(z) ? depth_ref((z - zmin) / (zmax - zmin), o) : 0.0;
      ASSERT_NEAR(ch(r, Channel::kDepth).at(x, y), e, 1e-5) << "depth at " << x << ", " << y;
    }
  // Motion: bad vectors count as 0 (stationary -> 0).
  EXPECT_EQ(ch(r, Channel::kMotion).at(30, 30), 0.f);
  EXPECT_EQ(ch(r, Channel::kMotion).at(31, 30), 0.f);
  EXPECT_EQ(ch(r, Channel::kMotion).at(32, 30), 0.f);

  // Depth NaN count, on a frame whose other depths are all finite.
  Frame g(32, 32, vec3(0.3f));
  g.depth.assign(32 * 32, 5.f);
  for (int x = 0; x < 32; ++x) g.depth[g.idx(x, 3)] = 5.f + 0.1f * x;
  g.depth[g.idx(1, 1)] = kNaN;
  g.depth[g.idx(2, 9)] = kNaN;
  g.depth[g.idx(30, 30)] = kNaN;
  const Result rg = run(g);
  expect_maps_sane(rg, 32, 32, "depth NaN");
  EXPECT_EQ(rg.stats.nonfinite_depth, 3u);
  EXPECT_EQ(rg.stats.nonfinite_rgb, 0u);
  EXPECT_EQ(ch(rg, Channel::kDepth).at(1, 1), 0.f);
  EXPECT_FLOAT_EQ(ch(rg, Channel::kDepth).at(0, 0), 1.f);  // z = z_min
}

// validate() and compute() reject out-of-range options and wrongly sized buffers.
TEST(SaliencyEngine, ValidationRejectsBadOptionsAndBuffers) {
  EXPECT_NO_THROW(validate(Options::classic()));
  {
    Options o = Options::classic();
    o.weights = {0, 0, 0, 0, 0, 0, 0, 1, 0};
    EXPECT_NO_THROW(validate(o));
    o.degrees_per_pixel = 0.05f;
    o.depth_unit = 2.f;
    EXPECT_NO_THROW(validate(o));
  }
  struct Bad {
    const char* name;
    void (*mutate)(Options&);
  };
  const Bad bad[] = {
      {"negative weight", [](Options& o) { o.weights[2] = -1.f; }},
      {"NaN weight", [](Options& o) { o.weights[0] = kNaN; }},
      {"all weights zero", [](Options& o) { o.weights.fill(0.f); }},
      {"NaN exposure", [](Options& o) { o.exposure = kNaN; }},
      {"zero exposure", [](Options& o) { o.exposure = 0.f; }},
      {"negative exposure", [](Options& o) { o.exposure = -1.f; }},
      {"negative noise_floor", [](Options& o) { o.noise_floor = -0.1f; }},
      {"NaN noise_floor", [](Options& o) { o.noise_floor = kNaN; }},
      {"zero motion_a", [](Options& o) { o.motion_a = 0.f; }},
      {"negative motion_a", [](Options& o) { o.motion_a = -20.f; }},
      {"zero motion_m", [](Options& o) { o.motion_m = 0.f; }},
      {"zero depth_a", [](Options& o) { o.depth_a = 0.f; }},
      {"negative depth_d", [](Options& o) { o.depth_d = -0.6f; }},
      {"zero habituation_h", [](Options& o) { o.habituation_h = 0.f; }},
      {"negative habituation_a", [](Options& o) { o.habituation_a = -1.f; }},
      {"zero fps", [](Options& o) { o.fps = 0.f; }},
      {"NaN fps", [](Options& o) { o.fps = kNaN; }},
      {"NaN view_angle", [](Options& o) { o.view_angle = kNaN; }},
      {"NaN degrees_per_pixel", [](Options& o) { o.degrees_per_pixel = kNaN; }},
      {"NaN stationary", [](Options& o) { o.stationary = kNaN; }},
      {"NaN depth_unit", [](Options& o) { o.depth_unit = kNaN; }},
      {"NaN habituation_h", [](Options& o) { o.habituation_h = kNaN; }},
  };
  for (const Bad& b : bad) {
    Options o = Options::classic();
    b.mutate(o);
    EXPECT_THROW(validate(o), std::invalid_argument) << b.name;
  }

  // compute() validates too.
  const Frame ok = structured(32, 32);
  {
    Options o = Options::classic();
    o.motion_a = -1.f;
    Engine e;
    Maps m;
    EXPECT_THROW(e.compute(ok.input(), o, &m), std::invalid_argument);
  }
  // Wrongly sized buffers.
  const int W = 32, H = 32;
  const size_t n = size_t(W) * H;
  const std::vector<vec3> rgb_short(n - 1, vec3(0.3f)), rgb_ok(n, vec3(0.3f));
  const std::vector<float> depth_long(n + 1, 1.f);
  const std::vector<vec2> motion_short(n / 2, vec2(0.f));
  const std::vector<uint32_t> ids_short(n - 3, 1u);
  const std::vector<float> times = {1.f};
  auto base = [&] {
    Input in;
    in.width = W;
    in.height = H;
    in.rgb = rgb_ok;
    return in;
  };
  Engine e;
  Maps m;
  {
    Input in = base();
    in.rgb = rgb_short;
    EXPECT_THROW(e.compute(in, Options::classic(), &m), std::invalid_argument) << "rgb";
  }
  {
    Input in = base();
    in.depth = depth_long;
    EXPECT_THROW(e.compute(in, Options::classic(), &m), std::invalid_argument) << "depth";
  }
  {
    Input in = base();
    in.motion = motion_short;
    EXPECT_THROW(e.compute(in, Options::classic(), &m), std::invalid_argument) << "motion";
  }
  {
    Input in = base();
    in.object_id = ids_short;
    in.screen_time = times;
    EXPECT_THROW(e.compute(in, Options::classic(), &m), std::invalid_argument) << "object_id";
  }
  // And the engine still works after the rejections.
  {
    Input in = base();
    Stats s;
    EXPECT_NO_THROW(e.compute(in, Options::classic(), &m, &s));
    EXPECT_EQ(m.composite.size(), n);
  }
}

}  // namespace
}  // namespace sel::saliency
