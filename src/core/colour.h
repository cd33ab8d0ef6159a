// Colour: the sRGB transfer function, and the false colours the commands draw maps with.
#pragma once

#include <cstdint>

#include "core/math.h"

namespace sel {

// The sRGB transfer function (IEC 61966-2-1), not a 2.2 gamma.
float srgb_encode(float linear);  // linear [0,1] -> encoded [0,1]
float srgb_decode(float encoded);

// viridis (matplotlib's, sampled at nine points), linear between them, as linear RGB for a value
// in [0, 1] (clamped; NaN as 0).
vec3 viridis(float v);
// Hue, saturation and value, all in [0, 1] (hue wraps), as RGB.
vec3 hsv(float h, float s, float v);
// A distinct, stable colour per object id; 0 (the background) is black.
vec3 id_colour(uint32_t id);

}  // namespace sel
