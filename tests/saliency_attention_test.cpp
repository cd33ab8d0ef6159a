// The attention model (issue 17): its stages against closed forms, and the whole map on
// synthetic scenes whose answer is known (a colour or brightness pop-out, a flat picture, a
// camera pan against an object moving on its own). How well it predicts human fixations is
// measured on OSIE by the fixation report (docs/usage.md, "Against human fixations").
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include "saliency/attention.h"
#include "saliency/saliency.h"

namespace sel::saliency {
namespace {

struct Picture {
  int w, h;
  std::vector<vec3> rgb;
  Picture(int w_, int h_, vec3 c) : w(w_), h(h_), rgb(size_t(w_) * size_t(h_), c) {}
  void disc(float cx, float cy, float r, vec3 c) {
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        if (std::hypot(x + 0.5f - cx, y + 0.5f - cy) < r) rgb[size_t(y) * size_t(w) + size_t(x)] = c;
  }
  Input input() const {
    Input in;
    in.width = w;
    in.height = h;
    in.rgb = rgb;
    in.still = true;
    return in;
  }
};

// Linear value whose sRGB display value is v.
float linear_of(float v) {
  return v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f);
}

struct Peak {
  int x, y;
  float value;
};
Peak argmax(const ImageF& m) {
  const auto it = std::max_element(m.pixels.begin(), m.pixels.end());
  const int i = int(it - m.pixels.begin());
  return {i % m.width, i / m.width, *it};
}

float mean_in_disc(const ImageF& m, float cx, float cy, float r) {
  double s = 0;
  int n = 0;
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x)
      if (std::hypot(x + 0.5f - cx, y + 0.5f - cy) < r) {
        s += m.at(x, y);
        ++n;
      }
  return float(s / n);
}

TEST(Attention, DefaultsAreTheAttentionModelAndClassicKeepsThePapers) {
  const Options a;
  EXPECT_EQ(a.model, Model::kAttention);
  EXPECT_GT(a.weights[size_t(Channel::kSpectral)], 0.f);
  EXPECT_GT(a.weights[size_t(Channel::kCentre)], 0.f);
  const Options c = Options::classic();
  EXPECT_EQ(c.model, Model::kClassic);
  for (int i = 0; i < kChannelCount; ++i) {
    const bool extra = Channel(i) == Channel::kSpectral || Channel(i) == Channel::kCentre;
    EXPECT_EQ(c.weights[size_t(i)], extra ? 0.f : 1.f) << kChannelNames[size_t(i)];
  }
  EXPECT_EQ(c.habituation_h, 8.f);
}

TEST(Attention, HabituationDefaultHalvesAfterSixSeconds) {
  // The paper's text: about 50 % after 6 s (150 frames at 24 fps).
  EXPECT_NEAR(habituation_saliency(6.f, Options{}), 0.5f, 0.01f);
  EXPECT_GT(habituation_saliency(3.f, Options{}), 0.8f);
  EXPECT_LT(habituation_saliency(12.f, Options{}), 0.1f);
}

TEST(Attention, GaussianBlurMatchesTheKernelAndKeepsTheMass) {
  const int w = 61, h = 41;
  std::vector<float> m(size_t(w) * h, 0.f), out(m.size());
  m[size_t(20) * w + 30] = 1.f;
  attention::Scratch s;
  const float sigma = 2.5f;
  attention::gaussian_blur(m.data(), w, h, sigma, out.data(), &s);
  // Far from the borders: the separable normalised Gaussian, exp(-r^2 / 2 sigma^2) / sum.
  double norm1 = 0;
  for (int i = -8; i <= 8; ++i) norm1 += std::exp(-0.5 * i * i / (sigma * sigma));
  for (auto [dx, dy] : {std::pair{0, 0}, {3, 0}, {-2, 4}, {5, -5}}) {
    const double expect =
        std::exp(-0.5 * (dx * dx + dy * dy) / (sigma * sigma)) / (norm1 * norm1);
    EXPECT_NEAR(out[size_t(20 + dy) * w + size_t(30 + dx)], expect, 1e-6) << dx << "," << dy;
  }
  EXPECT_NEAR(std::accumulate(out.begin(), out.end(), 0.0), 1.0, 1e-5);
  // At a border the reflection keeps the mass in the image.
  std::fill(m.begin(), m.end(), 0.f);
  m[0] = 1.f;
  attention::gaussian_blur(m.data(), w, h, sigma, out.data(), &s);
  EXPECT_NEAR(std::accumulate(out.begin(), out.end(), 0.0), 1.0, 1e-5);
}

