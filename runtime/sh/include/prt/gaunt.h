// Triple-product (Gaunt) tensor of the real SH of sh.h and the products built on it.
//
//     Γ_ijk = ∫ y_i y_j y_k dw
//
// Computed once per process up to kMaxShOrder, in double, by the product rule of
// quadrature.h that is exact for degree 3 (kMaxShOrder - 1). The integrand separates
// into polar and azimuthal factors, so each entry is a Gauss-Legendre sum over z of
// three polar factors times a uniform-rule sum over p of three azimuthal factors;
// both rules are exact for the degrees involved. Values below 1e-12 are snapped to
// zero. Only unique entries i <= j <= k are stored; Γ is symmetric in its indices.
//
// Selection rules (not assumed by the computation; the tests check them): an entry is
// non-zero only if l_i + l_j + l_k is even, the bands satisfy the triangle
// inequality, and the |m| satisfy one of |m_a| = |m_b| + |m_c| with an even count of
// negative m.
//
// Products. The projection of f g onto order C is
//     (f * g)_i = Σ_jk Γ_ijk f_j g_k,    i < C^2
// and the product matrix of f maps g to that projection:
//     M_f[i][k] = Σ_j Γ_ijk f_j,        i < C^2 (output), k < B^2 (input), j < A^2 (f).
// The product of orders A and B has band <= A + B - 2, so C = A + B - 1 loses nothing.
#pragma once

#include <cstdint>
#include <vector>

namespace prt {

struct GauntEntry {
  std::uint16_t i, j, k;  // i <= j <= k
  double value;
};

struct GauntTensor {
  int order = 0;
  std::vector<GauntEntry> entries;  // sorted by (k, i, j): a prefix holds every lower order
  // entries[0 .. order_end[N]) are exactly those with k < N^2.
  std::vector<std::size_t> order_end;
};

// Calls visit(a, b, c, value) once for each distinct permutation (a, b, c) of a unique
// entry's indices with a < limit_a, b < limit_b, c < limit_c: the full symmetric tensor
// restricted to those ranges, from the unique entries.
template <class Visit>
void gaunt_for_each_permutation(const GauntEntry& entry, int limit_a, int limit_b, int limit_c, Visit&& visit) {
  const int x = entry.i, y = entry.j, z = entry.k;
  const int permutations[6][3] = {{x, y, z}, {x, z, y}, {y, x, z}, {y, z, x}, {z, x, y}, {z, y, x}};
  for (int p = 0; p < 6; ++p) {
    bool repeated = false;
    for (int q = 0; q < p && !repeated; ++q)
      repeated = permutations[q][0] == permutations[p][0] && permutations[q][1] == permutations[p][1] &&
                 permutations[q][2] == permutations[p][2];
    if (repeated) continue;
    const int a = permutations[p][0], b = permutations[p][1], c = permutations[p][2];
    if (a < limit_a && b < limit_b && c < limit_c) visit(a, b, c, entry.value);
  }
}

// The cached tensor up to kMaxShOrder (computed on first use, thread-safe).
const GauntTensor& gaunt_tensor();

// Unique entries with all indices below order^2 (a prefix of gaunt_tensor().entries).
std::size_t gaunt_entry_count(int order);

// out (out_order^2) = projection of f (order_f) times g (order_g) onto out_order.
void sh_product(const double* f, int order_f, const double* g, int order_g, int out_order,
                double* out);

// M_f (out_order^2 x in_order^2, row-major), f of order_f.
void sh_product_matrix(const double* f, int order_f, int out_order, int in_order, double* out);

}  // namespace prt
