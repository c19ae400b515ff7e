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

}  // namespace anc