TEST(Attention, AreaResamplingAveragesWhatEachPixelCovers) {
  const int w = 6, h = 3;
  std::vector<float> m(size_t(w) * h);
  std::iota(m.begin(), m.end(), 0.f);
  std::vector<float> out(4);
  attention::Scratch s;
  attention::resample_area(m.data(), w, h, out.data(), 4, 1, &s);
  // Columns of width 1.5: column means 6, 7, 8, 9, 10, 11; output column 0 covers column 0
  // and half of column 1: (6 + 0.5 * 7) / 1.5.
  EXPECT_NEAR(out[0], (6.f + 0.5f * 7.f) / 1.5f, 1e-5);
  EXPECT_NEAR(out[1], (0.5f * 7.f + 8.f) / 1.5f, 1e-5);
  EXPECT_NEAR(out[3], (0.5f * 10.f + 11.f) / 1.5f, 1e-5);
}

TEST(Attention, CompetitionKeepsOnePeakAndSilencesAMapActiveEverywhere) {
  const int w = 96, h = 72;
  attention::Scratch s;
  std::vector<float> one(size_t(w) * h, 0.f), many(size_t(w) * h, 0.f);
  auto blob = [&](std::vector<float>& m, int cx, int cy, float v) {
    for (int y = cy - 2; y <= cy + 2; ++y)
      for (int x = cx - 2; x <= cx + 2; ++x) m[size_t(y) * w + size_t(x)] = v;
  };
  blob(one, 30, 30, 1.f);
  for (int y = 6; y < h - 6; y += 12)
    for (int x = 6; x < w - 6; x += 12) blob(many, x, y, 1.f);
  EXPECT_EQ(attention::compete(one.data(), w, h, 3, 0.02f, &s), 1.f);
  attention::compete(many.data(), w, h, 3, 0.02f, &s);
  const float peak_one = *std::max_element(one.begin(), one.end());
  const float peak_many = *std::max_element(many.begin(), many.end());
  EXPECT_GT(peak_one, 0.9f);
  EXPECT_LT(peak_many, 0.7f * peak_one);  // measured 0.61 with 3 iterations
  // A map below the floor is divided by the floor, not stretched: noise stays noise.
  std::vector<float> noise(size_t(w) * h, 1e-6f);
  attention::compete(noise.data(), w, h, 0, 0.02f, &s);
  EXPECT_NEAR(noise[0], 5e-5f, 1e-7f);
}

TEST(Attention, SpectralResidualIsZeroOnAFlatPictureAndPeaksOnAnOddOneOut) {
  const int w = 128, h = 96;
  attention::Scratch s;
  std::vector<float> flat(size_t(w) * h, 0.4f), out(size_t(32) * 24);
  attention::spectral_residual(flat.data(), w, h, out.data(), 32, 24, &s);
  for (float v : out) EXPECT_EQ(v, 0.f);
  std::vector<float> spot = flat;
  for (int y = 60; y < 70; ++y)
    for (int x = 90; x < 100; ++x) spot[size_t(y) * w + size_t(x)] = 0.9f;
  attention::spectral_residual(spot.data(), w, h, out.data(), 32, 24, &s);
  const int i = int(std::max_element(out.begin(), out.end()) - out.begin());
  EXPECT_NEAR(i % 32, 23.75, 2.0);  // the spot's centre, 95 / 4
  EXPECT_NEAR(i / 32, 16.25, 2.0);  // 65 / 4
  EXPECT_FLOAT_EQ(*std::max_element(out.begin(), out.end()), 1.f);
}

