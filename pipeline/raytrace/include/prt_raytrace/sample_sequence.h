// Low-discrepancy ray directions: the first two dimensions of the Sobol sequence with
// hash-based nested uniform (Owen) scrambling seeded per texel (Burley 2020, "Practical
// Hash-based Owen Scrambling", after Laine & Karras 2011). Each texel gets its own
// scramble from (texel index, seed), so results depend on neither tile order nor thread
// count. Scrambled (0, 2)-nets keep the stratification of Sobol and make the estimate
// unbiased with variance at most 3 sigma^2 / K for K a power of two (Owen 1997).
#pragma once

#include <cstdint>

namespace prt::raytrace {

inline std::uint32_t reverse_bits(std::uint32_t x) {
  x = ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
  x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
  x = ((x >> 4) & 0x0F0F0F0Fu) | ((x & 0x0F0F0F0Fu) << 4);
  x = ((x >> 8) & 0x00FF00FFu) | ((x & 0x00FF00FFu) << 8);
  return (x >> 16) | (x << 16);
}

// Sobol dimension 0 (van der Corput) and 1, as 32-bit fixed point.
inline std::uint32_t sobol_dimension0(std::uint32_t index) { return reverse_bits(index); }
inline std::uint32_t sobol_dimension1(std::uint32_t index) {
  std::uint32_t result = 0, v = 1u << 31;
  for (; index; index >>= 1, v ^= v >> 1)
    if (index & 1) result ^= v;
  return result;
}

inline std::uint32_t laine_karras_permutation(std::uint32_t x, std::uint32_t seed) {
  x += seed;
  x ^= x * 0x6c50b47cu;
  x ^= x * 0xb82f1e52u;
  x ^= x * 0xc7afe638u;
  x ^= x * 0x8d22f6e6u;
  return x;
}

inline std::uint32_t owen_scramble(std::uint32_t x, std::uint32_t seed) {
  return reverse_bits(laine_karras_permutation(reverse_bits(x), seed));
}

// A well-mixed 32-bit hash (lowbias32, Wellons) for per-texel seeds.
inline std::uint32_t hash32(std::uint32_t x) {
  x ^= x >> 16;
  x *= 0x7feb352du;
  x ^= x >> 15;
  x *= 0x846ca68bu;
  x ^= x >> 16;
  return x;
}

inline float to_unit_float(std::uint32_t x) { return float(x >> 8) * (1.0f / 16777216.0f); }  // [0, 1)

struct TexelSequence {
  std::uint32_t seed0, seed1;
  TexelSequence(std::uint64_t texel, std::uint32_t seed)
      : seed0(hash32(std::uint32_t(texel) ^ hash32(seed ^ 0x9e3779b9u) ^ hash32(std::uint32_t(texel >> 32)))),
        seed1(hash32(seed0 ^ 0x85ebca6bu)) {}
  // Point `index` in [0, 1)^2.
  void point(std::uint32_t index, float* u0, float* u1) const {
    *u0 = to_unit_float(owen_scramble(sobol_dimension0(index), seed0));
    *u1 = to_unit_float(owen_scramble(sobol_dimension1(index), seed1));
  }
};

}  // namespace prt::raytrace
