// The limits every stage agrees on, defined once: the baker, the LH table, the renderer, the
// bundle readers (C++ and, through prt._runtime, Python) and the cooker's manifest checks.
#pragma once

namespace prt {

// Visibility order N of the baked SH (N^2 coefficients per texel). Order 2 is the smallest
// that carries a direction; order 8 (64 coefficients) is the largest the LH table's
// texture layers and the bundle reader accept.
inline constexpr int kMinVisibilityOrder = 2;
inline constexpr int kMaxVisibilityOrder = 8;

// Orders N_H of the clamped cosine in the LH table: the odd orders, since the cosine's
// even bands above 0 vanish (clamped_cosine.h), so 4 adds nothing over 3, 6 nothing over 5.
inline constexpr int kCosineOrders[] = {3, 5, 7};
inline constexpr int kMaxCosineOrder = 7;
constexpr bool is_cosine_order(int order) { return order == 3 || order == 5 || order == 7; }

// Texels per side of any texture or lightmap in a bundle (and the cooker's lightmaps).
inline constexpr int kMaxTextureSize = 16384;

}  // namespace prt