// A red disc among grey of the same luminance, away from the centre: only colour singles it
// out, and it must beat the centre prior.
TEST(Attention, RedAmongGreyOfEqualLuminancePopsOut) {
  const int w = 256, h = 192;
  const float grey = 0.5f;
  // Display red r with 0.64 r + 0.32 g = grey, g = 0.25: r = (0.5 - 0.08) / 0.64.
  const float r = (grey - 0.32f * 0.25f - 0.04f * grey) / 0.64f;
  Picture p(w, h, vec3(linear_of(grey)));
  const float cx = 0.25f * w, cy = 0.3f * h, rad = 10.f;
  p.disc(cx, cy, rad, vec3(linear_of(r), linear_of(0.25f), linear_of(grey)));
  Engine e;
  Maps maps;
  Stats st;
  e.compute(p.input(), Options{}, &maps, &st);
  const Peak pk = argmax(maps.composite);
  EXPECT_LT(std::hypot(pk.x + 0.5f - cx, pk.y + 0.5f - cy), 2.f * rad) << pk.x << "," << pk.y;
  EXPECT_GT(mean_in_disc(maps.composite, cx, cy, rad), 2.f * mean_in_disc(maps.composite, 0.75f * w, 0.7f * h, rad));
  // Luminance has (almost) nothing: the disc is equiluminant.
  EXPECT_LT(st.raw_max[size_t(Channel::kLuminance)], st.raw_max[size_t(Channel::kRG)]);
}

TEST(Attention, ABrightSquareOnGreyHoldsTheMaximum) {
  const int w = 240, h = 180;
  Picture p(w, h, vec3(0.18f));
  for (int y = 130; y < 150; ++y)
    for (int x = 170; x < 190; ++x) p.rgb[size_t(y) * w + size_t(x)] = vec3(1.f);
  Engine e;
  Maps maps;
  e.compute(p.input(), Options{}, &maps);
  const Peak pk = argmax(maps.composite);
  EXPECT_GE(pk.x, 160);
  EXPECT_LT(pk.x, 200);
  EXPECT_GE(pk.y, 120);
  EXPECT_LT(pk.y, 160);
  EXPECT_GT(pk.value, 0.95f);  // 1 on the working grid, a little less between its samples
}

TEST(Attention, AFlatPictureGivesTheCentrePriorAlone) {
  const int w = 160, h = 120;
  Picture p(w, h, vec3(0.3f));
  Engine e;
  Maps maps;
  Stats st;
  e.compute(p.input(), Options{}, &maps, &st);
  const Peak pk = argmax(maps.composite);
  EXPECT_NEAR(pk.x, w / 2, 8);
  EXPECT_NEAR(pk.y, h / 2, 8);
  // Symmetric about the centre, and falling off towards the corners.
  EXPECT_NEAR(maps.composite.at(20, 60), maps.composite.at(139, 60), 0.02f);
  EXPECT_LT(maps.composite.at(0, 0), 0.3f * pk.value);
  for (Channel c : {Channel::kRG, Channel::kBY, Channel::kLuminance, Channel::kEdges})
    EXPECT_LT(*std::max_element(maps.channel[size_t(c)].pixels.begin(),
                                maps.channel[size_t(c)].pixels.end()),
              1e-3f)
        << kChannelNames[size_t(c)];
}

TEST(Attention, StaysInTheUnitRangeOnNoiseAndSkipsChannelMapsWhenAsked) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.f, 4.f);
  Picture p(173, 97, vec3(0.f));
  for (vec3& c : p.rgb) c = vec3(u(rng), u(rng), u(rng));
  Engine e;
  Maps maps;
  Options o;
  e.compute(p.input(), o, &maps);
  for (float v : maps.composite.pixels) {
    ASSERT_TRUE(std::isfinite(v));
    ASSERT_GE(v, 0.f);
    ASSERT_LE(v, 1.f);
  }
  for (Channel c : {Channel::kRG, Channel::kEdges, Channel::kSpectral, Channel::kCentre})
    EXPECT_EQ(maps.channel[size_t(c)].pixels.size(), p.rgb.size()) << kChannelNames[size_t(c)];
  const std::vector<float> with = maps.composite.pixels;
  o.channel_maps = false;
  Stats st;
  e.compute(p.input(), o, &maps, &st);
  EXPECT_EQ(maps.composite.pixels, with);  // the composite does not depend on the export
  EXPECT_EQ(st.state[size_t(Channel::kRG)], ChannelState::kComputed);
  EXPECT_TRUE(maps.channel[size_t(Channel::kRG)].pixels.empty());
}

