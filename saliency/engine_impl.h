// The engine's state between its stages (internal to saliency/): one compute call's frame,
// the attention model's working grid, and Engine::Impl, the stages and their reused buffers.
// The stages live by model: features.cpp (tone map, pyramid, centre-surround, model space),
// classic.cpp (the paper's composite), attention_model.cpp (the attention model's channels
// and composite); saliency.cpp wires them (Engine::compute).
#pragma once

#include <tbb/enumerable_thread_specific.h>

#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "saliency/attention.h"
#include "saliency/kernels.h"
#include "saliency/saliency.h"

namespace sel::saliency {

using detail::Planes;
using detail::kMaxLevels;
using attention::Taps;

// A bad option or input: std::invalid_argument with `what`.
inline void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument(what);
}

// One compute call: its input, options and outputs, the pyramid's levels and centre-surround
// pairs, and which channels are computed (Stats::state).
struct Frame {
  const Input& in;
  const Options& o;
  Maps& out;
  Stats& st;
  int W = 0, H = 0;
  size_t N = 0;
  bool attention = false;
  bool itti = false;  // Itti's opponent planes (always in the attention model)
  int levels = 1, work = 0, n_pairs = 0;
  int pairs[6][2] = {};
  bool need_cs = false, need_edges = false, need_spectral = false;

  bool computed(Channel c) const { return st.state[size_t(c)] == ChannelState::kComputed; }
  void set_state(Channel c, ChannelState s) {
    if (computed(c)) st.state[size_t(c)] = s;
  }
};

// The attention model's working grid: level wl of the pyramid, ww x wh = wn cells; edges and
// the spectral residual read level el.
struct AttentionGrid {
  const Input& in;
  const Options& o;
  Stats* st;
  int W = 0;
  int wl = 0, ww = 1, wh = 1, el = 0;
  size_t wn = 1;
  const int (*pairs)[2] = nullptr;
  int n_pairs = 0;
};

struct Engine::Impl {
  // The stages of Engine::compute.
  void tonemap_pyramid(Frame& f);
  std::array<float, kChannelCount> centre_surround(Frame& f);  // the maps' raw maxima
  void model_space(Frame& f);
  void classic_composite(Frame& f, const std::array<float, kChannelCount>& raw_max);
  // The attention model's channels on its working grid (Engine::attention_composite).
  void attention_features(const AttentionGrid& g);  // colour and luminance contrasts
  void attention_edges(const AttentionGrid& g);
  void attention_spectral(const AttentionGrid& g);
  void attention_motion(const AttentionGrid& g);  // relative motion

  Planes level[kMaxLevels];  // level 0 is not kept: its rows are filtered as they are made
  Planes tmp;                // the downsampling's intermediate
  Planes up[kMaxLevels];     // level L upsampled in x: full width, level height
  Planes edges_level;        // Sobel of level 1's luminance (plane 0)
  Planes edges_up;
  Taps taps[kMaxLevels];
  std::vector<float> lum1;   // level 1's luminance (printed opponency keeps R, G, B)
  std::vector<float> cells;  // itti_factor's
  std::vector<float> model_sum;  // Combination::kModulate's model-space mean
  struct Scratch {
    std::vector<float> rows;     // per level and plane, one full-width row
    std::vector<float> display;  // one input row, tone-mapped, three planes
    std::vector<float> band;     // a band's input rows filtered in x, three planes
  };
  tbb::enumerable_thread_specific<Scratch> scratch;
  std::vector<float> habituation_of_object;
  // Attention model: per channel, its map at the working level; the pair maps; the composite
  // at the working level; relative motion; per-object sums for pooling.
  std::vector<float> att[kChannelCount];
  std::vector<float> pair_maps;
  std::vector<float> work_map, motion_x, motion_y;
  float depth_background = 0.f;  // S_D of the farthest visible depth
  std::vector<double> object_sum;
  std::vector<uint64_t> object_count;
  tbb::enumerable_thread_specific<attention::Scratch> att_scratch;
  std::vector<float> up_x;  // a working-level map upsampled in x
  std::vector<float> edge_map, motion_surround;
};

}  // namespace sel::saliency
