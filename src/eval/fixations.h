// Human eye fixations and the saliency benchmark's metrics (MIT/Tuebingen; Bylinskii et al. 2019,
// "What do different evaluation metrics tell us about saliency models?"), to judge a saliency map
// against where people looked, and the gain of a sample allocation weighted by that.
//
// Conventions follow the reference Python scripts of these metrics (fixation_eval.py,
// human_gain.py), the independent implementation the cross-check test runs where a machine has
// them (docs/usage.md, "Against human fixations"):
// - a fixation at sub-pixel (x, y) falls on pixel (round(x), round(y)), rounded half to even as
//   Python's round() does, clamped into the image (one outside it, x >= width or y >= height,
//   counts at the nearest edge pixel as in those scripts; fixations_outside finds them, so that
//   the report can warn: eye trackers record looks off the picture, and a file whose coordinates
//   are for another size shows as many of them);
// - the density is those pixels blurred by a Gaussian (scipy's gaussian_filter, mode 'constant':
//   zero outside the image, truncated at 3.5 sigma). fixation_eval.py blurs a 0/1 map (a pixel
//   fixated twice counts once); human_gain.py blurs the counts. Both are here: FixationPixels
//   keeps the distinct pixels and their counts;
// - AUC-Judd, sAUC and NSS take the distinct fixated pixels, CC, KL and SIM the 0/1 density, the
//   gain the count density.
// Accumulation is in double; maps are row-major, row 0 at the top.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "core/image.h"

