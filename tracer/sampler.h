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

#if defined(__GFNI__)
#include <immintrin.h>
#endif

#include "core/math.h"

namespace sel {

inline uint32_t reverse_bits_portable(uint32_t x) {
  x = ((x >> 1) & 0x55555555U) | ((x & 0x55555555U) << 1);
  x = ((x >> 2) & 0x33333333U) | ((x & 0x33333333U) << 2);
  x = ((x >> 4) & 0x0f0f0f0fU) | ((x & 0x0f0f0f0fU) << 4);
  return __builtin_bswap32(x);
}

// Bit reversal is a third of the sampler's instructions; GFNI reverses every byte in one
// instruction (the affine matrix with byte j = 1 << j maps bit k to bit 7 - k).
#if defined(__GFNI__)
inline uint32_t reverse_bits(uint32_t x) {
  const __m128i r = _mm_gf2p8affine_epi64_epi8(_mm_cvtsi32_si128(int(x)),
                                               _mm_set1_epi64x(0x8040201008040201LL), 0);
  return __builtin_bswap32(uint32_t(_mm_cvtsi128_si32(r)));
}
#else
inline uint32_t reverse_bits(uint32_t x) { return reverse_bits_portable(x); }
#endif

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

namespace detail {
// Sobol dimension 1 (primitive polynomial x + 1) has direction numbers
// v_k = v_{k-1} ^ (v_{k-1} >> 1). Sample indices are below 256 (counts are 8-bit), so both
// dimensions of the first 256 points fit in tables, kept bit-reversed: the Owen scramble works
// on reversed values, which saves two bit reversals per coordinate.
struct SobolTables {
  uint8_t rev8[256];
  uint32_t rev8_32[256];  // rev8 widened, for vectorised gathers
  uint32_t dim1_reversed[256];
  SobolTables() {
    uint32_t v[8];
    v[0] = 0x80000000U;
    for (int k = 1; k < 8; ++k) v[k] = v[k - 1] ^ (v[k - 1] >> 1);
    for (uint32_t i = 0; i < 256; ++i) {
      rev8[i] = uint8_t(reverse_bits(i) >> 24);
      rev8_32[i] = rev8[i];
      uint32_t r = 0;
      for (int b = 0; b < 8; ++b)
        if (i & (1U << b)) r ^= v[b];
      dim1_reversed[i] = reverse_bits(r);
    }
  }
};
inline const SobolTables kSobol;
}  // namespace detail

constexpr uint32_t kMaxSamplesPerPixel = 256;

inline float u32_to_unit_float(uint32_t x) { return float(x >> 8) * 0x1p-24f; }  // in [0, 1)

// Point `index` (< 256) of the 2D pattern identified by `seed`: Burley's shuffled, Owen-scrambled
// Sobol (0,2)-sequence, specialised to 8-bit indices.
inline vec2 sobol_2d(uint32_t index, uint32_t seed) {
  const detail::SobolTables& t = detail::kSobol;
  // Shuffle: nested uniform scramble of the index; only its low 8 bits matter.
  const uint32_t shuffled_rev = laine_karras_permutation(uint32_t(t.rev8[index & 255]) << 24, seed);
  const uint32_t i = t.rev8[shuffled_rev >> 24];
  // Dimension 0 is the radical inverse of i, whose reversal is i itself.
  // The coordinates' scramble seeds are odd multiples of the (already hashed) pattern seed:
  // distinct, and as random as the seed, without two more hashes.
  const uint32_t x = reverse_bits(laine_karras_permutation(i, seed * 0x9e3779b9U + 0x68bc21ebU));
  const uint32_t y =
      reverse_bits(laine_karras_permutation(t.dim1_reversed[i], seed * 0x85ebca6bU + 0x02e5be93U));
  return {u32_to_unit_float(x), u32_to_unit_float(y)};
}

// sobol_2d for the 16 (or fewer) samples of a pixel that share one pattern seed, written so
// that the compiler vectorises it across the samples (table lookups become gathers). Same values
// as sobol_2d. `index_rev` is reverse_bits(index & 255), fixed for a sample, so made once.
inline void sobol_2d_lanes(const uint32_t* index_rev, uint32_t seed, int n, float* x, float* y) {
  const detail::SobolTables& t = detail::kSobol;
  const uint32_t seed_x = seed * 0x9e3779b9U + 0x68bc21ebU;
  const uint32_t seed_y = seed * 0x85ebca6bU + 0x02e5be93U;
  for (int k = 0; k < n; ++k) {
    const uint32_t i = t.rev8_32[laine_karras_permutation(index_rev[k], seed) >> 24];
    x[k] = u32_to_unit_float(reverse_bits_portable(laine_karras_permutation(i, seed_x)));
    y[k] = u32_to_unit_float(
        reverse_bits_portable(laine_karras_permutation(t.dim1_reversed[i], seed_y)));
  }
}

// The same with a pattern seed per lane (lanes of different pixels): lane k equals
// sobol_2d_lanes with seed seeds[k].
inline void sobol_2d_lanes_seeded(const uint32_t* index_rev, const uint32_t* seeds, int n,
                                  float* x, float* y) {
  const detail::SobolTables& t = detail::kSobol;
  for (int k = 0; k < n; ++k) {
    const uint32_t seed = seeds[k];
    const uint32_t seed_x = seed * 0x9e3779b9U + 0x68bc21ebU;
    const uint32_t seed_y = seed * 0x85ebca6bU + 0x02e5be93U;
    const uint32_t i = t.rev8_32[laine_karras_permutation(index_rev[k], seed) >> 24];
    x[k] = u32_to_unit_float(reverse_bits_portable(laine_karras_permutation(i, seed_x)));
    y[k] = u32_to_unit_float(
        reverse_bits_portable(laine_karras_permutation(t.dim1_reversed[i], seed_y)));
  }
}

// A plain hashed uniform per sample, for decisions that gain little from stratification (lobe
// choice, Russian roulette): a fraction of the cost of a stratified pair.
inline void unstratified_lanes(const uint32_t* index, uint32_t seed, int n, float* u) {
  for (int k = 0; k < n; ++k) u[k] = u32_to_unit_float(hash_u32(seed ^ (index[k] * 0x9e3779b9U)));
}

inline void unstratified_lanes_seeded(const uint32_t* index, const uint32_t* seeds, int n,
                                      float* u) {
  for (int k = 0; k < n; ++k)
    u[k] = u32_to_unit_float(hash_u32(seeds[k] ^ (index[k] * 0x9e3779b9U)));
}

// The random numbers of one pixel sample. Every decision on a path has a fixed dimension
// (camera jitter 0, then kDimsPerVertex per vertex), so samples of a pixel stay stratified
// against each other vertex by vertex even when one path skips a decision another makes.
// A dimension's pattern seed depends on the pixel and the dimension only (PixelDims), so a
// sample's numbers do not depend on which other samples share its packet.
constexpr uint32_t kDimsPerVertex = 4;

struct PixelDims {
  uint32_t pixel_seed;
  uint32_t seed(uint32_t dim) const { return hash_combine(pixel_seed, dim); }
  static uint32_t vertex_dim(int depth, uint32_t slot) {
    return 1 + uint32_t(depth) * kDimsPerVertex + slot;
  }
};

inline uint32_t pixel_seed(uint32_t seed, uint32_t frame, uint32_t x, uint32_t y) {
  return hash_combine(hash_combine(hash_combine(hash_u32(seed), frame), x), y);
}

}  // namespace sel
