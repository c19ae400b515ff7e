// SPDX-License-Identifier: Apache-2.0
// Wiener bound for ANC (§6): the least mean-square residual a two-rate
// controller of the configured lengths can reach at one node,
//     J_min = E[d²] − pᵀ R⁻¹ p,
// with R = E[r rᵀ], p = E[r d] over the filtered two-rate regressor
// r(n) = [x'(n); u'(n)] (built with the true secondary path s). Estimated from
// a record and solved with Eigen. Set-up/analysis code, not the audio path.
#pragma once

#include <cmath>
#include <cstddef>
#include <span>
#include <vector>

#include "anc/engine/engine.hpp"

namespace anc {

struct WienerResult {
  double d_power = 0.0;       // E[d²]
  double floor_power = 0.0;   // J_min
  std::vector<double> theta;  // optimal [w; h]
  /// Attenuation at the floor, 10·log10(J_min / E[d²]) (negative = quieter).
  double attenuation_db() const { return 10.0 * std::log10(floor_power / d_power); }
};

/// `config` supplies M1, M2, Δ, δ and the decimator; `secondary` is s for this
/// node. `skip` leading samples are left out of the averages (start-up).
WienerResult anc_wiener_floor(std::span<const double> x, std::span<const double> d, std::span<const double> secondary,
                              const EngineConfig& config, std::size_t skip = 0);

/// The multichannel Wiener floor of the coupled plant (SPEC §12): with
/// θ = (w_1, h_1, …, w_N, h_N) and r_l(n) = (x'_l1, u'_l1, …, x'_lN, u'_lN)
/// built with the true paths s_lk, the solution of
/// (Σ_l E[r_l r_lᵀ]) θ° = Σ_l E[r_l d_l]; d_power = Σ_l E[d_l²] and
/// floor_power = Σ_l E[(d_l − θ°ᵀ r_l)²]. `x` is the shared reference, `d`
/// the N primary records, `secondary_matrix` the N² rows l·N + k.
WienerResult coupled_wiener_floor(std::span<const double> x, const std::vector<std::vector<double>>& d,
                                  const std::vector<std::vector<double>>& secondary_matrix, const EngineConfig& config,
                                  std::size_t skip = 0);

}  // namespace anc
