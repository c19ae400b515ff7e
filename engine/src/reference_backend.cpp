// SPDX-License-Identifier: Apache-2.0
// The scalar reference path: one node after the other, every sum in natural
// tap order, exactly SPEC §3 and §4. The tested reference of the optimized
// backends (test_soa) and the choice of EngineConfig::reference.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "anc/dsp/fir.hpp"
#include "anc/dsp/kernels.hpp"
#include "anc/dsp/two_rate_regressor.hpp"
#include "backend.hpp"
#include "engine_common.hpp"
#include "online_model.hpp"

namespace anc::detail {
namespace {

template <class T>
inline bool finite(T v) noexcept {
  return std::isfinite(v);
}

template <class T>
class ReferenceBackend final : public Backend<T> {
 public:
  explicit ReferenceBackend(const BackendInputs<T>& in) : cfg(*in.cfg), acc_e(in.acc_e), acc_d(in.acc_d) {
    n = cfg.nodes;
    m1 = cfg.fast_taps;
    m2 = cfg.slow_taps;
    filtered = cfg.mode != Mode::estimation;
    dec_taps.assign(in.dec_taps.begin(), in.dec_taps.end());
    model_taps.assign(in.model_taps.begin(), in.model_taps.end());
    plant_taps.assign(in.plant_taps.begin(), in.plant_taps.end());
    ls_model = in.ls_model;
    ls_plant = in.ls_plant;
    build_node_units(*this, cfg);
    model_taps0 = model_taps;
    plant_taps0 = plant_taps;
    plant_taps_new.assign(in.plant_taps_new.begin(), in.plant_taps_new.end());
    if (cfg.online.enabled()) {
      online.reserve(n);
      for (std::size_t k = 0; k < n; ++k) online.emplace_back(cfg, k, model_taps.data() + k * ls_model, ls_model);
    }
    nb_row.assign(n + 1, 0);
    for (std::size_t k = 0; k < n; ++k) {
      for (std::size_t l = 0; l < n; ++l) {
        const double cv = combination_weight(cfg, l, k);
        if (cv != 0.0) {
          nb_col.push_back(static_cast<std::uint32_t>(l));
          nb_c.push_back(static_cast<T>(cv));
          nb_cd.push_back(cv);
        }
      }
      nb_row[k + 1] = static_cast<std::uint32_t>(nb_col.size());
    }
    nb_c0 = nb_c;
    nb_cd0 = nb_cd;
  }

  void process(const BlockIo<T>& io, BlockSched<T>& sched) noexcept override {
    const T out_limit = static_cast<T>(cfg.watchdog_output_limit);
    std::size_t& until_slow = *sched.until_slow;
    for (std::size_t i = 0; i < io.frames; ++i) {
      if (time == cfg.plant_change.at && !plant_taps_new.empty())
        std::copy(plant_taps_new.begin(), plant_taps_new.end(), plant_taps.begin());
      ++time;
      const bool slow_instant = (until_slow == 0);
      until_slow = slow_instant ? cfg.decimation - 1 : until_slow - 1;
      const bool adapt = !sched.frozen && !sched.bypass && (cfg.update == Update::every_sample || slow_instant);
      for (std::size_t k = 0; k < n; ++k) step_node(io, sched, k, i, out_limit);
      if (adapt) {
        if (cfg.strategy == Strategy::centralized) {
          adapt_centralized(sched);
        } else {
          adapt_diffusion(sched);
        }
      }
    }
  }

  void reset_node(std::size_t k) noexcept override {
    std::fill_n(wk(k), m1, T{});
    std::fill_n(hk(k), m2, T{});
    std::fill_n(phi + k * m1, m1, T{});
    std::fill_n(psi + k * m2, m2, T{});
    reg[k].clear();  // histories only: the slow schedule stays on global time
    err[k] = T{};
    if (!online.empty()) online[k].reset();  // the model stays
  }

  void reset_all() noexcept override {
    combines = 0;
    std::copy(nb_c0.begin(), nb_c0.end(), nb_c.begin());
    std::copy(nb_cd0.begin(), nb_cd0.end(), nb_cd.begin());
    for (std::size_t k = 0; k < n; ++k) reset_node(k);
    for (auto& r : reg) r.reset();
    for (auto& p : plant) p.reset();
    std::copy(model_taps0.begin(), model_taps0.end(), model_taps.begin());
    std::copy(plant_taps0.begin(), plant_taps0.end(), plant_taps.begin());
    time = 0;
  }

  bool load_weights(std::size_t k, const T* wv, const T* hv) noexcept override {
    std::copy_n(wv, m1, wk(k));
    std::copy_n(hv, m2, hk(k));
    return true;
  }

