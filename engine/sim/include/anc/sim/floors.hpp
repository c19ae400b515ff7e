// SPDX-License-Identifier: Apache-2.0
// Wiener floors of a network's recording (SPEC §6, for every node and for the
// network): what controllers of the configured lengths (M1, M2, Δ, δ, the
// decimator) can reach through the plant s_k at best.
//   - own floor of node k: J_k,min = E[d_k²] − p_kᵀ R_k⁻¹ p_k, the best any
//     controller of these lengths can do at node k alone (non-cooperative);
//   - common-solution floor: the one (w, h) = θ_c shared by all nodes that
//     minimizes Σ_k J_k(θ), from the joint normal equations
//     (Σ_k R_k) θ_c = Σ_k p_k; node k's residual there is
//     J_k(θ_c) = E[d_k²] − 2 θ_cᵀ p_k + θ_cᵀ R_k θ_c. Consensus diffusion
//     (SPEC §3: all nodes estimate a common w°, h°) converges to it at best.
// R_k = E[r_k r_kᵀ], p_k = E[r_k d_k] over node k's filtered two-rate
// regressor r_k(n) = [x'_k(n); u'_k(n)] (built with the plant s_k), averaged
// over the frames [skip, skip + max_frames) of the record, fed in blocks so
// that a long file costs no more than that. Rank-k updates of `batch` rows at
// a time (Eigen): about N·(M1 + M2)²·frames/2 multiply-adds in all.
//
// Analysis code (allocates, Eigen), not the audio path.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "anc/engine/engine.hpp"

namespace anc {

struct NetworkFloors {
  std::size_t skip = 0;              // frames left out at the start (the regressors fill)
  std::uint64_t frames = 0;          // frames averaged
  std::vector<double> d_power;       // E[d_k²]
  std::vector<double> own;           // J_k,min
  std::vector<double> common;        // J_k(θ_c)
  std::vector<double> theta_common;  // θ_c = [w; h]

  /// 10·log10(J / E[d²]) of node k (negative = quieter).
  double own_db(std::size_t k) const { return 10.0 * std::log10(own[k] / d_power[k]); }
  double common_db(std::size_t k) const { return 10.0 * std::log10(common[k] / d_power[k]); }
  /// The network's: 10·log10(Σ_k J_k / Σ_k E[d_k²]).
  double own_network_db() const;
  double common_network_db() const;
};

class NetworkFloorEstimator {
 public:
  /// `config` supplies the nodes, M1, M2, Δ, δ, the decimator and the plant
  /// (EngineConfig::secondary: one row per node or one shared).
  NetworkFloorEstimator(const EngineConfig& config, std::size_t skip, std::uint64_t max_frames);
  ~NetworkFloorEstimator();
  NetworkFloorEstimator(const NetworkFloorEstimator&) = delete;
  NetworkFloorEstimator& operator=(const NetworkFloorEstimator&) = delete;

  /// The next `frames` samples of node k's x_k and d_k (every node is fed
  /// the same frames in turn). Frames beyond skip + max_frames are ignored.
  void add(std::size_t k, std::span<const double> x, std::span<const double> d);
  /// true once every node has had skip + max_frames frames.
  bool complete() const;
  /// The frames before skip: the longest regressor history (decimator,
  /// model and the two branches' spans), for a config.
  static std::size_t startup_frames(const EngineConfig& config);

  /// Solves the normal equations; throws std::invalid_argument when no
  /// frame after `skip` was seen.
  NetworkFloors solve() const;

 private:
  struct State;
  std::unique_ptr<State> s_;
};

}  // namespace anc
