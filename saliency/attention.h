// The attention model's stages at the working level (internal to saliency/; the engine in
// saliency.cpp wires them). Plain float maps, row-major, row 0 at the top. Why each stage is
// there, and how its constants were fitted on human fixations: docs/attention.md.
#pragma once

#include <complex>
#include <vector>

namespace sel::saliency::attention {

// Bilinear sampling positions of n output pixels in an input of m pixels: output x reads
// u = (x + 0.5) * scale - 0.5, clamped to [0, m - 1], between i0 and i1 with weight t. make()
// is the pyramid's convention (level L pixel i centred at (i + 0.5) 2^L).
struct Taps {
  std::vector<int> i0, i1;
  std::vector<float> t;
  void make_scaled(int n, int m, float scale);
  void make(int n, int m, int level) { make_scaled(n, m, 1.f / float(1 << level)); }
};

// Reusable scratch of one thread.
struct Scratch {
  std::vector<float> a, b, c, small, small2, pad;
  std::vector<int> border;  // gaussian_blur's mirrored source columns
  std::vector<std::complex<float>> spectrum;
  Taps taps;  // resample_bilinear's
};

// out = Gaussian blur of `in` (w x h) with sigma px, mirror-reflected at the borders
// (abc|cba), separable, kernel truncated at 3 sigma. in and out may be the same buffer.
void gaussian_blur(const float* in, int w, int h, float sigma, float* out, Scratch* s);

// Itti and Koch's (2001) iterative competition N(.): the map is divided by
// max(its maximum, floor), then `iterations` times
//   M <- max(M + c_ex^2 G_ex * M - c_inh^2 G_inh * M - C_inh, 0)
// with c_ex = 0.5, c_inh = 1.5, C_inh = 0.02, G_ex of sigma 2 % and G_inh of 25 % of the width.
// A map with one strong peak keeps it; one active everywhere inhibits itself to nothing.
// G_inh is applied on a 4x box-downsampled copy and upsampled bilinearly: at a quarter of the
// width the surround's sigma is still 6 % of it, and the cost falls from a 2 x 85-tap filter
// per pixel to a few operations. Returns the maximum before the division.
float compete(float* map, int w, int h, int iterations, float floor, Scratch* s);

// A map's wide Gaussian surround, sigma = sigma_fraction of its width: computed on a 4x
// box-downsampled copy and upsampled bilinearly into out (w x h). The competition's inhibition
// and relative motion's surround.
void surround(const float* map, int w, int h, float sigma_fraction, float* out, Scratch* s);

// Spectral residual saliency (Hou and Zhang 2007) of a luminance map: area-resampled to 64x64,
// log amplitude spectrum minus its 3x3 mean, back with the original phase, squared magnitude,
// resampled bilinearly to ow x oh into out and divided by its maximum. A flat image gives 0.
void spectral_residual(const float* lum, int w, int h, float* out, int ow, int oh, Scratch* s);

// Area (box) resampling of `in` (w x h) to `ow` x `oh`: each output pixel is the mean of the
// input area it covers, fractional pixels weighted by their overlap.
void resample_area(const float* in, int w, int h, float* out, int ow, int oh, Scratch* s);

// Bilinear resampling with pixel centres aligned: output pixel X samples the input at
// (X + 0.5) * w / ow - 0.5, clamped (what cv2.resize INTER_LINEAR does).
// Only output rows y0 .. y1 - 1 when y1 > 0 (for a parallel split).
void resample_bilinear(const float* in, int w, int h, float* out, int ow, int oh, Taps* taps,
                       int y0 = 0, int y1 = -1);

}  // namespace sel::saliency::attention