  std::span<const T> weights(std::size_t k, bool slow) const noexcept override {
    return {slow ? hk(k) : wk(k), slow ? m2 : m1};
  }
  T weight_energy(std::size_t k) const noexcept override { return dsp::energy(wk(k), m1) + dsp::energy(hk(k), m2); }
  const char* name() const noexcept override { return "reference"; }
  std::span<const T> model(std::size_t k) const noexcept override {
    return {model_taps.data() + k * ls_model, ls_model};
  }
  double auxiliary_rms(std::size_t k) const noexcept override { return online.empty() ? 0.0 : online[k].rms(); }

  // The members build_node_units fills (the same names as EngineQ15's state).
  const EngineConfig& cfg;
  std::size_t n = 0, m1 = 0, m2 = 0;
  bool filtered = false;  // FxDMLMS regressors
  std::vector<T> dec_taps, model_taps, plant_taps;
  std::size_t ls_model = 0, ls_plant = 0;
  std::vector<T> reg_storage, plant_storage;
  std::vector<dsp::TwoRateRegressor<T>> reg;
  std::vector<dsp::Fir<T>> plant;
  // Weights: node k's fast weights at w[k·m1], slow at h[k·m2]. Two buffers
  // each (current and adapted, "phi/psi"), swapped instead of copied.
  std::vector<T> wbuf[2], hbuf[2];
  T* w = nullptr;
  T* h = nullptr;
  T* phi = nullptr;
  T* psi = nullptr;
  std::vector<T> err;  // e_k of the current sample used for adaptation
  // Online modelling: the models as built (reset_all restores them), one
  // state per node. The plant as built and after its change; `time` counts
  // fast samples since the reset.
  std::vector<T> model_taps0, plant_taps0, plant_taps_new;
  std::vector<OnlineModelNode<T>> online;
  std::uint64_t time = 0;

 private:
  double* acc_e;
  double* acc_d;
  // Combination in CSR form: for node k, entries [row[k], row[k+1]) of (col, c).
  std::vector<std::uint32_t> nb_row, nb_col;
  std::vector<T> nb_c, nb_c0;
  // network.drop_link: the weights in double (a dropped c_lk is added to c_kk
  // there, as the networked node does, node.cpp), as built, and the count
  // of combines since the reset.
  std::vector<double> nb_cd, nb_cd0;
  std::uint64_t combines = 0;

  /// The links dropped at this combine: c_lk moves to c_kk in node k's row.
  void apply_drops() noexcept {
    for (const DroppedLink& d : cfg.drop_links) {
      if (d.step != combines) continue;
      std::size_t self = nb_row[d.node], other = nb_row[d.node + 1];
      for (std::uint32_t j = nb_row[d.node]; j < nb_row[d.node + 1]; ++j) {
        if (nb_col[j] == d.node) self = j;
        if (nb_col[j] == d.neighbour) other = j;
      }
      if (other == nb_row[d.node + 1] || self == nb_row[d.node + 1]) continue;  // not a neighbour
      nb_cd[self] += nb_cd[other];
      nb_cd[other] = 0.0;
      nb_c[self] = static_cast<T>(nb_cd[self]);
      nb_c[other] = T{};
    }
  }

  T* wk(std::size_t k) const noexcept { return w + k * m1; }
  T* hk(std::size_t k) const noexcept { return h + k * m2; }

  /// Output, plant and error of node k at frame i of the block.
  void step_node(const BlockIo<T>& io, const BlockSched<T>& sched, std::size_t k, std::size_t i, T out_limit) noexcept {
    T x = io.x.channel(k)[i];
    T d = io.d ? io.d.channel(k)[i] : T{};
    T s = (cfg.separate_slow_input && io.slow) ? io.slow.channel(k)[i] : x;
    if (!finite(x) || !finite(d) || !finite(s)) {
      sched.trip(sched.ctx, k);
      if (!finite(x)) x = T{};
      if (!finite(d)) d = T{};
      if (!finite(s)) s = T{};
    }
    reg[k].step(x, s);
    if (!online.empty()) online[k].refilter(x, reg[k].held_slow());
    T y = sched.bypass ? T{} : dsp::dot(wk(k), reg[k].fast(), m1) + dsp::dot(hk(k), reg[k].slow(), m2);
    if (!(std::abs(y) <= out_limit)) {  // also catches NaN
      sched.trip(sched.ctx, k);
      y = T{};
    }
    const T g = (online.empty() || sched.bypass) ? T{} : online[k].next_noise();
    const T speaker = y + g;
    T e;
    switch (cfg.mode) {
      case Mode::estimation:
        e = d - y;
        break;
      case Mode::anc_offline:
        e = d - plant[k].step(speaker);
        break;
      default:
        e = d;
        break;  // anc_live: d carries the measured error
    }
    err[k] = e;
    if (!online.empty()) {
      const T ehat = online[k].update(e, sched.frozen || sched.bypass);
      if (cfg.online.method == OnlineMethod::akhtar) err[k] = ehat;
    }
    if (io.e) io.e.channel(k)[i] = e;
    if (io.y) io.y.channel(k)[i] = speaker;
    acc_e[k] += static_cast<double>(e) * static_cast<double>(e);
    acc_d[k] += static_cast<double>(d) * static_cast<double>(d);
  }

