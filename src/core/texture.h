// Image textures for materials (glTF base-colour and emissive maps), shared by the tracer and the
// snapshot preview so both see the same colours.
//
// Texels are kept as 8-bit RGBA (sRGB colour, or linear data), as the files store them (4 bytes a texel: a 4096^2 map is
// 64 MiB, not 192 as linear floats), and decoded through a 256-entry table when sampled.
// Bilinear filtering happens after decoding, in linear light, as GL does for sRGB textures.
//
// Coordinates follow glTF: uv (0, 0) is the top-left corner of the image, u to the right, v
// down. Texel (x, y) covers [x, x+1) x [y, y+1) in texel units and its centre is (x + 0.5,
// y + 0.5), so uv maps to texel space as (u W - 0.5, v H - 0.5) before the four nearest texels
// are blended.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/math.h"

namespace sel {

enum class TextureWrap : uint8_t { kRepeat, kClamp, kMirror };  // glTF's 10497, 33071, 33648

struct Texture {
  std::string name;  // the image's file or name, for messages
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgba;  // sRGB-encoded RGB, linear alpha; row 0 at the top (v = 0)
  // The RGB codes are linear data, not sRGB colour: glTF's metallic-roughness, normal and
  // transmission maps. They decode as code / 255, and the preview uploads them as RGBA8.
  bool linear = false;
  TextureWrap wrap_u = TextureWrap::kRepeat;
  TextureWrap wrap_v = TextureWrap::kRepeat;
  bool nearest = false;  // magnification NEAREST: the texel under uv, no blending

  bool empty() const { return width <= 0 || height <= 0; }
  // Linear RGB at uv (bilinear unless `nearest`); black for an empty texture. Non-finite uv
  // gives texel (0, 0)'s colour, never a read out of bounds.
  vec3 sample(vec2 uv) const;
  // Linear RGB of texel (x, y), which must be in range.
  vec3 texel(int x, int y) const;
  // Alpha (linear, not sRGB-coded) at uv, filtered exactly as sample() filters the colour, so
  // that a mask's edge falls where the colour's does; 1 for an empty texture (nothing to cut).
  float sample_alpha(vec2 uv) const;
  float texel_alpha(int x, int y) const {
    return rgba[(size_t(y) * size_t(width) + size_t(x)) * 4 + 3] * (1.f / 255.f);
  }
  // Mean linear colour of the whole image (the preview's and the light table's stand-in for a
  // texture where one number is needed).
  vec3 mean() const;
  float mean_alpha() const;  // likewise for alpha (1 for an empty texture)
};

// The texel index `i` (any integer) wrapped into [0, n) by mode.
int wrap_texel(int i, int n, TextureWrap mode);

// sRGB 8-bit code -> linear, exact to float rounding (IEC 61966-2-1).
const float* srgb8_to_linear_table();

// An image decoded from the bytes of a file (PNG, JPEG, ...): RGBA8 with sRGB colour. Kept
// behind a function so that core, which must not link OpenImageIO, can ask for one
// (core/image_io.h has the OpenImageIO decoder). Returns false and sets *error on failure.
struct DecodedImage {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgba;
};
using ImageDecoder = std::function<bool(const unsigned char* data, size_t size, DecodedImage* out,
                                        std::string* error)>;

}  // namespace sel
