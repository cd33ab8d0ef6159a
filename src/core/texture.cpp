#include "core/texture.h"

#include <algorithm>
#include <cmath>

namespace sel {

namespace {

struct SrgbTable {
  float v[256];
  SrgbTable() {
    for (int i = 0; i < 256; ++i) {
      const double c = i / 255.0;
      v[i] = float(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
    }
  }
};

}  // namespace

const float* srgb8_to_linear_table() {
  static const SrgbTable table;
  return table.v;
}

int wrap_texel(int i, int n, TextureWrap mode) {
  switch (mode) {
    case TextureWrap::kClamp:
      return std::clamp(i, 0, n - 1);
    case TextureWrap::kMirror: {
      // Period 2n: 0..n-1 forwards, then n-1..0.
      int m = i % (2 * n);
      if (m < 0) m += 2 * n;
      return m < n ? m : 2 * n - 1 - m;
    }
    case TextureWrap::kRepeat:
    default: {
      int m = i % n;
      return m < 0 ? m + n : m;
    }
  }
}

vec3 Texture::texel(int x, int y) const {
  const uint8_t* p = &rgba[(size_t(y) * size_t(width) + size_t(x)) * 4];
  if (linear) return vec3(p[0], p[1], p[2]) * (1.f / 255.f);
  const float* lut = srgb8_to_linear_table();
  return {lut[p[0]], lut[p[1]], lut[p[2]]};
}

namespace {

// Texture::sample's filter for any per-texel value: the same texel-space mapping, folding of
// huge or non-finite uv, wrap and nearest/bilinear choice, so colour and alpha cannot disagree.
template <typename T, typename Fetch>
T filtered(const Texture& t, vec2 uv, Fetch fetch) {
  // Texel space; huge or non-finite coordinates are folded to a safe range first (the repeat
  // period is exact in double for any |uv| a float can hold below 2^24 texels).
  double fx = double(uv.x) * t.width - 0.5, fy = double(uv.y) * t.height - 0.5;
  if (!std::isfinite(fx) || !std::isfinite(fy)) return fetch(0, 0);
  const double limit = double(1 << 28);
  fx = std::clamp(fx, -limit, limit);
  fy = std::clamp(fy, -limit, limit);
  if (t.nearest) {
    const int x = wrap_texel(int(std::floor(fx + 0.5)), t.width, t.wrap_u);
    const int y = wrap_texel(int(std::floor(fy + 0.5)), t.height, t.wrap_v);
    return fetch(x, y);
  }
  const double x0f = std::floor(fx), y0f = std::floor(fy);
  const float tx = float(fx - x0f), ty = float(fy - y0f);
  const int x0 = int(x0f), y0 = int(y0f);
  const int xa = wrap_texel(x0, t.width, t.wrap_u), xb = wrap_texel(x0 + 1, t.width, t.wrap_u);
  const int ya = wrap_texel(y0, t.height, t.wrap_v), yb = wrap_texel(y0 + 1, t.height, t.wrap_v);
  const T top = (1.f - tx) * fetch(xa, ya) + tx * fetch(xb, ya);
  const T bottom = (1.f - tx) * fetch(xa, yb) + tx * fetch(xb, yb);
  return (1.f - ty) * top + ty * bottom;
}

}  // namespace

vec3 Texture::sample(vec2 uv) const {
  if (empty()) return vec3(0.f);
  return filtered<vec3>(*this, uv, [this](int x, int y) { return texel(x, y); });
}

float Texture::sample_alpha(vec2 uv) const {
  if (empty()) return 1.f;
  return filtered<float>(*this, uv, [this](int x, int y) { return texel_alpha(x, y); });
}

vec3 Texture::mean() const {
  if (empty()) return vec3(0.f);
  glm::dvec3 sum(0.0);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) sum += glm::dvec3(texel(x, y));
  return vec3(sum / double(size_t(width) * size_t(height)));
}

float Texture::mean_alpha() const {
  if (empty()) return 1.f;
  double sum = 0.0;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) sum += texel_alpha(x, y);
  return float(sum / double(size_t(width) * size_t(height)));
}

}  // namespace sel