  const T* fast_regressor(std::size_t k) const noexcept {
    if (!online.empty() && online[k].recompute()) return online[k].filtered_fast();
    return filtered ? reg[k].filtered_fast() : reg[k].fast();
  }
  const T* slow_regressor(std::size_t k) const noexcept {
    if (!online.empty() && online[k].recompute()) return online[k].filtered_slow();
    return filtered ? reg[k].filtered_slow() : reg[k].slow();
  }

  /// μ' scale for node k: 1 (plain) or 1/(ε + ‖r_fast‖² + ‖r_slow‖²) (NLMS).
  T norm_scale(std::size_t k) const noexcept {
    if (!cfg.normalized) return T(1);
    const T p = dsp::energy(fast_regressor(k), m1) + dsp::energy(slow_regressor(k), m2);
    return T(1) / (static_cast<T>(cfg.epsilon) + p);
  }

  /// Adapt (φ, ψ from w, h) then combine, for every node (§3).
  void adapt_diffusion(const BlockSched<T>& sched) noexcept {
    const T mu1 = sched.mu1, mu2 = sched.mu2;
    const T keep1 = T(1) - mu1 * static_cast<T>(cfg.leakage);
    const T keep2 = T(1) - mu2 * static_cast<T>(cfg.leakage);
    for (std::size_t k = 0; k < n; ++k) {
      const T scale = norm_scale(k) * err[k];
      dsp::lms_adapt(phi + k * m1, wk(k), fast_regressor(k), keep1, mu1 * scale, m1);
      dsp::lms_adapt(psi + k * m2, hk(k), slow_regressor(k), keep2, mu2 * scale, m2);
    }
    if (!combine_due(*sched.until_combine, cfg.combine_every, w, phi, h, psi)) return;
    if (!cfg.drop_links.empty()) apply_drops();
    ++combines;
    for (std::size_t k = 0; k < n; ++k) {
      T* wo = wk(k);
      T* ho = hk(k);
      std::fill_n(wo, m1, T{});
      std::fill_n(ho, m2, T{});
      for (std::uint32_t j = nb_row[k]; j < nb_row[k + 1]; ++j) {
        const std::size_t l = nb_col[j];
        if (nb_c[j] == T{}) continue;  // a dropped link
        dsp::axpy(wo, phi + l * m1, nb_c[j], m1);
        dsp::axpy(ho, psi + l * m2, nb_c[j], m2);
      }
    }
  }

  /// Fusion centre: one shared (w, h), w ← (1 − μγ)w + (μ/N) Σ_k μ'_k e_k r_k.
  void adapt_centralized(const BlockSched<T>& sched) noexcept {
    const T mu1 = sched.mu1, mu2 = sched.mu2;
    const T keep1 = T(1) - mu1 * static_cast<T>(cfg.leakage);
    const T keep2 = T(1) - mu2 * static_cast<T>(cfg.leakage);
    const T inv_n = T(1) / static_cast<T>(n);
    dsp::lms_adapt(phi, w, w, keep1, T{}, m1);
    dsp::lms_adapt(psi, h, h, keep2, T{}, m2);
    for (std::size_t k = 0; k < n; ++k) {
      const T scale = norm_scale(k) * err[k] * inv_n;
      dsp::axpy(phi, fast_regressor(k), mu1 * scale, m1);
      dsp::axpy(psi, slow_regressor(k), mu2 * scale, m2);
    }
    for (std::size_t k = 0; k < n; ++k) {
      std::copy_n(phi, m1, wk(k));
      std::copy_n(psi, m2, hk(k));
    }
  }
};

}  // namespace

template <class T>
std::unique_ptr<Backend<T>> make_reference_backend(const BackendInputs<T>& in) {
  return std::make_unique<ReferenceBackend<T>>(in);
}

template std::unique_ptr<Backend<float>> make_reference_backend(const BackendInputs<float>&);
template std::unique_ptr<Backend<double>> make_reference_backend(const BackendInputs<double>&);

}  // namespace anc::detail
