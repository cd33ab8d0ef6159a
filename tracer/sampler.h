// Per-pixel stratified sample points: shuffled, Owen-scrambled Sobol (0,2)-sequences, one 2D
// pattern per dimension pair (Burley 2020, "Practical Hash-based Owen Scrambling", JCGT 9(4)).
//
// Why this: the first 2^k points of each pattern form a (0,k,2)-net, so any count n in 1..16 is
// stratified (each of the 2^floor(log2 n) strata of every elementary partition gets one or two
// points); the hash-based scramble needs no tables or state per pixel, so every sample is a pure
// function of (seed, frame, pixel, sample index, dimension): renders are identical whatever the
// thread count or tile order.
#pragma once

#include <array>
#include <cstdint>

#include "core/math.h"

namespace sel {

inline uint32_t reverse_bits(uint32_t x) {
  x = ((x >> 1) & 0x55555555U) | ((x & 0x55555555U) << 1);
  x = ((x >> 2) & 0x33333333U) | ((x & 0x33333333U) << 2);
  x = ((x >> 4) & 0x0f0f0f0fU) | ((x & 0x0f0f0f0fU) << 4);
  return __builtin_bswap32(x);
}

// Good 32-bit integer hash (Wellons' "lowbias32").
inline uint32_t hash_u32(uint32_t x) {
  x ^= x >> 16;
  x *= 0x7feb352dU;
  x ^= x >> 15;
  x *= 0x846ca68bU;
  x ^= x >> 16;
  return x;
}

inline uint32_t hash_combine(uint32_t seed, uint32_t v) {
  return seed ^ (hash_u32(v) + 0x9e3779b9U + (seed << 6) + (seed >> 2));
}

// Bit i of the result depends only on bits <= i of x: a random Owen scramble when applied to
// bit-reversed values.
inline uint32_t laine_karras_permutation(uint32_t x, uint32_t seed) {
  x += seed;
  x ^= x * 0x6c50b47cU;
  x ^= x * 0xb82f1e52U;
  x ^= x * 0xc7afe638U;
  x ^= x * 0x8d22f6e6U;
  return x;
}

inline uint32_t nested_uniform_scramble(uint32_t x, uint32_t seed) {
  return reverse_bits(laine_karras_permutation(reverse_bits(x), seed));
}

namespace detail {
// Sobol dimension 1 (primitive polynomial x + 1): direction numbers v_k = v_{k-1} ^ (v_{k-1} >> 1),
// folded into 8 lookup tables of 4 index bits each.
struct SobolDim1Tables {
  std::array<std::array<uint32_t, 16>, 8> t{};
  SobolDim1Tables() {
    uint32_t v[32];
    v[0] = 0x80000000U;
    for (int k = 1; k < 32; ++k) v[k] = v[k - 1] ^ (v[k - 1] >> 1);
    for (int nib = 0; nib < 8; ++nib)
      for (uint32_t bits = 0; bits < 16; ++bits) {
        uint32_t r = 0;
        for (int b = 0; b < 4; ++b)
          if (bits & (1U << b)) r ^= v[nib * 4 + b];
        t[nib][bits] = r;
      }
  }
};
inline const SobolDim1Tables kSobolDim1;
}  // namespace detail

inline uint32_t sobol_dim0(uint32_t index) { return reverse_bits(index); }

inline uint32_t sobol_dim1(uint32_t index) {
  uint32_t r = 0;
  for (int nib = 0; nib < 8 && index; ++nib, index >>= 4) r ^= detail::kSobolDim1.t[nib][index & 15];
  return r;
}

inline float u32_to_unit_float(uint32_t x) { return float(x >> 8) * 0x1p-24f; }  // in [0, 1)

// Point `index` of the 2D pattern identified by `seed`.
inline vec2 sobol_2d(uint32_t index, uint32_t seed) {
  const uint32_t i = nested_uniform_scramble(index, seed);
  const uint32_t x = nested_uniform_scramble(sobol_dim0(i), hash_combine(seed, 0x68bc21ebU));
  const uint32_t y = nested_uniform_scramble(sobol_dim1(i), hash_combine(seed, 0x02e5be93U));
  return {u32_to_unit_float(x), u32_to_unit_float(y)};
}

// The sample stream of one pixel sample: dimension pairs drawn in order.
class PixelSampler {
 public:
  PixelSampler(uint32_t pixel_seed, uint32_t sample_index)
      : pixel_seed_(pixel_seed), index_(sample_index) {}

  vec2 next_2d() { return sobol_2d(index_, hash_combine(pixel_seed_, dim_++)); }

 private:
  uint32_t pixel_seed_;
  uint32_t index_;
  uint32_t dim_ = 0;
};

inline uint32_t pixel_seed(uint32_t seed, uint32_t frame, uint32_t x, uint32_t y) {
  return hash_combine(hash_combine(hash_combine(hash_u32(seed), frame), x), y);
}

}  // namespace sel
