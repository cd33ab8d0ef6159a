// The saliency map. Two models share one engine: the attention model (the default; see Model
// below and docs/attention.md), a predictor of human fixations fitted on OSIE, and the classic
// model described next: seven Itti-style channels and their weighted composite, after section 4
// of Longhurst, Debattista and Chalmers 2006, as the project's reference design reconstructs it.
// Pure functions on plain buffers (no OpenGL, no Embree), so any picture can be analysed, and the
// snapshot's buffers feed the model-space channels. How each stage works and why:
// saliency/README.md.
//
// The classic model:
// Image space, from the preview tone-mapped to display values (tonemap_display):
//   a Gaussian pyramid, levels 0..8: level 0 is the tone-mapped image; level L+1 has size
//   floor(w_L / 2) x floor(h_L / 2) and is level L filtered with the binomial [1 3 3 1] / 8 in x
//   and in y (separable, indices clamped to the image) and decimated, so that its pixel i
//   averages level-L pixels 2i-1 .. 2i+2 and its centre lies at full-resolution coordinate
//   (i + 0.5) * 2^L. A level exists while both its sides are at least 1 pixel; a (c, s) pair is
//   used only if level s exists. Full-resolution pixel X (centre X + 0.5) samples level L
//   bilinearly at u = (X + 0.5) / 2^L - 0.5, clamped to [0, w_L - 1] (likewise in y);
//   luminance is 0.64 R + 0.32 G + 0.04 B of display values, as the reference design prints it;
//   R-G, B-Y and luminance centre-surround differences at (c, s) in {(2,5), (2,6), (3,6), (3,7),
//   (4,7), (4,8)}, each evaluated at full resolution from bilinear samples of both levels and
//   summed over the pairs that exist (divided by their number n);
//   edges: |Sobel_x| + |Sobel_y| of the level-1 luminance, bilinear to full resolution.
// Model space, per pixel from the snapshot's buffers (each a Gaussian fall-off, 1 at 0):
//   motion S_M = exp(-(v / A_M)^2 / (2 m^2)) of the retinal speed v in deg/s, 0 below the
//   stationary threshold; depth S_D = exp(-(D / A_D)^2 / (2 d^2)); habituation
//   S_H = exp(-(t / A_H)^2 / (2 h^2)) of the seconds t the pixel's object has been on screen.
// Composite: sum of weight * channel over the channels computed, divided by the sum of their
// weights, so it lies in [0, 1] without rescaling by its maximum.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/image.h"

