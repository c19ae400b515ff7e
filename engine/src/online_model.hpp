// SPDX-License-Identifier: Apache-2.0
// Internal: online secondary-path modelling of one node (EngineConfig::online,
// docs/online-modelling.md), the reference backend's part of it.
//
// Per fast sample n, after the controller output y_k(n):
//   g_k(n)      = rms_k(n) · N(0, 1), from Rng(seed, k)
//   loudspeaker   y_k(n) + g_k(n)
//   m_k(n)      = ŝ_k(n)ᵀ g_k(n)          g_k(n) = [g_k(n), …, g_k(n−L+1)]
//   ê_k(n)      = e_k(n) + m_k(n)
//   P_e, P_ê    ← λP + (1 − λ)v²              (smoothing λ)
//   μ_s(n)      = μ (eriksson), r μ_min + (1 − r) μ_max with
//                 r = clip(P_ê/P_e, 0, 1) (akhtar); NLMS: / (ε + ‖g_k(n)‖²)
//   ŝ_k(n+1)    = ŝ_k(n) − μ_s(n) ê_k(n) g_k(n)       (unless frozen)
//   rms_k(n+1)  = noise_rms (fixed), or
//                 clip(10^(ratio/20) sqrt(P_ê)/‖ŝ_k(n+1)‖, rms_min, noise_rms)
// The controller adapts on e_k (eriksson) or ê_k (akhtar).
//
// Filtered histories (refilter = recompute): at every sample, before the
// model update, x'_k and u'_k are recomputed from raw histories of x and ū
// with the current ŝ_k, x'_i = Σ_j ŝ_j x(n−i−j), u'_i = Σ_j ŝ_j ū(n−iΔ−j):
// every entry is filtered by the same model. refilter = transient keeps the
// two-rate regressor's histories, each entry filtered by ŝ as it was when
// the entry entered.
//
// Memory: everything sized at construction; step() and the resets never
// allocate, lock or throw.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "anc/dsp/delay_line.hpp"
#include "anc/dsp/kernels.hpp"
#include "anc/dsp/random.hpp"
#include "anc/dsp/realtime.hpp"
#include "anc/engine/engine.hpp"

namespace anc::detail {

template <class T>
class OnlineModelNode {
 public:
  /// L taps of model (n × L, node k's row at model + k·L, adapted in place),
  /// the controller's M1, M2, Δ.
  OnlineModelNode(const EngineConfig& c, std::size_t k, T* model, std::size_t taps)
      : cfg_(&c.online),
        epsilon_(c.epsilon),
        k_(k),
        model_(model),
        taps_(taps),
        m1_(c.fast_taps),
        m2_(c.slow_taps),
        factor_(c.decimation),
        rng_(c.online.seed, k),
        g_store_(dsp::DelayLine<T>::storage_size(taps)),
        g_(g_store_, taps) {
    if (cfg_->refilter == OnlineModelConfig::Refilter::recompute) {
      const std::size_t xl = m1_ + taps - 1;
      const std::size_t ul = m2_ == 0 ? 0 : (m2_ - 1) * factor_ + taps;
      x_store_.assign(dsp::DelayLine<T>::storage_size(xl), T{});
      u_store_.assign(dsp::DelayLine<T>::storage_size(ul), T{});
      x_raw_ = dsp::DelayLine<T>(x_store_, xl);
      u_raw_ = dsp::DelayLine<T>(u_store_, ul);
      xf_.assign(m1_, T{});
      uf_.assign(m2_, T{});
    }
    reset();
  }
  OnlineModelNode(const OnlineModelNode&) = delete;
  OnlineModelNode& operator=(const OnlineModelNode&) = delete;
  OnlineModelNode(OnlineModelNode&&) noexcept = default;

