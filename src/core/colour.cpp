#include "core/colour.h"

#include <algorithm>
#include <cmath>

namespace sel {

// IEC 61966-2-1: a linear segment below the knee avoids the infinite slope of a pure power law
// at 0, so dark values do not get quantised to a few codes.
float srgb_encode(float linear) {
  if (linear <= 0.0031308f) return 12.92f * linear;
  return 1.055f * std::pow(linear, 1.f / 2.4f) - 0.055f;
}

float srgb_decode(float encoded) {
  if (encoded <= 0.04045f) return encoded / 12.92f;
  return std::pow((encoded + 0.055f) / 1.055f, 2.4f);
}

// The nine points are matplotlib's sRGB display values, decoded after the interpolation.
vec3 viridis(float v) {
  static const vec3 k[] = {{0.267f, 0.005f, 0.329f}, {0.283f, 0.141f, 0.458f},
                           {0.254f, 0.265f, 0.530f}, {0.207f, 0.372f, 0.553f},
                           {0.164f, 0.471f, 0.558f}, {0.128f, 0.567f, 0.551f},
                           {0.135f, 0.659f, 0.518f}, {0.478f, 0.821f, 0.318f},
                           {0.993f, 0.906f, 0.144f}};
  v = std::clamp(std::isfinite(v) ? v : 0.f, 0.f, 1.f) * 8.f;
  const int i = std::min(int(v), 7);
  const vec3 c = glm::mix(k[i], k[i + 1], v - float(i));
  return vec3(srgb_decode(c.x), srgb_decode(c.y), srgb_decode(c.z));  // write_png encodes
}

vec3 hsv(float h, float s, float v) {
  const vec3 k =
      glm::clamp(glm::abs(glm::mod(vec3(h * 6.f) + vec3(0, 4, 2), 6.f) - 3.f) - 1.f, 0.f, 1.f);
  return v * glm::mix(vec3(1.f), k, s);
}

vec3 id_colour(uint32_t id) {
  if (id == 0) return vec3(0.f);
  uint32_t h = id * 0x9e3779b9U;
  h ^= h >> 15;
  h *= 0x85ebca6bU;
  h ^= h >> 13;
  return vec3(0.25f) +
         0.75f * vec3(float(h & 255), float((h >> 8) & 255), float((h >> 16) & 255)) / 255.f;
}

}  // namespace sel
