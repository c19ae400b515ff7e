#include "anc/engine/engine.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include "anc/dsp/design.hpp"
#include "anc/dsp/fir.hpp"
#include "anc/dsp/kernels.hpp"
#include "anc/dsp/two_rate_regressor.hpp"
#include "anc/platform/denormals.hpp"
#include "engine_common.hpp"
#include "soa_build.hpp"
#include "taps_build.hpp"

namespace anc {
namespace {

[[noreturn]] void bad(const std::string& what) { throw std::invalid_argument(what); }

void check_paths(const std::vector<std::vector<double>>& rows, std::size_t nodes, const char* key) {
  if (rows.size() != 1 && rows.size() != nodes)
    bad(std::string(key) + ": expected 1 row or one per node (" + std::to_string(nodes) + "), got " +
        std::to_string(rows.size()));
  for (const auto& r : rows) {
    if (r.empty()) bad(std::string(key) + ": a path needs at least one tap");
    for (double v : r)
      if (!std::isfinite(v)) bad(std::string(key) + ": taps must be finite");
  }
}

void validate(const EngineConfig& c) {
  if (c.nodes < 1) bad("network.nodes must be >= 1");
  if (c.fast_taps < 1) bad("filter.fast_taps must be >= 1");
  if (!(c.mu_fast >= 0.0) || !std::isfinite(c.mu_fast)) bad("filter.mu_fast must be finite and >= 0");
  if (!(c.mu_slow >= 0.0) || !std::isfinite(c.mu_slow)) bad("filter.mu_slow must be finite and >= 0");
  if (!(c.epsilon > 0.0)) bad("filter.epsilon must be > 0");
  if (!(c.leakage >= 0.0) || !std::isfinite(c.leakage)) bad("filter.leakage must be finite and >= 0");
  if (c.combine_every < 1) bad("network.combine_every must be >= 1");
  if (c.decimation < 1) bad("rates.decimation must be >= 1");
  if (c.phase >= c.decimation) bad("rates.phase must be < rates.decimation");
  for (double v : c.decimator_coeffs)
    if (!std::isfinite(v)) bad("rates.decimator_coeffs must be finite");
  if (c.combination.nodes != 0) {
    if (c.combination.nodes != c.nodes) bad("network: combination matrix size differs from network.nodes");
    for (std::size_t k = 0; k < c.nodes; ++k) {
      double sum = 0.0;
      for (std::size_t l = 0; l < c.nodes; ++l) {
        if (c.combination(l, k) < 0.0) bad("network: combination weights must be non-negative");
        sum += c.combination(l, k);
      }
      if (std::abs(sum - 1.0) > 1e-9) bad("network: combination matrix columns must sum to 1");
    }
  }
  if (c.mode == Mode::anc_offline && c.secondary.empty())
    bad("paths.secondary is required for ANC with a simulated plant");
  if (!c.secondary.empty()) check_paths(c.secondary, c.nodes, "paths.secondary");
  if (!c.secondary_model.empty()) check_paths(c.secondary_model, c.nodes, "paths.secondary_model");
  if (c.mode == Mode::anc_live && c.secondary_model.empty() && c.secondary.empty())
    bad("paths.secondary_model is required for live ANC");
  if (!(c.watchdog_output_limit > 0.0) || !(c.watchdog_weight_limit > 0.0)) bad("watchdog limits must be > 0");
}

/// Rows padded to a common length `len`, one per node, converted to T.
template <class T>
std::vector<T> per_node_rows(const std::vector<std::vector<double>>& rows, std::size_t nodes, std::size_t len) {
  std::vector<T> out(nodes * len, T{});
  for (std::size_t k = 0; k < nodes; ++k) {
    const auto& r = rows.size() == 1 ? rows[0] : rows[k];
    for (std::size_t i = 0; i < r.size(); ++i) out[k * len + i] = static_cast<T>(r[i]);
  }
  return out;
}

template <class T>
inline bool finite(T v) noexcept {
  return std::isfinite(v);
}

}  // namespace

std::vector<double> decimator_taps_for(const EngineConfig& c) {
  if (!c.decimator_coeffs.empty()) return c.decimator_coeffs;
  const std::size_t n = c.decimator_taps ? c.decimator_taps : dsp::default_decimator_taps(c.decimation);
  std::vector<double> taps(n);
  dsp::design_antialias<double>(taps, c.decimation);
  return taps;
}

template <class T>
struct Engine<T>::State {
  EngineConfig cfg;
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