  /// Clears the histories and the powers and restarts the noise at its
  /// initial RMS and stream; ŝ stays (a node reset keeps the model).
  void reset() noexcept {
    g_.reset();
    x_raw_.reset();
    u_raw_.reset();
    std::fill(xf_.begin(), xf_.end(), T{});
    std::fill(uf_.begin(), uf_.end(), T{});
    p_e_ = p_ehat_ = 0.0;
    rms_ = cfg_->noise_rms;
    rng_ = Rng(cfg_->seed, k_);
  }

  bool recompute() const noexcept { return !xf_.empty(); }

  /// The raw histories (recompute only): x(n) and ū(n) of this sample, then
  /// x'_k, u'_k with the current ŝ.
  ANC_REALTIME void refilter(T x, T ubar) noexcept {
    if (!recompute()) return;
    x_raw_.push(x);
    const T* xw = x_raw_.window();
    for (std::size_t i = 0; i < m1_; ++i) xf_[i] = dsp::dot(model_, xw + i, taps_);
    if (m2_ == 0) return;
    u_raw_.push(ubar);
    const T* uw = u_raw_.window();
    for (std::size_t i = 0; i < m2_; ++i) uf_[i] = dsp::dot(model_, uw + i * factor_, taps_);
  }
  const T* filtered_fast() const noexcept { return xf_.data(); }
  const T* filtered_slow() const noexcept { return uf_.data(); }

  /// g_k(n): draws the auxiliary noise sample and pushes it into the history.
  ANC_REALTIME T next_noise() noexcept {
    const T g = static_cast<T>(rms_ * rng_.gaussian());
    g_.push(g);
    return g;
  }

  /// ê_k(n) from e_k(n); adapts ŝ (unless frozen) and schedules the next
  /// RMS. Returns ê_k(n).
  ANC_REALTIME T update(T e, bool frozen) noexcept {
    const T* gw = g_.window();
    const T ehat = e + dsp::dot(model_, gw, taps_);
    const double lambda = cfg_->smoothing;
    const double ed = static_cast<double>(e), hd = static_cast<double>(ehat);
    p_e_ = lambda * p_e_ + (1.0 - lambda) * ed * ed;
    p_ehat_ = lambda * p_ehat_ + (1.0 - lambda) * hd * hd;
    if (!frozen) {
      double mu = cfg_->mu;
      if (cfg_->method == OnlineMethod::akhtar) {
        const double r = p_e_ > 0.0 ? std::clamp(p_ehat_ / p_e_, 0.0, 1.0) : 1.0;
        mu = r * cfg_->mu_min + (1.0 - r) * cfg_->mu_max;
      }
      if (cfg_->normalized) mu /= epsilon_ + static_cast<double>(dsp::energy(gw, taps_));
      mu_ = mu;
      dsp::axpy(model_, gw, static_cast<T>(-mu * hd), taps_);
    }
    if (cfg_->schedule == OnlineModelConfig::Schedule::residual) {
      const double norm = std::sqrt(static_cast<double>(dsp::energy(model_, taps_)));
      const double want = std::pow(10.0, cfg_->noise_ratio_db / 20.0) * std::sqrt(p_ehat_);
      rms_ = norm * cfg_->noise_rms > want ? std::max(want / norm, cfg_->noise_rms_min) : cfg_->noise_rms;
    }
    if (!std::isfinite(rms_)) rms_ = cfg_->noise_rms;
    return ehat;
  }

  double rms() const noexcept { return rms_; }
  double step() const noexcept { return mu_; }

 private:
  const OnlineModelConfig* cfg_;
  double epsilon_;
  std::size_t k_;
  T* model_;
  std::size_t taps_, m1_, m2_, factor_;
  Rng rng_;
  std::vector<T> g_store_, x_store_, u_store_;
  dsp::DelayLine<T> g_, x_raw_, u_raw_;
  std::vector<T> xf_, uf_;
  double p_e_ = 0.0, p_ehat_ = 0.0, rms_ = 0.0, mu_ = 0.0;
};

}  // namespace anc::detail
