#include "saliency/saliency.h"

#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

#include "core/timing.h"
#include "saliency/engine_impl.h"

namespace sel::saliency {

using namespace detail;

int channel_index(std::string_view name) {
  for (int i = 0; i < kChannelCount; ++i)
    if (kChannelNames[size_t(i)] == name) return i;
  return -1;
}

std::string_view state_name(ChannelState s) {
  switch (s) {
    case ChannelState::kComputed: return "computed";
    case ChannelState::kZeroWeight: return "weight 0";
    case ChannelState::kStill: return "still frame";
    case ChannelState::kNoInput: return "no input";
    case ChannelState::kImageTooSmall: return "image too small";
    case ChannelState::kNotInModel: return "not in the classic model";
  }
  return "?";
}

namespace {

bool positive(float v) { return std::isfinite(v) && v > 0.f; }

}  // namespace

Options Options::classic() {
  Options o;
  o.model = Model::kClassic;
  o.weights = {1, 1, 1, 1, 0, 1, 1, 1, 0};
  o.habituation_h = 8.f;
  return o;
}

void validate(const Options& o) {
  float total = 0.f;
  for (int i = 0; i < kChannelCount; ++i) {
    const float w = o.weights[size_t(i)];
    require(std::isfinite(w) && w >= 0.f, "saliency: the weight of " +
                                              std::string(kChannelNames[size_t(i)]) +
                                              " must be a finite number >= 0");
    total += w;
  }
  require(total > 0.f, "saliency: at least one channel needs a weight above 0");
  require(positive(o.exposure), "saliency: exposure must be > 0");
  require(std::isfinite(o.noise_floor) && o.noise_floor > 0.f,
          "saliency: noise floor must be > 0");
  require(positive(o.view_angle) && o.view_angle < 360.f,
          "saliency: view angle must be in (0, 360) degrees");
  require(std::isfinite(o.degrees_per_pixel) && o.degrees_per_pixel >= 0.f,
          "saliency: degrees per pixel must be >= 0 (0: from the view angle)");
  require(positive(o.fps), "saliency: fps must be > 0");
  require(std::isfinite(o.stationary) && o.stationary >= 0.f,
          "saliency: the stationary threshold must be >= 0 deg/s");
  require(positive(o.motion_m) && positive(o.motion_a), "saliency: motion m and A_M must be > 0");
  require(positive(o.depth_d) && positive(o.depth_a), "saliency: depth d and A_D must be > 0");
  require(std::isfinite(o.depth_unit) && o.depth_unit >= 0.f,
          "saliency: depth unit must be >= 0 (0: the frame's depth range)");
  require(positive(o.habituation_h) && positive(o.habituation_a),
          "saliency: habituation h and A_H must be > 0");
  require(o.competition_iterations >= 0 && o.competition_iterations <= 20,
          "saliency: competition iterations must be 0 to 20");
  require(std::isfinite(o.blur_deg) && o.blur_deg >= 0.f && o.blur_deg <= 90.f,
          "saliency: the final blur must be 0 to 90 degrees");
  require(positive(o.centre_sigma), "saliency: the centre prior's sigma must be > 0");
  require(positive(o.calibration_gamma) && o.calibration_gamma <= 10.f,
          "saliency: the calibration gamma must be in (0, 10]");
  require(positive(o.motion_surround), "saliency: the motion surround must be > 0");
  require(std::isfinite(o.object_pooling) && o.object_pooling >= 0.f && o.object_pooling <= 1.f,
          "saliency: object pooling must be 0 to 1");
}

float tonemap_display(float linear, float exposure) {
  return tonemap_fast(linear, exposure);
}

float motion_saliency(float v, const Options& o) {
  if (!(v >= o.stationary)) return 0.f;
  return exp_neg(v * v * falloff_k(o.motion_a, o.motion_m));
}

float depth_saliency(float d, const Options& o) {
  return exp_neg(d * d * falloff_k(o.depth_a, o.depth_d));
}

float habituation_saliency(float t, const Options& o) {
  return exp_neg(t * t * falloff_k(o.habituation_a, o.habituation_h));
}

Engine::Engine() : impl_(std::make_unique<Impl>()) {}
Engine::~Engine() = default;

void Engine::compute(const Input& in, const Options& o, Maps* out_ptr, Stats* stats_ptr) {
  validate(o);
  const auto t_start = std::chrono::steady_clock::now();
  const int W = in.width, H = in.height;
  require(W > 0 && H > 0, "saliency: image size must be positive");
  const size_t N = size_t(W) * size_t(H);
  auto check_size = [&](size_t n, const char* what) {
    require(n == 0 || n == N, std::string("saliency: the ") + what + " buffer has " +
                                  std::to_string(n) + " pixels, the image " + std::to_string(N));
  };
  check_size(in.rgb.size(), "colour");
  check_size(in.depth.size(), "depth");
  check_size(in.motion.size(), "motion");
  check_size(in.object_id.size(), "object id");

  Maps& out = *out_ptr;
  Stats st;
  out.width = W;
  out.height = H;
  auto wants = [&](Channel c) { return o.weights[size_t(c)] > 0.f; };
  auto& state = st.state;
  for (int c = 0; c < kChannelCount; ++c)
    state[size_t(c)] = wants(Channel(c)) ? ChannelState::kComputed : ChannelState::kZeroWeight;
  auto set_state = [&](Channel c, ChannelState s) {
    if (state[size_t(c)] == ChannelState::kComputed) state[size_t(c)] = s;
  };
  const bool attention = o.model == Model::kAttention;
  if (!attention) {
    set_state(Channel::kSpectral, ChannelState::kNotInModel);
    set_state(Channel::kCentre, ChannelState::kNotInModel);
  }

  // Which image-space work exists.
  int levels = 1;
  while (levels < kMaxLevels && (W >> levels) >= 1 && (H >> levels) >= 1) ++levels;
  st.pyramid_levels = levels;
  int pairs[6][2], n_pairs = 0;
  for (const auto& p : kPairs)
    if (p[1] < levels) {
      pairs[n_pairs][0] = p[0];
      pairs[n_pairs][1] = p[1];
      ++n_pairs;
    }
  st.pairs_used = n_pairs;
  // The attention model's working level: 3 (1/8 of the size), or the coarsest there is.
  const int work = std::min(3, levels - 1);
  for (Channel c : {Channel::kRG, Channel::kBY, Channel::kLuminance, Channel::kEdges,
                    Channel::kSpectral}) {
    if (in.rgb.empty()) set_state(c, ChannelState::kNoInput);
    if (c != Channel::kEdges && c != Channel::kSpectral && n_pairs == 0)
      set_state(c, ChannelState::kImageTooSmall);
    if ((c == Channel::kEdges || c == Channel::kSpectral) && levels < 2)
      set_state(c, ChannelState::kImageTooSmall);
  }
  auto computed = [&](Channel c) { return state[size_t(c)] == ChannelState::kComputed; };
  const bool need_cs =
      computed(Channel::kRG) || computed(Channel::kBY) || computed(Channel::kLuminance);
  const bool need_edges = computed(Channel::kEdges);
  const bool need_spectral = computed(Channel::kSpectral);
  // The attention model always works on the opponent planes.
  const bool itti = attention || o.opponency == Opponency::kItti;
  // Full-resolution maps: every computed channel in the classic model; in the attention model
  // depth and habituation (they multiply the full-resolution composite), the rest only when
  // asked for.
  auto full_res = [&](Channel c) {
    return computed(c) && (!attention || o.channel_maps || c == Channel::kDepth ||
                           c == Channel::kHabituation);
  };

  for (int c = 0; c < kChannelCount; ++c) {
    ImageF& m = out.channel[size_t(c)];
    if (full_res(Channel(c))) {
      m.width = W;
      m.height = H;
      m.pixels.resize(N);
    } else {
      m.width = m.height = 0;
      m.pixels.clear();
    }
  }

  Frame f{in, o, out, st};
  f.W = W, f.H = H, f.N = N;
  f.attention = attention, f.itti = itti;
  f.levels = levels, f.work = work, f.n_pairs = n_pairs;
  std::memcpy(f.pairs, pairs, sizeof pairs);
  f.need_cs = need_cs, f.need_edges = need_edges, f.need_spectral = need_spectral;

  // The stages, each a member of Impl: the tone-mapped pyramid, centre-surround and edges at
  // full resolution (the classic model), the model-space channels, then a composite.
  impl_->tonemap_pyramid(f);
  const std::array<float, kChannelCount> raw_max = impl_->centre_surround(f);
  impl_->model_space(f);

  if (attention) {
    const auto t0 = std::chrono::steady_clock::now();
    attention_composite(in, o, work, pairs, n_pairs, &st, &out);
    st.composite_s = seconds_since(t0);
    st.total_s = seconds_since(t_start);
    if (stats_ptr) *stats_ptr = st;
    return;
  }

  impl_->classic_composite(f, raw_max);
  st.total_s = seconds_since(t_start);
  if (stats_ptr) *stats_ptr = st;
}

}  // namespace sel::saliency
