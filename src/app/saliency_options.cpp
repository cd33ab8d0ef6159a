#include "app/saliency_options.h"

#include "app/commands.h"

#include <array>
#include <iterator>
#include <string>
#include <vector>

namespace sel::app {

namespace {

namespace sal = sel::saliency;

constexpr OptionSpec kModelOptions[] = {
    {"--model", "M", "attention (default: the predictor of where people look, fitted on human "
                     "fixations) or classic (the paper's weighted mean of seven channels, with "
                     "its printed constants)"},
    {"--channels", "LIST",
     "channels to compute, comma-separated, of rg, by, luminance, edges, spectral, motion, "
     "depth, habituation, centre (default all of the model's); the others get weight 0 and are "
     "not computed"},
    {"--weights", "LIST", "composite weights as name=value pairs, e.g. edges=2,depth=0.5 "
                          "(attention: rg 1, by 1, luminance 1, edges 2, spectral 3, motion 2; "
                          "depth, habituation, centre are exponents, 1; classic: 1 each)"},
    {"--competition", "N", "attention: Itti-Koch iterations of each feature and channel map, 0 "
                           "to 20 (default 1)"},
    {"--blur", "DEG", "attention: final blur in degrees of visual angle (default 1.125)"},
    {"--centre-sigma", "S", "attention: the centre prior's sigma as a fraction of the width and "
                            "height (default 0.25)"},
    {"--calibration", "G", "attention: output = (map / max)^G (default 0.6)"},
    {"--motion-surround", "F", "attention: relative motion against a Gaussian surround of F "
                               "times the width (default 0.25)"},
    {"--object-pooling", "P", "attention: mix each object's pixels with the object's mean, 0 to "
                              "1 (default 0)"},
    {"--opponency", "M", "itti (default: |(Cr-Cg)-(Sg-Sr)|, ...) or printed (the design's "
                         "copy of the paper, with inner absolute values)"},
    {"--normalization", "M", "max (default: each image-space channel over its maximum) or "
                             "itti (then also times Itti's (1 - m)^2, m the mean of its other "
                             "local maxima)"},
    {"--combination", "M", "mean (default: one weighted mean of all channels) or modulate "
                           "(image-space mean times model-space mean)"},
    {"--exposure", "E", "linear radiance scale before the sRGB tone map (default 1)"},
    {"--noise-floor", "F", "image-space channels are divided by max(their maximum, F) "
                           "(default 0.02)"},
    {"--view-angle", "DEG", "horizontal angle the image subtends at the viewer's eye, for "
                            "retinal speed (default 30)"},
    {"--degrees-per-pixel", "K", "retinal degrees per pixel (default: view angle / width)"},
    {"--fps", "F",
     "frame rate for speeds and on-screen times, and for sampling a glTF file's animation "
     "(default: the scene's; 24 for glTF)"},
    {"--stationary", "V", "slower retinal speeds, in deg/s, count as still (default 0.15)"},
    {"--motion-m", "M", "motion fall-off m (default 0.4)"},
    {"--motion-a", "A", "motion fall-off A_M, deg/s (default 20)"},
    {"--depth-d", "D", "depth fall-off d (default 0.6)"},
    {"--depth-a", "A", "depth fall-off A_D (default 1.5)"},
    {"--depth-unit", "U", "depth D = z / U in scene units (default: D = z over the frame's "
                          "visible depth range, 0 nearest to 1 farthest)"},
    {"--habituation-h", "H", "habituation fall-off h (default 0.255: halves at 6 s, as the "
                             "paper's text says; classic: 8, the printed value)"},
    {"--habituation-a", "A", "habituation fall-off A_H, seconds (default 20)"},
};

float positive_option(const ParsedArgs& args, std::string_view name, float fallback,
                      double hi = 1e9) {
  const auto v = args.get(name);
  if (!v) return fallback;
  return float(parse_number_open(name, *v, 0.0, hi));
}

float non_negative_option(const ParsedArgs& args, std::string_view name, float fallback) {
  const auto v = args.get(name);
  if (!v) return fallback;
  return float(parse_number_from(name, *v, 0.0, 1e9));
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  size_t start = 0;
  while (true) {
    const size_t end = s.find(sep, start);
    out.push_back(s.substr(start, end - start));
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return out;
}

int channel_or_throw(const char* option, const std::string& name) {
  const int c = sal::channel_index(name);
  if (c < 0)
    throw UsageError(std::string(option) + ": unknown channel \"" + name +
                     "\" (expected rg, by, luminance, edges, motion, depth or habituation)");
  return c;
}

}  // namespace

sal::Options parse_saliency_model_options(const ParsedArgs& args) {
  sal::Options o;
  if (auto m = args.get("--model")) {
    if (*m == "classic")
      o = sal::Options::classic();
    else if (*m != "attention")
      throw UsageError("--model: expected attention or classic, got \"" + *m + "\"");
  }
  const bool classic = o.model == sal::Model::kClassic;
  std::array<bool, sal::kChannelCount> weighted{};
  if (auto list = args.get("--weights")) {
    for (const std::string& item : split(*list, ',')) {
      const size_t eq = item.find('=');
      if (eq == std::string::npos)
        throw UsageError("--weights: expected name=value pairs, got \"" + item + "\"");
      const int c = channel_or_throw("--weights", item.substr(0, eq));
      if (classic && (c == int(sal::Channel::kSpectral) || c == int(sal::Channel::kCentre)))
        throw UsageError("--weights: " + item.substr(0, eq) +
                         " is a channel of the attention model, not of --model classic");
      const double w = parse_number_from("--weights " + item, item.substr(eq + 1), 0.0, 1e6);
      o.weights[size_t(c)] = float(w);
      weighted[size_t(c)] = w > 0;
    }
  }
  if (auto list = args.get("--channels")) {
    std::array<bool, sal::kChannelCount> on{};
    for (const std::string& name : split(*list, ',')) {
      const int c = channel_or_throw("--channels", name);
      if (classic && (c == int(sal::Channel::kSpectral) || c == int(sal::Channel::kCentre)))
        throw UsageError("--channels: " + name +
                         " is a channel of the attention model, not of --model classic");
      on[size_t(c)] = true;
      // Listed but weight 0 by the model's default (classic's spectral, centre): weight 1.
      if (o.weights[size_t(c)] <= 0.f && !weighted[size_t(c)]) o.weights[size_t(c)] = 1.f;
    }
    for (int c = 0; c < sal::kChannelCount; ++c) {
      if (on[size_t(c)]) continue;
      const std::string name(sal::kChannelNames[size_t(c)]);
      if (weighted[size_t(c)])
        throw UsageError("--weights: " + name + " has a weight but is not in --channels");
      o.weights[size_t(c)] = 0.f;
    }
  }
  float total = 0.f;
  for (float w : o.weights) total += w;
  if (total <= 0.f) throw UsageError("--channels/--weights: every channel has weight 0");
  if (auto m = args.get("--opponency")) {
    if (*m == "printed")
      o.opponency = sal::Opponency::kPrinted;
    else if (*m != "itti")
      throw UsageError("--opponency: expected itti or printed, got \"" + *m + "\"");
  }
  if (auto m = args.get("--normalization")) {
    if (*m == "itti")
      o.normalization = sal::Normalization::kItti;
    else if (*m != "max")
      throw UsageError("--normalization: expected max or itti, got \"" + *m + "\"");
  }
  if (auto m = args.get("--combination")) {
    if (*m == "modulate")
      o.combination = sal::Combination::kModulate;
    else if (*m != "mean")
      throw UsageError("--combination: expected mean or modulate, got \"" + *m + "\"");
  }
  o.exposure = positive_option(args, "--exposure", o.exposure);
  o.noise_floor = positive_option(args, "--noise-floor", o.noise_floor);
  o.view_angle = positive_option(args, "--view-angle", o.view_angle, 360.0);
  o.degrees_per_pixel = positive_option(args, "--degrees-per-pixel", 0.f, 360.0);
  o.fps = positive_option(args, "--fps", 0.f, 1e6);  // 0: the scene's
  o.stationary = non_negative_option(args, "--stationary", o.stationary);
  o.motion_m = positive_option(args, "--motion-m", o.motion_m);
  o.motion_a = positive_option(args, "--motion-a", o.motion_a);
  o.depth_d = positive_option(args, "--depth-d", o.depth_d);
  o.depth_a = positive_option(args, "--depth-a", o.depth_a);
  o.depth_unit = positive_option(args, "--depth-unit", 0.f);
  o.habituation_h = positive_option(args, "--habituation-h", o.habituation_h);
  o.habituation_a = positive_option(args, "--habituation-a", o.habituation_a);
  if (auto v = args.get("--competition"))
    o.competition_iterations = *int_option(args, "--competition", 0, 20);
  o.blur_deg = non_negative_option(args, "--blur", o.blur_deg);
  if (o.blur_deg > 90.f) throw UsageError("--blur: expected 0 to 90 degrees");
  o.centre_sigma = positive_option(args, "--centre-sigma", o.centre_sigma, 100.0);
  o.calibration_gamma = positive_option(args, "--calibration", o.calibration_gamma, 10.0);
  o.motion_surround = positive_option(args, "--motion-surround", o.motion_surround, 100.0);
  if (auto v = args.get("--object-pooling"))
    o.object_pooling = float(parse_number_from("--object-pooling", *v, 0.0, 1.0));
  if (classic)
    for (const char* name : {"--competition", "--blur", "--centre-sigma", "--calibration",
                             "--motion-surround", "--object-pooling"})
      if (args.has(name))
        throw UsageError(std::string(name) + " applies to --model attention, not classic");
  return o;
}

std::span<const OptionSpec> saliency_model_option_specs() { return kModelOptions; }

selective::AllocationOptions::Curve parse_curve_option(const ParsedArgs& args) {
  const auto c = args.get("--curve");
  if (!c || *c == "linear") return selective::AllocationOptions::Curve::kLinear;
  if (*c == "sqrt") return selective::AllocationOptions::Curve::kSqrt;
  throw UsageError("--curve: expected linear or sqrt, got \"" + *c + "\"");
}

}  // namespace sel::app