  // Combination in CSR form: for node k, entries [row[k], row[k+1]) of (col, c).
  std::vector<std::uint32_t> nb_row, nb_col;
  std::vector<T> nb_c;

  // Schedules.
  std::size_t until_slow = 0;     // fast samples to the next n = Δm + δ
  std::size_t until_combine = 0;  // adaptations to the next combine
  std::uint64_t samples = 0, blocks = 0;

  T mu1{}, mu2{};
  bool frozen = false, bypass = false;

  // Watchdog and telemetry accumulators.
  std::vector<std::uint32_t> resets;
  std::vector<double> acc_e, acc_d;
  platform::SpscQueue<ControlMessage> control;
  platform::SpscQueue<TelemetryRecord> telemetry;

  // The optimized structure-of-arrays path (cfg.reference == false). The
  // scalar members above (reg, plant, wbuf, hbuf) are then unused, except the
  // schedules, control state, watchdog counters and telemetry sums.
  bool soa = false;
  detail::SoaStore<T> store;
  // The node-major path (EngineConfig::Layout::tap_lanes); the same members
  // as for soa are then used.
  bool taps = false;
  detail::TapsStore<T> tstore;
  mutable std::vector<T> mirror_w, mirror_h;  // AoS copies for fast_weights()/slow_weights()
  std::vector<T> energy;                      // ‖w_k‖² + ‖h_k‖² at block end (SoA path)
  bool energy_valid = false;

  explicit State(const EngineConfig& c)
      : cfg(c), control(c.control_capacity), telemetry(c.telemetry_capacity ? c.telemetry_capacity : 1) {}

  T* wk(std::size_t k) const noexcept { return w + k * m1; }
  T* hk(std::size_t k) const noexcept { return h + k * m2; }

  /// w_k or h_k in tap order (optimized paths: copied out of their layout).
  std::span<const T> weights(std::size_t k, bool slow) const noexcept {
    const std::size_t len = slow ? m2 : m1;
    if (!soa && !taps) return {slow ? hk(k) : wk(k), len};
    T* out = (slow ? mirror_h : mirror_w).data() + k * len;
    if (taps) {
      detail::taps_weights(tstore.core, k, slow, out);
    } else {
      detail::soa_weights(store.core, k, slow, out);
    }
    return {out, len};
  }

  void reset_node(std::size_t k) noexcept {
    if (soa) {
      detail::soa_reset_lane(store.core, k);
      return;
    }
    if (taps) {
      detail::taps_reset_node(tstore.core, k);
      return;
    }
    std::fill_n(wk(k), m1, T{});
    std::fill_n(hk(k), m2, T{});
    std::fill_n(phi + k * m1, m1, T{});
    std::fill_n(psi + k * m2, m2, T{});
    reg[k].clear();  // histories only: the slow schedule stays on global time
    err[k] = T{};
  }

  /// A watchdog reset: clears node k and reports it.
  void trip(std::size_t k) noexcept {
    energy_valid = false;
    if (cfg.strategy == Strategy::centralized) {
      for (std::size_t j = 0; j < n; ++j) reset_node(j);
    } else {
      reset_node(k);
    }
    ++resets[k];
    if (cfg.telemetry_capacity) detail::report_divergence(telemetry, k, blocks, resets[k]);
  }

  void set_mu(int branch, double value) noexcept {
    if (!(value >= 0.0) || !std::isfinite(value)) return;
    (branch == 0 ? mu1 : mu2) = static_cast<T>(value);
  }

  void drain_control() noexcept { detail::drain_control(*this, control); }

  const T* fast_regressor(std::size_t k) const noexcept {
    return filtered ? reg[k].filtered_fast() : reg[k].fast();
  }
  const T* slow_regressor(std::size_t k) const noexcept {
    return filtered ? reg[k].filtered_slow() : reg[k].slow();
  }

  /// μ' scale for node k: 1 (plain) or 1/(ε + ‖r_fast‖² + ‖r_slow‖²) (NLMS).
  T norm_scale(std::size_t k) const noexcept {
    if (!cfg.normalized) return T(1);
    const T p = dsp::energy(fast_regressor(k), m1) + dsp::energy(slow_regressor(k), m2);
    return T(1) / (static_cast<T>(cfg.epsilon) + p);
  }