// Motion against the surroundings: a pan moves everything alike, an object moves on its own.
TEST(Attention, ACameraPanIsNotSalientButAnObjectMovingOnItsOwnIs) {
  const int w = 192, h = 144;
  Picture p(w, h, vec3(0.3f));
  std::vector<vec2> pan(size_t(w) * h, vec2(3.f, 0.5f)), object(size_t(w) * h, vec2(0.f));
  const float cx = 150.f, cy = 100.f, rad = 10.f;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (std::hypot(x + 0.5f - cx, y + 0.5f - cy) < rad) object[size_t(y) * w + size_t(x)] = vec2(2.f, 0.f);
  Options o;
  o.weights = {0, 0, 0, 0, 0, 1, 0, 0, 0};  // motion alone
  Engine e;
  Maps a, b;
  Input in = p.input();
  in.still = false;
  in.motion = pan;
  e.compute(in, o, &a);
  const auto& ma = a.channel[size_t(Channel::kMotion)].pixels;
  EXPECT_LT(*std::max_element(ma.begin(), ma.end()), 1e-3f);
  in.motion = object;
  e.compute(in, o, &b);
  const ImageF& mb = b.channel[size_t(Channel::kMotion)];
  const Peak pk = argmax(mb);
  EXPECT_LT(std::hypot(pk.x + 0.5f - cx, pk.y + 0.5f - cy), 2.f * rad);
  EXPECT_LT(mb.at(20, 20), 0.05f * pk.value);
}

