// float <-> IEEE 754 binary16: tables uploaded as half floats (the renderer's LH table where
// the CPU lacks F16C; the tests compare it with the hardware conversion), and half data of a
// bundle widened for a float32 buffer (a vertex set's visibility).
#pragma once

#include <cstdint>
#include <cstring>

namespace prt {

// IEEE 754 binary32 -> binary16, round to nearest even (the LH values are finite; overflow
// goes to infinity and tiny values to the subnormals, as a hardware conversion would).
inline std::uint16_t float_to_half(float value) {
  std::uint32_t bits;
  std::memcpy(&bits, &value, 4);
  const std::uint32_t sign = (bits >> 16) & 0x8000u;
  const std::uint32_t magnitude = bits & 0x7FFFFFFFu;
  if (magnitude >= 0x47800000u) return std::uint16_t(sign | (magnitude > 0x7F800000u ? 0x7E00u : 0x7C00u));
  if (magnitude < 0x38800000u) {  // subnormal half (or zero): align the mantissa, then round
    const std::uint32_t shift = 113u - (magnitude >> 23);
    if (shift > 24u) return std::uint16_t(sign);
    const std::uint32_t mantissa = (magnitude & 0x7FFFFFu) | 0x800000u;
    std::uint32_t half = mantissa >> (shift + 13u);
    const std::uint32_t rest = mantissa & ((1u << (shift + 13u)) - 1u), halfway = 1u << (shift + 12u);
    if (rest > halfway || (rest == halfway && (half & 1u))) ++half;
    return std::uint16_t(sign | half);
  }
  std::uint32_t half = ((magnitude - 0x38000000u) >> 13);
  const std::uint32_t rest = magnitude & 0x1FFFu;
  if (rest > 0x1000u || (rest == 0x1000u && (half & 1u))) ++half;
  return std::uint16_t(sign | half);
}

// IEEE 754 binary16 -> binary32, exact (every half is a float); NaNs keep their payload's top bits.
inline float half_to_float(std::uint16_t half) {
  const std::uint32_t sign = std::uint32_t(half & 0x8000u) << 16;
  const std::uint32_t exponent = (half >> 10) & 0x1Fu;
  std::uint32_t mantissa = half & 0x3FFu, bits;
  if (exponent == 0x1Fu) {
    bits = sign | 0x7F800000u | (mantissa << 13);
  } else if (exponent != 0) {
    bits = sign | ((exponent + 112u) << 23) | (mantissa << 13);  // rebias 15 -> 127
  } else if (mantissa == 0) {
    bits = sign;
  } else {  // subnormal m 2^-24: shift the leading one up to bit 10, lowering the exponent as it goes
    std::uint32_t shift = 0;
    while (!(mantissa & 0x400u)) mantissa <<= 1, ++shift;
    bits = sign | ((113u - shift) << 23) | ((mantissa & 0x3FFu) << 13);
  }
  float value;
  std::memcpy(&value, &bits, 4);
  return value;
}

}  // namespace prt