  /// Adapt (φ, ψ from w, h) then combine, for every node (§3).
  void adapt_diffusion() noexcept {
    const T keep1 = T(1) - mu1 * static_cast<T>(cfg.leakage);
    const T keep2 = T(1) - mu2 * static_cast<T>(cfg.leakage);
    for (std::size_t k = 0; k < n; ++k) {
      const T scale = norm_scale(k) * err[k];
      dsp::lms_adapt(phi + k * m1, wk(k), fast_regressor(k), keep1, mu1 * scale, m1);
      dsp::lms_adapt(psi + k * m2, hk(k), slow_regressor(k), keep2, mu2 * scale, m2);
    }
    if (!detail::combine_due(until_combine, cfg.combine_every, w, phi, h, psi)) return;
    for (std::size_t k = 0; k < n; ++k) {
      T* wo = wk(k);
      T* ho = hk(k);
      std::fill_n(wo, m1, T{});
      std::fill_n(ho, m2, T{});
      for (std::uint32_t j = nb_row[k]; j < nb_row[k + 1]; ++j) {
        const std::size_t l = nb_col[j];
        dsp::axpy(wo, phi + l * m1, nb_c[j], m1);
        dsp::axpy(ho, psi + l * m2, nb_c[j], m2);
      }
    }
  }