namespace sel::saliency {

enum class Channel : int {
  kRG, kBY, kLuminance, kEdges, kSpectral, kMotion, kDepth, kHabituation, kCentre
};
inline constexpr int kChannelCount = 9;
inline constexpr std::array<std::string_view, kChannelCount> kChannelNames = {
    "rg", "by", "luminance", "edges", "spectral", "motion", "depth", "habituation", "centre"};
// The channel named `name`, or -1.
int channel_index(std::string_view name);
inline bool is_image_space(Channel c) { return int(c) <= int(Channel::kSpectral); }
// The attention model's channels that scale the map (their weight is an exponent) rather than
// add to it: depth, habituation and the centre prior.
inline bool is_multiplicative(Channel c) {
  return c == Channel::kDepth || c == Channel::kHabituation || c == Channel::kCentre;
}

// Which model makes the composite.
//   kAttention (default): a predictor of where people look, fitted on human fixations
//     (docs/attention.md). The image-space features (R-G, B-Y, luminance centre-surround
//     differences, edges) and the spectral residual are computed at the working level (pyramid
//     level 3, 1/8 of the size), each feature map and each channel's sum goes through Itti and
//     Koch's (2001) iterative competition, motion competes as relative motion (against its
//     surroundings, so a camera pan is not salient). Their weighted sum is blurred by
//     blur_deg degrees, multiplied by the centre prior, divided by its maximum and raised to
//     calibration_gamma, then upsampled and multiplied by depth and habituation. Weights of
//     additive channels are relative; depth, habituation and centre weights are exponents.
//   kClassic: the paper's model as the reference design reconstructs it (full-resolution channels
//   and a
//     weighted mean; Options::classic() sets its defaults). No spectral or centre channel.
enum class Model { kAttention, kClassic };

// R-G and B-Y as the reference design prints them (with inner absolute values, likely an artefact
// of its copy of the paper), or Itti's double opponency, which the same formulas give without them:
//   kItti:    R-G = |(Cr - Cg) - (Sg - Sr)|,  B-Y = |(Cb - (Cr + Cg) / 2) - ((Sr + Sg) / 2 - Sb)|
//   kPrinted: R-G = ||Cg - Sr| - |Cr - Sg||,  B-Y = ||Cb - (Sg + Sr) / 2| - |(Cg + Cr) / 2 - Sb||
enum class Opponency { kItti, kPrinted };

// What the composite does with an image-space channel after dividing it by its maximum:
//   kMax:  nothing more.
//   kItti: Itti, Koch and Niebur's N(.) (1998): times (1 - m)^2, m the mean of the channel's
//          local maxima other than the global one, relative to it, so that a channel with one
//          strong peak keeps its weight and one active everywhere (Itti's double opponency on
//          a uniformly coloured wall) loses it. Local maxima are taken on a grid of cells
//          about 1/48 of the width across (Itti's scale 4 of a 640-pixel image), over cells
//          at least 1/10 of the maximum.
enum class Normalization { kMax, kItti };

// How the composite combines the channels:
//   kMean:     one weighted mean of all computed channels.
//   kModulate: the weighted mean of the image-space channels times the weighted mean of the
//              model-space ones (motion, depth, habituation), so that the model channels
//              scale what the image shows instead of adding saliency where it shows nothing
//              (depth alone is about 0.75 on every surface of a room).
enum class Combination { kMean, kModulate };

struct Options {
  Model model = Model::kAttention;
  // Composite weights; a channel with weight 0 is not computed. Attention defaults (fitted on
  // OSIE 1001-1350, docs/attention.md): rg 1, by 1, luminance 1, edges 2, spectral 3; motion 2
  // (not fitted: photographs do not move); depth, habituation, centre exponents 1.
  std::array<float, kChannelCount> weights = {1, 1, 1, 2, 3, 2, 1, 1, 1};
  Opponency opponency = Opponency::kItti;
  Normalization normalization = Normalization::kMax;
  Combination combination = Combination::kMean;
  // Tone mapping before analysis: display = sRGB-encode(clamp(exposure * linear, 0, 1)), what
  // the project's PNG writer shows.
  float exposure = 1.f;
  // Image-space channels are divided by max(their maximum, noise_floor): a channel with signal
  // peaks at 1, one with none (an achromatic image's colour channels: rounding noise around
  // 1e-7) stays near 0 instead of being stretched to full strength. In display units of the
  // channel's raw value (a centre-surround difference of 0.02 averaged over the pairs).
  float noise_floor = 0.02f;
  // Motion: retinal speed v = |screen motion in px per frame| * degrees_per_pixel * fps.
  // degrees_per_pixel <= 0 means view_angle / image width: the paper's viewers saw the image
  // under about 30 degrees horizontally (a 900-pixel image at 0.033 deg/px).
  float view_angle = 30.f;
  float degrees_per_pixel = 0.f;
  float fps = 24.f;
  float stationary = 0.15f;  // deg/s; slower counts as still (S_M = 0)
  float motion_m = 0.4f, motion_a = 20.f;
  // Depth D: linear view depth over the frame's visible range, (z - z_min) / (z_max - z_min) in
  // [0, 1], so that the channel means the same in a room in millimetres as in metres; or, with
  // depth_unit > 0, z / depth_unit (scene units).
  float depth_d = 0.6f, depth_a = 1.5f;
  float depth_unit = 0.f;
  // Habituation: the printed constants reach 50 % after A_H h sqrt(2 ln 2) = 188 s, not the
  // ~6 s the paper's text says; h = 0.255 with A_H = 20 gives 6 s (README, "Habituation").
  // The default h = 0.255 halves at 6 s, as the paper's text says; classic() keeps the printed
  // h = 8 (README, "Habituation").
  float habituation_h = 0.255f, habituation_a = 20.f;

