// SPDX-License-Identifier: Apache-2.0
// Secondary-path identification (`anc identify`): per node k, plays white
// noise u_k of RMS `level` on output y_k and runs NLMS on t_k = −e_k (the
// plant is e = d − s ∗ y, so t = s ∗ u − d and the optimum is ŝ = s).
//
// The coupled plant (SPEC §12, `matrix`): every speaker reaches every mic,
// t_l = Σ_k s_lk ∗ u_k − d_l. All N probes play at once, independent white
// noise streams, and each mic l runs one multichannel NLMS over the N·taps
// weights (ŝ_l1, …, ŝ_lN) on the stacked probe histories, normalised by
// their total energy: it converges to every s_lk, and since it subtracts
// the modelled part of all N probes, the other speakers' probes are no
// noise in its estimate (a cross-correlation estimate has them as noise).
// The
// clock starts when any error input first carries signal (the plant may
// connect after the stream starts); the first half of `samples` runs with
// step mu, the second with mu_final (lower misadjustment); after that the
// outputs are silent and the model stays as it is.
//
// Construction allocates; process() is real-time safe (no allocation, lock
// or throw). active_samples()/finished() may be read from another thread;
// model() and residual_db() once finished (or with the stream stopped).
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "anc/dsp/random.hpp"
#include "anc/dsp/realtime.hpp"

namespace anc {

struct PathIdentifierConfig {
  std::size_t nodes = 1;
  std::size_t taps = 128;   // length of ŝ (must cover the audio path's delay)
  double level = 0.05;      // RMS of the probe noise
  double mu = 0.05;         // NLMS step, first half
  double mu_final = 0.005;  // NLMS step, second half
  std::uint64_t seed = 1;
  std::uint64_t samples = 0;  // length of the measurement after the first signal
  bool matrix = false;        // the coupled plant: every s_lk, N² paths
};

class PathIdentifier {
 public:
  explicit PathIdentifier(const PathIdentifierConfig& c);

  /// e[k]: the error inputs, y[k]: the probe outputs, `frames` samples each.
  ANC_REALTIME void process(std::span<const float* const> e, std::span<float* const> y, std::size_t frames) noexcept;

  std::uint64_t active_samples() const noexcept { return active_.load(std::memory_order_relaxed); }
  bool finished() const noexcept { return active_samples() >= total_; }
  std::vector<double> model(std::size_t k) const;  // ŝ_k (matrix: ŝ_kk)
  /// The coupled plant (`matrix`): ŝ_lk, speaker k -> mic l.
  std::vector<double> model(std::size_t l, std::size_t k) const;
  /// Power of the NLMS error of mic k relative to the target's, in dB (how much of e the model explains).
  double residual_db(std::size_t k) const;

 private:
  ANC_REALTIME void process_matrix(std::span<const float* const> e, std::span<float* const> y, std::size_t frames,
                                   double mu) noexcept;

  std::size_t n_, taps_;
  bool matrix_;
  double level_, mu_, mu_final_;
  std::uint64_t total_;
  std::vector<double> w_, hist_, energy_;
  std::vector<std::size_t> pos_;
  std::vector<double> err2_, tgt2_;
  std::vector<Rng> rng_;
  bool started_ = false;
  std::atomic<std::uint64_t> active_{0};
};

}  // namespace anc
