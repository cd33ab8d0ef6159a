// Resampling images for display.
#pragma once

#include "core/image.h"

namespace sel {

// `in` at w x h by area: each output pixel is the mean of the input over its footprint, partial
// pixels weighted by the area covered (a box filter the size of an output pixel), in the input's
// own (linear) values. For a 1.5x reduction that averages 2.25 input pixels per output pixel,
// so noise is kept as it is, not aliased (the 2AFC stimuli). w, h >= 1.
ImageRGB area_resample(const ImageRGB& in, int w, int h);

}  // namespace sel
