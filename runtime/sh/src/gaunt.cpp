#include "prt/gaunt.h"

#include <algorithm>
#include <cmath>
#include <mutex>

#include "prt/quadrature.h"
#include "prt/sh.h"

namespace prt {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kSnap = 1e-12;

GauntTensor compute_gaunt_tensor() {
  const int order = kMaxShOrder;
  const int count = order * order;
  const SphereQuadrature quadrature = sphere_quadrature(3 * (order - 1));
  const int polar_nodes = quadrature.polar_count;
  const int azimuth_nodes = quadrature.azimuth_count;
  const int polar_terms = order * (order + 1) / 2;
  const int azimuth_terms = 2 * order - 1;

  // polar_raw[t][node] = polar factor t = (l, |m|) at node; polar_weighted also
  // carries the Gauss-Legendre weight, so a triple sum is Σ weighted * raw * raw.
  std::vector<double> polar_raw(std::size_t(polar_terms) * polar_nodes);
  std::vector<double> polar_weighted(polar_raw.size());
  std::vector<double> factors(polar_terms);
  for (int node = 0; node < polar_nodes; ++node) {
    const double z = quadrature.polar.nodes[node];
    sh_polar_factors(order, z, std::sqrt(std::max(0.0, 1.0 - z * z)), factors.data());
    for (int t = 0; t < polar_terms; ++t) {
      polar_raw[std::size_t(t) * polar_nodes + node] = factors[t];
      polar_weighted[std::size_t(t) * polar_nodes + node] = factors[t] * quadrature.polar.weights[node];
    }
  }

  // ∫ azimuthal(a) azimuthal(b) azimuthal(c) dp for every signed (a, b, c) by the
  // uniform rule, stored at (a, b, c) + order - 1.
  std::vector<double> azimuth_values(std::size_t(azimuth_nodes) * azimuth_terms);
  for (int node = 0; node < azimuth_nodes; ++node) {
    const double phi = 2.0 * kPi * (node + 0.5) / azimuth_nodes;
    for (int m = -(order - 1); m < order; ++m)
      azimuth_values[std::size_t(node) * azimuth_terms + m + order - 1] = sh_azimuthal_factor(m, phi);
  }
  const double azimuth_weight = 2.0 * kPi / azimuth_nodes;
  std::vector<double> azimuth_triple(std::size_t(azimuth_terms) * azimuth_terms * azimuth_terms);
  for (int a = 0; a < azimuth_terms; ++a)
    for (int b = 0; b < azimuth_terms; ++b)
      for (int c = 0; c < azimuth_terms; ++c) {
        double sum = 0.0;
        for (int node = 0; node < azimuth_nodes; ++node) {
          const double* v = &azimuth_values[std::size_t(node) * azimuth_terms];
          sum += v[a] * v[b] * v[c];
        }
        azimuth_triple[(std::size_t(a) * azimuth_terms + b) * azimuth_terms + c] = sum * azimuth_weight;
      }

  std::vector<int> band_of(count), m_of(count), polar_term(count);
  for (int l = 0; l < order; ++l)
    for (int m = -l; m <= l; ++m) {
      band_of[sh_index(l, m)] = l;
      m_of[sh_index(l, m)] = m;
      polar_term[sh_index(l, m)] = sh_polar_index(l, m < 0 ? -m : m);
    }

  GauntTensor tensor;
  tensor.order = order;
  tensor.order_end.assign(order + 1, 0);
  std::vector<double> pair(polar_nodes);
  // k outermost, so the entries of every lower order form a prefix.
  for (int k = 0; k < count; ++k) {
    const double* polar_k = &polar_raw[std::size_t(polar_term[k]) * polar_nodes];
    for (int i = 0; i <= k; ++i) {
      const double* polar_i = &polar_weighted[std::size_t(polar_term[i]) * polar_nodes];
      for (int node = 0; node < polar_nodes; ++node) pair[node] = polar_i[node] * polar_k[node];
      for (int j = i; j <= k; ++j) {
        const double azimuthal =
            azimuth_triple[(std::size_t(m_of[i] + order - 1) * azimuth_terms + m_of[j] + order - 1) *
                               azimuth_terms + m_of[k] + order - 1];
        if (std::fabs(azimuthal) < kSnap) continue;  // exact zero up to rounding
        const double* polar_j = &polar_raw[std::size_t(polar_term[j]) * polar_nodes];
        double sum = 0.0;
        for (int node = 0; node < polar_nodes; ++node) sum += pair[node] * polar_j[node];
        const double value = sum * azimuthal;
        if (std::fabs(value) >= kSnap)
          tensor.entries.push_back({std::uint16_t(i), std::uint16_t(j), std::uint16_t(k), value});
      }
    }
    const int band = band_of[k];
    if (k == (band + 1) * (band + 1) - 1) tensor.order_end[band + 1] = tensor.entries.size();
  }
  return tensor;
}

}  // namespace

const GauntTensor& gaunt_tensor() {
  static GauntTensor tensor;
  static std::once_flag once;
  std::call_once(once, [] { tensor = compute_gaunt_tensor(); });
  return tensor;
}

std::size_t gaunt_entry_count(int order) {
  check_sh_order(order, "gaunt_entry_count");
  return gaunt_tensor().order_end[order];
}

void sh_product(const double* f, int order_f, const double* g, int order_g, int out_order, double* out) {
  check_sh_order(order_f, "sh_product");
  check_sh_order(order_g, "sh_product");
  check_sh_order(out_order, "sh_product");
  const GauntTensor& tensor = gaunt_tensor();
  const int limit = std::max({order_f, order_g, out_order});
  const int out_count = out_order * out_order;
  std::fill(out, out + out_count, 0.0);
  for (std::size_t e = 0; e < tensor.order_end[limit]; ++e)
    gaunt_for_each_permutation(tensor.entries[e], out_count, order_f * order_f, order_g * order_g,
                         [&](int i, int j, int k, double value) { out[i] += value * f[j] * g[k]; });
}

void sh_product_matrix(const double* f, int order_f, int out_order, int in_order, double* out) {
  check_sh_order(order_f, "sh_product_matrix");
  check_sh_order(out_order, "sh_product_matrix");
  check_sh_order(in_order, "sh_product_matrix");
  const GauntTensor& tensor = gaunt_tensor();
  const int limit = std::max({order_f, out_order, in_order});
  const int out_count = out_order * out_order, in_count = in_order * in_order;
  std::fill(out, out + std::size_t(out_count) * in_count, 0.0);
  for (std::size_t e = 0; e < tensor.order_end[limit]; ++e)
    gaunt_for_each_permutation(tensor.entries[e], out_count, order_f * order_f, in_count,
                         [&](int i, int j, int k, double value) {
                           out[std::size_t(i) * in_count + k] += value * f[j];
                         });
}

}  // namespace prt