  // Attention model only.
  int competition_iterations = 1;  // Itti-Koch iterations of each feature and channel map
  // Final blur, degrees of visual angle (1.125 deg: 30 px of an 800-pixel image under the
  // default 30-degree view).
  float blur_deg = 1.125f;
  // Centre prior exp(-((x - W/2) / (s W))^2 / 2 - ((y - H/2) / (s H))^2 / 2).
  float centre_sigma = 0.25f;
  float calibration_gamma = 0.6f;  // output = (map / max)^gamma before depth and habituation
  // Relative motion: the motion field minus its Gaussian surround of this fraction of the width.
  float motion_surround = 0.25f;
  // > 0: the composite is mixed with each object's mean over its pixels, (1 - p) S + p mean.
  float object_pooling = 0.f;
  // Write every computed channel at full resolution into Maps (the composite alone needs none
  // of them upsampled; the renderer turns this off).
  bool channel_maps = true;

  // The paper's model with its printed defaults (the model before issue 17).
  static Options classic();
};

// The frame's buffers. Spans may be empty where a channel has no input: without motion the
// motion channel is not computed, and so on. All non-empty buffers are width * height, row 0
// at the top.
struct Input {
  int width = 0;
  int height = 0;
  std::span<const vec3> rgb;           // linear radiance (the preview)
  std::span<const float> depth;        // linear view depth, +inf on background
  std::span<const vec2> motion;        // pixels per frame, raster position now minus before
  std::span<const uint32_t> object_id;  // object index + 1, 0 on background
  std::span<const float> screen_time;  // per object: seconds on screen before this frame
  // A still frame (nothing moves, one frame): motion and habituation are not computed.
  bool still = false;
};

// Why a channel was or was not computed this frame.
enum class ChannelState : uint8_t {
  kComputed,
  kZeroWeight,    // its weight is 0
  kStill,         // motion and habituation of a still frame
  kNoInput,       // its buffer is missing (e.g. an image with no depth)
  kImageTooSmall, // no (c, s) pair's levels exist, or no level 1 for edges
  kNotInModel,    // spectral and centre in the classic model
};
std::string_view state_name(ChannelState s);

struct Stats {
  std::array<ChannelState, kChannelCount> state{};
  std::array<float, kChannelCount> raw_max{};  // before normalisation (image space)
  // The composite's factor on each computed channel's weight: Itti's (1 - m)^2, or 1.
  std::array<float, kChannelCount> factor{};
  int pyramid_levels = 0;  // levels 0..pyramid_levels - 1 exist
  int pairs_used = 0;      // (c, s) pairs whose levels exist
  // Non-finite inputs, sanitised: colour NaN -> 0, +-inf clamped by the tone map; depth NaN ->
  // background; motion NaN or inf -> 0.
  uint64_t nonfinite_rgb = 0, nonfinite_depth = 0, nonfinite_motion = 0;
  // Seconds per stage.
  double tonemap_pyramid_s = 0, centre_surround_s = 0, model_s = 0, composite_s = 0, total_s = 0;
};

struct Maps {
  int width = 0;
  int height = 0;
  // Per channel, normalised to [0, 1]; empty when the channel was not computed.
  std::array<ImageF, kChannelCount> channel;
  ImageF composite;  // in [0, 1]
};

// Throws std::invalid_argument naming the option that is out of range (negative weights, all
// weights 0, non-positive constants, NaN).
void validate(const Options& options);

// Computes the maps. Keeps its scratch buffers between calls: per-frame work does not allocate
// once the size is steady. Not thread-safe; runs its stages in parallel itself (TBB).
class Engine {
 public:
  Engine();
  ~Engine();
  Engine(const Engine&) = delete;
  Engine& operator=(const Engine&) = delete;

  // Throws std::invalid_argument for bad options or buffers of the wrong size.
  void compute(const Input& input, const Options& options, Maps* out, Stats* stats = nullptr);

 private:
  // The attention model's stages after the pyramid (saliency.cpp).
  void attention_composite(const Input& input, const Options& options, int work,
                           const int (*pairs)[2], int n_pairs, Stats* stats, Maps* out);

  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The model-space fall-offs, for a single value (the engine evaluates the same expressions).
float motion_saliency(float deg_per_s, const Options& o);  // 0 below o.stationary
float depth_saliency(float d, const Options& o);            // d in o's depth unit
float habituation_saliency(float seconds, const Options& o);

// Display value of one linear channel: sRGB-encode(clamp(exposure * x, 0, 1)); NaN -> 0.
float tonemap_display(float linear, float exposure);

}  // namespace sel::saliency