namespace sel {

using ImageD = Image2D<double>;

// A malformed fixation file: what() is "FILE:LINE: what is wrong".
class FixationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Fixation {
  int subject = 0;
  int index = 0;        // place in the observer's scanpath, 0 first
  double x = 0, y = 0;  // pixels from the top-left corner, 0-based, sub-pixel
  double duration_ms = 0;
};

// Fixations grouped by image stem, each group in file order.
using FixationSet = std::map<std::string, std::vector<Fixation>, std::less<>>;

struct FixationReadOptions {
  // Drop each scanpath's first fixation (index 0, usually the central start point). Off by
  // default, as in the reference scripts.
  bool skip_first = false;
};

// Limits that keep a hostile file from exhausting memory: 1 GiB, 50 million rows, 4096 bytes a
// line, stems up to 255 bytes, subjects and indices up to 10^6, coordinates up to 10^6 px.
inline constexpr uint64_t kMaxFixationFileBytes = uint64_t(1) << 30;
inline constexpr size_t kMaxFixationRows = 50'000'000;

// The CSV `image,subject,index,x,y,duration_ms`: a header first that names those columns, in
// any order (other columns are ignored); fields may be surrounded by spaces; blank lines and a
// UTF-8 byte-order mark are ignored; no quoting. `name` is the file name messages start with.
// Throws FixationError for a header without one of the columns or with one twice, a row with
// another number of fields than the header, an empty image name, a non-numeric or non-finite
// number, a negative or too large value.
FixationSet parse_fixations(std::string_view text, const std::string& name,
                            const FixationReadOptions& options = {});
// The same from a file; FixationError also when it cannot be read or is too large.
FixationSet read_fixations(const std::string& path, const FixationReadOptions& options = {});

// The pixels an image's fixations fall on.
struct FixationPixels {
  int width = 0, height = 0;
  std::vector<uint32_t> pixels;  // distinct, ascending row-major indices
  std::vector<uint32_t> counts;  // fixations on each of them
  uint64_t fixations = 0;        // sum of counts
};
// Each (x * scale_x, y * scale_y) rounded half to even and clamped into width x height.
FixationPixels fixation_pixels(const std::vector<Fixation>& fixations, int width, int height,
                               double scale_x = 1.0, double scale_y = 1.0);

// The fixations outside a width x height picture (x >= width or y >= height; negative ones are
// refused by the reader), which fixation_pixels clamps to its edge: how many, and the first in
// file order.
struct OutsideFixations {
  uint64_t count = 0;
  Fixation first;
};
OutsideFixations fixations_outside(const std::vector<Fixation>& fixations, int width, int height);

// The density: each pixel's weight (1, or its count when `counts`) blurred by a Gaussian of
// `sigma_px` truncated at radius int(3.5 sigma + 0.5), normalised to sum 1 over that radius, zero
// outside the image (scipy.ndimage.gaussian_filter(mode='constant', truncate=3.5)). sigma_px > 0.
ImageD fixation_density(const FixationPixels& p, double sigma_px, bool counts);

// The density blur for an image of this size: 24 px (one degree in OSIE) at 800 px long side,
// in proportion otherwise (fixation_eval.py with --imagedir).
double default_density_sigma_px(int width, int height);

// A centred Gaussian, exp(-((x - W/2)^2 / (0.25 W)^2 + (y - H/2)^2 / (0.25 H)^2) / 2) at pixel
// indices x, y: the benchmark's centre-bias floor.
ImageD centre_prior(int width, int height);

ImageD to_double(const ImageF& map);

// The metrics. `fixated` are distinct pixel indices of `map` (FixationPixels::pixels). Sizes must
// agree (std::invalid_argument otherwise). NaN when undefined (no fixations, a constant map
// where a spread is needed).
//
// AUC-Judd (the MIT code's AUC_Judd): the map plus uniform jitter in [0, 1e-7) (seeded, against
// ties), scaled to [0, 1]; each fixated value is a threshold; true positives the share of fixated
// pixels at or above it, false positives the share of the other pixels; trapezoids from (0,0)
// to (1,1).
double auc_judd(const ImageD& map, const std::vector<uint32_t>& fixated, uint64_t seed);
// Shuffled AUC (AUC_shuffled): negatives are `negatives` (pixel indices: other images'
// fixations on this image's grid, distinct), k = min(positives, negatives) of them drawn
// without replacement per split; thresholds 0, 0.1, ... up to the largest value of the map
// scaled to [0, 1]; mean over `splits`. Without negatives NaN.
double shuffled_auc(const ImageD& map, const std::vector<uint32_t>& fixated,
                    const std::vector<uint32_t>& negatives, int splits, uint64_t seed);
// NSS: mean over fixated pixels of (map - mean) / (std + 1e-12), std with ddof = 1.
double nss(const ImageD& map, const std::vector<uint32_t>& fixated);
// Pearson's correlation of map and density over all pixels.
double cc(const ImageD& map, const ImageD& density);
// KL divergence of the density g from the map s, both scaled to sum 1:
// sum g log(eps + g / (s + eps)), eps = DBL_EPSILON.
double kl_divergence(const ImageD& map, const ImageD& density);
// Similarity (histogram intersection): the map scaled to [0, 1] (min-max) then to sum 1, the
// density to sum 1, sum of the pixelwise minimum.
double similarity(const ImageD& map, const ImageD& density);
// Concentration f = (sum sqrt w)^2 / (N sum w) of max(w, 0): the least share of a uniform
// render's samples any allocation needs to match its error weighted by w (1 for a flat w).
double concentration(const ImageD& w);

// The sample allocation the budget mode makes of a map: x = map / (max + 1e-12) (negative
// values taken as 0), n = clamp(lo + k x, lo, hi) with k >= 0 such that mean(n) = mean_spp
// (continuous counts; k up to 1e6, as human_gain.py's bisection).
double allocation_scale(const std::vector<double>& x, double mean_spp, double lo, double hi);

enum class GainMapping { kLinear, kSqrt };
// The gain of sharing samples out by `map` (linearly, or by its square root, the Lagrange optimum
// for a flat variance): uniform's Monte Carlo variance over the selective render's at equal mean
// samples, both weighted by the count density w:  (1 / mean_spp) / (sum(w / n) / sum(w)).
// Above 1: less error where people look. NaN when w sums to 0.
double allocation_gain(const ImageD& map, const ImageD& count_density, GainMapping mapping,
                       double mean_spp = 4.0, double lo = 1.0, double hi = 16.0);

// `count` distinct indices of a pool of `pool` images other than `self`, drawn without replacement
// (all of them when the pool is smaller), in a seeded order: the images whose fixations give an
// image's sAUC negatives (fixation_eval.py draws 10).
std::vector<size_t> pick_others(size_t pool, size_t self, size_t count, uint64_t seed);

// Everything known about one image's fixations, computed once for all its maps.
struct ImageFixations {
  FixationPixels points;            // all observers
  ImageD density;                   // 0/1 map blurred: CC, KL, SIM, f(humans)
  ImageD count_density;             // counts blurred: the gain's weights
  std::vector<uint32_t> negatives;  // other images' fixations for sAUC
  uint64_t seed = 0;                // jitter and sampling, from the stem
  std::vector<double> jitter;       // AUC-Judd's, drawn once from the seed for every map
  double sigma_px = 0;
};
ImageFixations image_fixations(const std::vector<Fixation>& fixations, int width, int height,
                               double sigma_px, std::vector<uint32_t> negatives, uint64_t seed);

struct MapScores {
  double auc_judd = NAN, sauc = NAN, nss = NAN, cc = NAN, kl = NAN, sim = NAN;
  double f_map = NAN, gain_linear = NAN, gain_sqrt = NAN;
};

struct ScoreOptions {
  int sauc_splits = 20;  // fixation_eval.py's
  double mean_spp = 4.0, min_spp = 1.0, max_spp = 16.0;
};

// Every metric of one map.
MapScores score_map(const ImageD& map, const ImageFixations& f, const ScoreOptions& o = {});

// The ceiling: each observer predicted from the others' 0/1 density (NSS at the observer's own
// pixels, mean over observers, as fixation_eval.py --model humans), f of the density, and the
// oracle gain of the count density itself (human_gain.py --model oracle). The other metrics are
// left NaN.
MapScores score_humans(const std::vector<Fixation>& fixations, const ImageFixations& f,
                       const ScoreOptions& o = {});

// The distinct pixels of other images' fixations, each scaled from its image's size to
// width x height. `others` pairs each image's fixations with its size.
struct SizedFixations {
  const std::vector<Fixation>* fixations = nullptr;
  int width = 0, height = 0;
};
std::vector<uint32_t> negative_pixels(const std::vector<SizedFixations>& others, int width,
                                      int height);

// A stable 64-bit seed from a name (FNV-1a), so an image's jitter does not depend on which other
// images are scored with it.
uint64_t seed_from_name(std::string_view name);

// Means over images, NaN entries left out: arithmetic for the metrics, geometric for the gains.
struct MeanScores {
  MapScores mean;
  int images = 0;  // images with a finite NSS (scored)
};
MeanScores mean_scores(const std::vector<MapScores>& per_image);

}  // namespace sel
