// SPDX-License-Identifier: Apache-2.0
#include "anc/sim/path_identifier.hpp"

#include <algorithm>
#include <cmath>

namespace anc {

PathIdentifier::PathIdentifier(const PathIdentifierConfig& c)
    : n_(c.nodes),
      taps_(c.taps),
      matrix_(c.matrix),
      level_(c.level),
      mu_(c.mu),
      mu_final_(c.mu_final),
      total_(c.samples),
      w_((c.matrix ? c.nodes * c.nodes : c.nodes) * c.taps, 0.0),
      hist_(c.nodes * 2 * c.taps, 0.0),
      energy_(c.nodes, 0.0),
      pos_(c.nodes, 0),
      err2_(c.nodes, 0.0),
      tgt2_(c.nodes, 0.0) {
  for (std::size_t k = 0; k < c.nodes; ++k) rng_.emplace_back(c.seed, 7000 + k);
}

ANC_REALTIME void PathIdentifier::process(std::span<const float* const> e_in, std::span<float* const> y_out,
                                          std::size_t frames) noexcept {
  const std::uint64_t done = active_.load(std::memory_order_relaxed);
  if (done >= total_) {  // finished: silence, the model stays as it is
    for (std::size_t k = 0; k < n_; ++k)
      for (std::size_t i = 0; i < frames; ++i) y_out[k][i] = 0.f;
    return;
  }
  bool signal = started_;
  for (std::size_t k = 0; k < n_ && !signal; ++k)
    for (std::size_t i = 0; i < frames; ++i)
      if (e_in[k][i] != 0.f) signal = true;
  started_ = signal;
  const double mu = done < total_ / 2 ? mu_ : mu_final_;
  if (matrix_) {
    process_matrix(e_in, y_out, frames, mu);
    if (started_) active_.store(done + frames, std::memory_order_relaxed);
    return;
  }
  const std::size_t L = taps_;
  for (std::size_t k = 0; k < n_; ++k) {
    double* w = w_.data() + k * L;
    double* h = hist_.data() + k * 2 * L;  // doubled history, newest first from h + pos
    const float* e = e_in[k];
    float* y = y_out[k];
    for (std::size_t i = 0; i < frames; ++i) {
      // The sample u(n) is output now; the plant answers with s ∗ u in e.
      const double u = level_ * rng_[k].gaussian();
      const std::size_t p = pos_[k] == 0 ? L - 1 : pos_[k] - 1;
      energy_[k] += u * u - h[p + L] * h[p + L];  // h[p + L] is the sample leaving the window
      h[p] = u;
      h[p + L] = u;
      pos_[k] = p;
      y[i] = static_cast<float>(u);
      const double target = std::isfinite(e[i]) ? -static_cast<double>(e[i]) : 0.0;
      if (!started_) continue;
      const double* win = h + p;
      double yh = 0.0;
      for (std::size_t j = 0; j < L; ++j) yh += w[j] * win[j];
      const double err = target - yh;
      const double g = mu * err / (1e-9 + std::max(energy_[k], 0.0));
      for (std::size_t j = 0; j < L; ++j) w[j] += g * win[j];
      err2_[k] += err * err;
      tgt2_[k] += target * target;
    }
  }
  if (started_) active_.store(done + frames, std::memory_order_relaxed);
}

ANC_REALTIME void PathIdentifier::process_matrix(std::span<const float* const> e_in, std::span<float* const> y_out,
                                                 std::size_t frames, double mu) noexcept {
  const std::size_t L = taps_, n = n_;
  for (std::size_t i = 0; i < frames; ++i) {
    // Every probe u_k(n) is output now; mic l answers with Σ_k s_lk ∗ u_k.
    double energy = 0.0;
    const std::size_t p = pos_[0] == 0 ? L - 1 : pos_[0] - 1;
    for (std::size_t k = 0; k < n; ++k) {
      double* h = hist_.data() + k * 2 * L;  // doubled history, newest first from h + p
      const double u = level_ * rng_[k].gaussian();
      energy_[k] += u * u - h[p + L] * h[p + L];
      h[p] = u;
      h[p + L] = u;
      pos_[k] = p;
      y_out[k][i] = static_cast<float>(u);
      energy += std::max(energy_[k], 0.0);
    }
    if (!started_) continue;
    for (std::size_t l = 0; l < n; ++l) {
      const double target = std::isfinite(e_in[l][i]) ? -static_cast<double>(e_in[l][i]) : 0.0;
      // Four partial sums (independent chains the compiler can keep in
      // vector registers): the N·L-tap dot product is the callback's cost.
      double acc[4] = {0.0, 0.0, 0.0, 0.0};
      for (std::size_t k = 0; k < n; ++k) {
        const double* w = w_.data() + (l * n + k) * L;
        const double* win = hist_.data() + k * 2 * L + p;
        std::size_t j = 0;
        for (; j + 4 <= L; j += 4)
          for (std::size_t q = 0; q < 4; ++q) acc[q] += w[j + q] * win[j + q];
        for (; j < L; ++j) acc[0] += w[j] * win[j];
      }
      const double yh = (acc[0] + acc[1]) + (acc[2] + acc[3]);
      const double err = target - yh;
      const double g = mu * err / (1e-9 + energy);
      for (std::size_t k = 0; k < n; ++k) {
        double* w = w_.data() + (l * n + k) * L;
        const double* win = hist_.data() + k * 2 * L + p;
        for (std::size_t j = 0; j < L; ++j) w[j] += g * win[j];
      }
      err2_[l] += err * err;
      tgt2_[l] += target * target;
    }
  }
}

std::vector<double> PathIdentifier::model(std::size_t l, std::size_t k) const {
  const std::size_t row = matrix_ ? l * n_ + k : k;
  if (!matrix_ && l != k) return std::vector<double>(taps_, 0.0);
  return {w_.begin() + static_cast<std::ptrdiff_t>(row * taps_),
          w_.begin() + static_cast<std::ptrdiff_t>((row + 1) * taps_)};
}

std::vector<double> PathIdentifier::model(std::size_t k) const {
  if (matrix_) return model(k, k);
  return {w_.begin() + static_cast<std::ptrdiff_t>(k * taps_),
          w_.begin() + static_cast<std::ptrdiff_t>((k + 1) * taps_)};
}

double PathIdentifier::residual_db(std::size_t k) const {
  const auto db = [](double p) { return 10.0 * std::log10(std::max(p, 1e-30)); };
  return db(err2_[k]) - db(tgt2_[k]);
}

}  // namespace anc
