// Image-quality metrics for comparing a render with a reference.
//
// SSIM is computed on display-referred luma (display_luminance), not on linear radiance: SSIM was
// designed and validated on gamma-encoded 8-bit images, and this is the transform the project's
// PNG writer applies (clamp, sRGB encode), minus its 8-bit quantisation, so it scores what a
// viewer of the PNG sees. The luminance means work on linear radiance, where a ratio of means is
// a ratio of energy.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "core/image.h"

namespace sel {

// Each channel clamped to [0,1] (NaN to 0, as in PNG output), sRGB-encoded (IEC 61966-2-1), then
// combined with luminance()'s Rec. 709 weights: luma Y' of the encoded values, in [0,1].
ImageF display_luminance(const ImageRGB& linear);

// Mean SSIM, Wang, Bovik, Sheikh and Simoncelli 2004, "Image quality assessment: from error
// visibility to structural similarity", Eq. 13 with the paper's settings: 11x11 Gaussian window
// (sigma 1.5, normalised), K1 = 0.01, K2 = 0.03, dynamic range L = 1 (so inputs belong in [0,1]).
// The mean is over the pixels whose whole window lies inside the image (the "valid" region of
// Wang's reference ssim_index.m); there is no automatic downsampling as in his later ssim.m.
// 1 for identical images, symmetric in its arguments. Throws std::invalid_argument if the sizes
// differ or either side is under 11 pixels. Any non-finite input makes the result NaN.
double ssim(const ImageF& a, const ImageF& b);

// Errors of a render `a` against a reference `ref` (same size, else std::invalid_argument;
// any non-finite value in either gives NaN, as for ssim):
//
// Root mean squared error over the three linear RGB channels of every pixel.
double rmse(const ImageRGB& a, const ImageRGB& ref);
// Relative MSE, mean over pixels and linear RGB channels of (a - ref)^2 / (ref^2 + epsilon):
// the squared error relative to the reference's brightness, so dark regions count as much as
// bright ones; epsilon (default 0.01, as in Rousselle et al. 2011) keeps black pixels finite.
double relmse(const ImageRGB& a, const ImageRGB& ref, double epsilon = 0.01);
// Peak signal-to-noise ratio in dB, 10 log10(1 / MSE), of the display-encoded channels (each
// clamped to [0, 1] and sRGB-encoded, as the PNG shows them; peak 1); +inf for images equal
// on display.
double psnr(const ImageRGB& a, const ImageRGB& ref);
// sqrt(sum w (Y'_a - Y'_ref)^2 / sum w) of display luma (display_luminance) with per-pixel
// weights, typically the reference's saliency map (so that a strategy is not judged by the map
// that guided it). Throws std::invalid_argument if `weights` has another size or a negative or
// non-finite weight, or sums to 0.
double weighted_rmse(const ImageRGB& a, const ImageRGB& ref, const ImageF& weights);

// The pixels a map rates most salient: the ceil(fraction x N) of the N pixels with the highest
// weights, ties to the lower row-major index, so every render judged by one map is judged on the
// same pixels; returned as row-major indices in increasing order. Throws std::invalid_argument
// as weighted_rmse does for the weights, and for a fraction outside (0, 1].
std::vector<size_t> most_salient_pixels(const ImageF& weights, double fraction = 0.25);
// RMSE of display luma (display_luminance) over most_salient_pixels(weights, fraction): the
// error where the map says people look, unweighted there (default: the most salient quarter).
// Throws std::invalid_argument as weighted_rmse and most_salient_pixels do; NaN for non-finite
// images.
double salient_rmse(const ImageRGB& a, const ImageRGB& ref, const ImageF& weights,
                    double fraction = 0.25);

// How few samples any per-pixel allocation could use and still match a uniform render's
// weighted error (weighted_rmse's measure), as a fraction of the uniform render's samples: the
// question behind issue #5's target of half the time at no worse weighted error.
//
// If pixel i's squared error at n samples is v_i u / n (u the uniform render's samples per
// pixel, v_i its squared error there), the weighted MSE of counts n_i is
// sum w_i v_i u / n_i / sum w_i. For a budget of M samples per pixel over N pixels, Lagrange's
// optimum n_i ~ sqrt(w_i v_i) gives u (sum sqrt(w_i v_i))^2 / (M N sum w_i), which equals the
// uniform render's sum w_i v_i / sum w_i at M / u = (sum sqrt(w_i v_i))^2 / (N sum w_i v_i).
// That fraction is at most 1 (Cauchy-Schwarz; 1 when w v is the same everywhere), and for
// weights that are 1 on a fraction p of the pixels and 0 elsewhere (v flat) it is p. Lower
// limits on n (at least one sample) and any upper limit only raise it, so it bounds what a
// selective render can reach from below: a map for which it exceeds 1/2 cannot be rendered at
// half the samples with no worse weighted error, whatever the allocation.
struct EqualErrorFraction {
  // v flat: (mean sqrt w)^2 / mean w, from the weights alone.
  double flat = 0;
  // v_i estimated from `uniform`'s squared display-luma error against `ref`, averaged over the
  // (2 radius + 1)^2 window around i (clamped to the image): a single pixel's error is one noisy
  // draw of its variance, and the square root of a noisy estimate is biased low. This is the
  // fraction an oracle that knew each pixel's variance would need.
  double oracle = 0;
};
// Throws std::invalid_argument as weighted_rmse does, and if radius < 0; NaN fields for
// non-finite images (oracle) and when w v sums to 0 (oracle: uniform is already exact).
EqualErrorFraction equal_error_fraction(const ImageRGB& uniform, const ImageRGB& ref,
                                        const ImageF& weights, int radius = 1);

// All of the above for one render: what `compare`, `bench` and `pairs` report. ssim is NaN for
// images under 11 pixels on a side, weighted NaN when the weights sum to 0.
struct ImageErrors {
  double rmse = 0, relmse = 0, psnr = 0, ssim = 0, weighted = 0;
};
ImageErrors image_errors(const ImageRGB& a, const ImageRGB& ref, const ImageF& weights,
                         double relmse_epsilon = 0.01);

// Pixels with a NaN or infinite channel: mean_luminance leaves them out, so a caller that reports
// a mean should report this count beside it.
size_t count_non_finite(const ImageRGB& linear);

// Mean of luminance() over the finite pixels of linear radiance (non-finite pixels are left out
// of both the sum and the count, so one bad sample does not turn the mean into NaN). Throws
// std::invalid_argument if no pixel is finite (including an empty image).
double mean_luminance(const ImageRGB& linear);

// mean_luminance(test) / mean_luminance(reference): 1 when the render has the reference's
// overall brightness. Throws std::invalid_argument if the sizes differ or the reference is black
// (mean 0).
double mean_luminance_ratio(const ImageRGB& test, const ImageRGB& reference);

// Pearson's correlation coefficient of two images' pixel values (sum of products of deviations
// from the means over the product of root sums of squares), in double precision. Throws
// std::invalid_argument if the sizes differ or the images are empty; NaN if either image is
// constant (its deviations are all 0) or holds a non-finite value.
double pearson(const ImageF& a, const ImageF& b);

// How close a render comes to another renderer's render of the same scene (Cycles', for glTF
// files; docs/scenes.md, "Your own scenes"): 10x10-pixel blocks that the reference's coverage
// (alpha) fills and whose reference luminance is at least 0.02; per block the ratio of the mean
// luminance to the reference's. `grid` (if given) gets a character per block, row by row:
// '.' within 25 %, '-' darker, '+' brighter, ' ' not counted. Images of one size.
struct BlockRatios {
  size_t blocks = 0;
  double median = 0;      // of the ratios (0 without blocks)
  double within_25 = 0;   // share of blocks with |ratio - 1| <= 0.25, [0, 1]
};
BlockRatios block_luminance_ratios(const ImageRGB& image, const ImageRGB& reference,
                                   const ImageF& reference_alpha, std::string* grid = nullptr);

}  // namespace sel
