// float -> IEEE 754 binary16 for tables uploaded as half floats (the renderer's LH table
// where the CPU lacks F16C; the tests compare it with the hardware conversion).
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

}  // namespace prt