  /// Fusion centre: one shared (w, h), w ← (1 − μγ)w + (μ/N) Σ_k μ'_k e_k r_k.
  void adapt_centralized() noexcept {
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

  /// ‖w_k‖² + ‖h_k‖² in T.
  T weight_energy(std::size_t k) const noexcept {
    if ((soa || taps) && energy_valid) return energy[k];
    if (soa) return detail::soa_weight_energy(store.core, k);
    if (taps) return detail::taps_weight_energy(tstore.core, k);
    return dsp::energy(wk(k), m1) + dsp::energy(hk(k), m2);
  }

  static void trip_thunk(void* self, std::size_t k) noexcept { static_cast<State*>(self)->trip(k); }

  void process(const BlockIo<T>& io) noexcept {
    platform::ScopedNoDenormals no_denormals;
    std::chrono::steady_clock::time_point t0{};
    if (cfg.measure_time) t0 = std::chrono::steady_clock::now();
    energy_valid = false;
    drain_control();
    std::fill(acc_e.begin(), acc_e.end(), 0.0);
    std::fill(acc_d.begin(), acc_d.end(), 0.0);
    if (soa || taps) {
      detail::SoaSched<T> sched;
      sched.until_slow = &until_slow;
      sched.until_combine = &until_combine;
      sched.mu1 = mu1;
      sched.mu2 = mu2;
      sched.frozen = frozen;
      sched.bypass = bypass;
      sched.trip = &State::trip_thunk;
      sched.ctx = this;
      if (taps) {
        tstore.fn(tstore.core, io, sched);
      } else {
        store.fn(store.core, io, sched);
      }
    } else {
      process_reference(io);
    }
    finish_block(io, t0);
  }

  void process_reference(const BlockIo<T>& io) noexcept {
    const T out_limit = static_cast<T>(cfg.watchdog_output_limit);
    for (std::size_t i = 0; i < io.frames; ++i) {
      const bool slow_instant = (until_slow == 0);
      until_slow = slow_instant ? cfg.decimation - 1 : until_slow - 1;
      const bool adapt = !frozen && !bypass && (cfg.update == Update::every_sample || slow_instant);

      for (std::size_t k = 0; k < n; ++k) {
        T x = io.x.channel(k)[i];
        T d = io.d ? io.d.channel(k)[i] : T{};
        T s = (cfg.separate_slow_input && io.slow) ? io.slow.channel(k)[i] : x;
        if (!finite(x) || !finite(d) || !finite(s)) {
          trip(k);
          if (!finite(x)) x = T{};
          if (!finite(d)) d = T{};
          if (!finite(s)) s = T{};
        }
        reg[k].step(x, s);
        T y = bypass ? T{} : dsp::dot(wk(k), reg[k].fast(), m1) + dsp::dot(hk(k), reg[k].slow(), m2);
        if (!(std::abs(y) <= out_limit)) {  // also catches NaN
          trip(k);
          y = T{};
        }
        T e;
        switch (cfg.mode) {
          case Mode::estimation: e = d - y; break;
          case Mode::anc_offline: e = d - plant[k].step(y); break;
          default: e = d; break;  // anc_live: d carries the measured error
        }
        err[k] = e;
        if (io.e) io.e.channel(k)[i] = e;
        if (io.y) io.y.channel(k)[i] = y;
        acc_e[k] += static_cast<double>(e) * static_cast<double>(e);
        acc_d[k] += static_cast<double>(d) * static_cast<double>(d);
      }
      if (adapt) {
        if (cfg.strategy == Strategy::centralized) {
          adapt_centralized();
        } else {
          adapt_diffusion();
        }
      }
    }
  }

  void finish_block(const BlockIo<T>& io, std::chrono::steady_clock::time_point t0) noexcept {
    // Block-rate watchdog on the weight norms, then telemetry.
    const double limit2 = cfg.watchdog_weight_limit * cfg.watchdog_weight_limit;
    if (soa || taps) {  // computed by the kernel at the end of the block
      std::copy_n(taps ? tstore.core.wenergy : store.core.wenergy, n, energy.data());
      energy_valid = true;
    }
    for (std::size_t k = 0; k < n; ++k) {
      const double norm2 = static_cast<double>(weight_energy(k));
      if (!(norm2 <= limit2)) trip(k);
    }
    samples += io.frames;
    if ((soa || taps) && !energy_valid && cfg.telemetry_capacity) {  // a trip above changed the weights
      if (soa) {
        detail::soa_weight_energies(store.core, energy.data());  // all lanes at once
      } else {
        for (std::size_t k = 0; k < n; ++k) energy[k] = weight_energy(k);
      }
      energy_valid = true;
    }
    if (cfg.telemetry_capacity) {
      float us = 0.f;
      if (cfg.measure_time)
        us = std::chrono::duration<float, std::micro>(std::chrono::steady_clock::now() - t0).count();
      const double inv = io.frames ? 1.0 / static_cast<double>(io.frames) : 0.0;
      for (std::size_t k = 0; k < n; ++k) {
        TelemetryRecord r;
        r.node = static_cast<std::uint32_t>(k);
        r.block = blocks;
        r.error_power = static_cast<float>(acc_e[k] * inv);
        r.disturbance_power = static_cast<float>(acc_d[k] * inv);
        r.weight_norm = static_cast<float>(std::sqrt(static_cast<double>(weight_energy(k))));
        r.compute_us = us;
        r.resets = resets[k];
        (void)telemetry.try_push(r);
      }
    }
    ++blocks;
    energy_valid = false;
  }
};

template <class T>
Engine<T>::Engine(const EngineConfig& config) {
  validate(config);
  auto s = std::make_unique<State>(config);
  State& st = *s;
  const EngineConfig& c = st.cfg;
  st.n = c.nodes;
  st.m1 = c.fast_taps;
  st.m2 = c.slow_taps;
  st.filtered = c.mode != Mode::estimation;
  st.mu1 = static_cast<T>(c.mu_fast);
  st.mu2 = static_cast<T>(c.mu_slow);

  const std::vector<double> dec = decimator_taps_for(c);
  st.dec_taps.assign(dec.begin(), dec.end());
  if (st.filtered) {
    const auto& model = c.secondary_model.empty() ? c.secondary : c.secondary_model;
    st.ls_model = detail::longest(model);
    st.model_taps = per_node_rows<T>(model, st.n, st.ls_model);
  }
  if (c.mode == Mode::anc_offline) {
    st.ls_plant = detail::longest(c.secondary);
    st.plant_taps = per_node_rows<T>(c.secondary, st.n, st.ls_plant);
  }

  detail::build_node_units(st, c);
  st.acc_e.assign(st.n, 0.0);
  st.acc_d.assign(st.n, 0.0);

  st.nb_row.assign(st.n + 1, 0);
  for (std::size_t k = 0; k < st.n; ++k) {
    for (std::size_t l = 0; l < st.n; ++l) {
      const double cv = detail::combination_weight(c, l, k);
      if (cv != 0.0) {
        st.nb_col.push_back(static_cast<std::uint32_t>(l));
        st.nb_c.push_back(static_cast<T>(cv));
      }
    }
    st.nb_row[k + 1] = static_cast<std::uint32_t>(st.nb_col.size());
  }
  if (!c.reference) {
    detail::SoaShape sh;
    sh.nodes = st.n;
    sh.m1 = st.m1;
    sh.m2 = st.m2;
    sh.factor = c.decimation;
    sh.ld = st.dec_taps.size();
    sh.ls = st.ls_model;
    sh.lp = st.ls_plant;
    sh.mode = c.mode;
    sh.normalized = c.normalized;
    sh.separate_slow = c.separate_slow_input;
    sh.centralized = c.strategy == Strategy::centralized;
    sh.every_sample = c.update == Update::every_sample;
    sh.telemetry = c.telemetry_capacity != 0;
    sh.combine_every = c.combine_every;
    sh.eps = c.epsilon;
    sh.leakage = c.leakage;
    sh.out_limit = c.watchdog_output_limit;
    std::vector<double> comb(st.n * st.n, 0.0);
    for (std::size_t k = 0; k < st.n; ++k)
      for (std::size_t l = 0; l < st.n; ++l)
        comb[l + k * st.n] = detail::combination_weight(c, l, k);
    // automatic: filters long for the fraction of the lanes the nodes fill
    // (README, "The optimized paths").
    const bool auto_taps = st.m1 + st.m2 >= tap_lanes_min_taps(st.n, simd_vector_bytes(c.simd), sizeof(T));
    const bool tap_lanes = !c.bit_exact && c.strategy == Strategy::diffusion &&
                           (c.layout == EngineConfig::Layout::tap_lanes ||
                            (c.layout == EngineConfig::Layout::automatic && auto_taps));
    if (tap_lanes) {
      st.tstore.build(sh, st.dec_taps, st.model_taps, st.plant_taps, comb, st.acc_e.data(), st.acc_d.data(), c.simd);
      st.taps = true;
    } else {
      st.store.build(sh, st.dec_taps, st.model_taps, st.plant_taps, comb, st.acc_e.data(), st.acc_d.data(), c.simd,
                     c.bit_exact);
      st.soa = true;
    }
    st.mirror_w.assign(st.n * st.m1, T{});
    st.mirror_h.assign(st.n * st.m2, T{});
    st.energy.assign(st.n, T{});
  }
  s_ = std::move(s);
  reset();
}

std::size_t simd_vector_bytes(EngineConfig::Simd simd) noexcept {
  switch (detail::resolve_simd(simd)) {
    case EngineConfig::Simd::avx512: return 64;
    case EngineConfig::Simd::avx2: return 32;
    default: return 0;
  }
}

EngineConfig::Layout parse_layout(const std::string& name) {
  if (name == "auto") return EngineConfig::Layout::automatic;
  if (name == "lanes") return EngineConfig::Layout::node_lanes;
  if (name == "taps") return EngineConfig::Layout::tap_lanes;
  throw std::invalid_argument("unknown layout '" + name + "' (auto, lanes, taps)");
}

template <class T>
Engine<T>::~Engine() = default;

template <class T>
void Engine<T>::process(const BlockIo<T>& io) noexcept {
  s_->process(io);
}

template <class T>
void Engine<T>::reset() noexcept {
  State& st = *s_;
  for (std::size_t k = 0; k < st.n; ++k) st.reset_node(k);
  for (auto& r : st.reg) r.reset();
  for (auto& p : st.plant) p.reset();
  if (st.soa) detail::soa_reset_all(st.store.core);
  if (st.taps) detail::taps_reset_all(st.tstore.core);
  st.until_slow = st.cfg.phase;
  st.until_combine = st.cfg.combine_every - 1;
  st.samples = 0;
  st.blocks = 0;
}

template <class T>
platform::SpscQueue<ControlMessage>& Engine<T>::control() noexcept { return s_->control; }
template <class T>
platform::SpscQueue<TelemetryRecord>& Engine<T>::telemetry() noexcept { return s_->telemetry; }
template <class T>
const EngineConfig& Engine<T>::config() const noexcept { return s_->cfg; }
template <class T>
std::span<const T> Engine<T>::fast_weights(std::size_t k) const noexcept {
  return s_->weights(k, false);
}
template <class T>
std::span<const T> Engine<T>::slow_weights(std::size_t k) const noexcept {
  return s_->weights(k, true);
}
template <class T>
std::span<const T> Engine<T>::decimator_taps() const noexcept { return s_->dec_taps; }
template <class T>
double Engine<T>::decimator_group_delay() const noexcept {
  return 0.5 * static_cast<double>(s_->dec_taps.size() - 1);
}
template <class T>
std::uint32_t Engine<T>::watchdog_resets(std::size_t k) const noexcept { return s_->resets[k]; }
template <class T>
std::uint64_t Engine<T>::samples_processed() const noexcept { return s_->samples; }
template <class T>
const char* Engine<T>::kernel_name() const noexcept {
  return s_->taps ? s_->tstore.isa : s_->soa ? s_->store.isa : "reference";
}

template class Engine<float>;
template class Engine<double>;

}  // namespace anc