// Depth and habituation scale the image-space map: with them, each pixel is the map without
// them times its factor.
TEST(Attention, DepthAndHabituationMultiplyTheMap) {
  const int w = 128, h = 96;
  Picture p(w, h, vec3(0.2f));
  p.disc(40, 40, 12, vec3(0.9f, 0.2f, 0.1f));
  std::vector<float> depth(size_t(w) * h), screen_time = {0.f, 6.f};
  std::vector<uint32_t> ids(size_t(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      depth[size_t(y) * w + size_t(x)] = 1.f + 4.f * float(x) / float(w);
      ids[size_t(y) * w + size_t(x)] = y < h / 2 ? 1 : 2;
    }
  Options o;
  Engine e;
  Maps plain, scaled;
  Input in = p.input();
  e.compute(in, o, &plain);
  in.depth = depth;
  in.object_id = ids;
  in.screen_time = screen_time;
  in.still = false;
  std::vector<vec2> still_motion(size_t(w) * h, vec2(0.f));
  in.motion = still_motion;
  e.compute(in, o, &scaled);
  int checked = 0;
  // The depth factor from the paper's formula, written out here rather than read from the
  // engine: D over the visible range (z from 1 at x = 0 to 1 + 4 (w - 1) / w), then
  // S_D = exp(-(D / A_D)^2 / (2 d^2)).
  const double z_max = 1.0 + 4.0 * double(w - 1) / double(w);
  for (int y = 0; y < h; y += 7)
    for (int x = 0; x < w; x += 5) {
      const double D = (4.0 * double(x) / double(w)) / (z_max - 1.0);
      const double a = D / double(o.depth_a);
      const float d = float(std::exp(-a * a / (2.0 * double(o.depth_d) * double(o.depth_d))));
      EXPECT_NEAR(scaled.channel[size_t(Channel::kDepth)].at(x, y), d, 1e-5f) << x << "," << y;
      const float t = scaled.channel[size_t(Channel::kHabituation)].at(x, y);
      EXPECT_NEAR(t, y < h / 2 ? 1.f : habituation_saliency(6.f, o), 1e-6f);
      EXPECT_NEAR(scaled.composite.at(x, y), plain.composite.at(x, y) * d * t, 1e-5f)
          << x << "," << y;
      ++checked;
    }
  EXPECT_GT(checked, 200);
}

// The calibration: the map is (map / max)^gamma, so gamma 0.6 lifts every value below the
// peak as x^0.6 does (up to the upsampling from the working grid, bilinear between the grid's
// values), and leaves the peak at 1.
TEST(Attention, CalibrationRaisesTheMapToGamma) {
  const int w = 128, h = 96;
  Picture p(w, h, vec3(0.2f));
  p.disc(40, 40, 12, vec3(0.9f, 0.2f, 0.1f));
  p.disc(90, 60, 8, vec3(0.1f, 0.3f, 0.9f));
  Options linear;
  linear.calibration_gamma = 1.f;
  const Options fitted;  // the default model's 0.6
  ASSERT_FLOAT_EQ(fitted.calibration_gamma, 0.6f);
  Engine e;
  Maps a, b;
  e.compute(p.input(), linear, &a);
  e.compute(p.input(), fitted, &b);
  float peak_a = 0, peak_b = 0, worst = 0;
  int compared = 0;
  for (size_t i = 0; i < a.composite.pixels.size(); ++i) {
    peak_a = std::max(peak_a, a.composite.pixels[i]);
    peak_b = std::max(peak_b, b.composite.pixels[i]);
    const float x = a.composite.pixels[i];
    if (x < 0.05f || x > 0.95f) continue;
    // Between x and x^0.6: bilinear weights of a concave x^0.6 fall below it (Jensen), and
    // above x, as every grid value is above its own x.
    const float y = b.composite.pixels[i], lifted = std::pow(x, 0.6f);
    EXPECT_GT(y, x + 0.25f * (lifted - x)) << i;
    EXPECT_LE(y, lifted + 1e-4f) << i;
    worst = std::max(worst, lifted - y);
    ++compared;
  }
  std::printf("calibration: %d pixels, at most %.3f under x^0.6\n", compared, worst);
  // The working grid's peak is 1; upsampled, the nearest pixels lie just off it.
  EXPECT_NEAR(peak_a, 1.f, 0.02f);
  EXPECT_NEAR(peak_b, 1.f, 0.02f);
  EXPECT_GT(compared, 500);
}

// Object pooling: at 1 every pixel of an object carries the object's mean; at 0.5 it is halfway.
TEST(Attention, ObjectPoolingDrawsEachObjectTowardsItsMean) {
  const int w = 96, h = 64;
  Picture p(w, h, vec3(0.2f));
  p.disc(30, 30, 9, vec3(0.9f, 0.1f, 0.1f));
  std::vector<uint32_t> ids(size_t(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) ids[size_t(y) * w + size_t(x)] = x < w / 2 ? 1 : 0;
  Input in = p.input();
  in.object_id = ids;
  Engine e;
  Maps plain, half, full;
  Options o;
  e.compute(in, o, &plain);
  o.object_pooling = 0.5f;
  e.compute(in, o, &half);
  o.object_pooling = 1.f;
  e.compute(in, o, &full);
  double sum = 0;
  int n = 0;
  for (size_t i = 0; i < ids.size(); ++i)
    if (ids[i] == 1) {
      sum += plain.composite.pixels[i];
      ++n;
    }
  const float mean = float(sum / n);
  for (size_t i = 0; i < ids.size(); i += 13) {
    if (ids[i] == 1) {
      EXPECT_NEAR(full.composite.pixels[i], mean, 1e-5f);
      EXPECT_NEAR(half.composite.pixels[i], 0.5f * (plain.composite.pixels[i] + mean), 1e-5f);
    } else {
      EXPECT_EQ(full.composite.pixels[i], plain.composite.pixels[i]);  // background untouched
    }
  }
}

}  // namespace
}  // namespace sel::saliency
