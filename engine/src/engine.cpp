// SPDX-License-Identifier: Apache-2.0
#include "anc/engine/engine.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

#include "anc/dsp/design.hpp"
#include "anc/engine/validate.hpp"
#include "anc/platform/denormals.hpp"
#include "backend.hpp"
#include "engine_common.hpp"
#include "soa_core.hpp"  // resolve_simd

namespace anc {
namespace {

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

}  // namespace

std::size_t online_model_taps(const EngineConfig& c) {
  if (c.online.taps) return c.online.taps;
  return detail::longest(c.secondary_model.empty() ? c.secondary : c.secondary_model) + 8;
}

std::vector<double> decimator_taps_for(const EngineConfig& c) {
  if (!c.decimator_coeffs.empty()) return c.decimator_coeffs;
  const std::size_t n = c.decimator_taps ? c.decimator_taps : dsp::default_decimator_taps(c.decimation);
  std::vector<double> taps(n);
  dsp::design_antialias<double>(taps, c.decimation);
  return taps;
}

/// The shell: validated configuration, control, schedules, watchdog and
/// telemetry, over one backend that owns the filter state (backend.hpp).
template <class T>
struct Engine<T>::State {
  EngineConfig cfg;
  std::size_t n = 0;
  std::vector<T> dec_taps;

  // Schedules.
  std::size_t until_slow = 0;     // fast samples to the next n = Δm + δ
  std::size_t until_combine = 0;  // adaptations to the next combine
  std::uint64_t samples = 0, blocks = 0;

  T mu1{}, mu2{};
  bool frozen = false, bypass = false;

  // Watchdog and telemetry accumulators.
  std::vector<std::uint32_t> resets;
  std::vector<std::uint64_t> limited;     // e, y samples clamped to the output limit
  T out_clamp{};                          // the largest T not above the output limit
  std::vector<std::uint64_t> tripped_in;  // blocks + 1 of the block node k last tripped in
  std::vector<double> acc_e, acc_d;
  platform::SpscQueue<ControlMessage> control;
  platform::SpscQueue<TelemetryRecord> telemetry;
  std::vector<T> energy;  // ‖w_k‖² + ‖h_k‖² at block end, when energy_valid
  bool energy_valid = false;

  std::unique_ptr<detail::Backend<T>> backend;
  std::vector<T> model_rows;  // ŝ as built, n × ls_model (for backends that keep it fixed)
  std::size_t ls_model = 0;

  explicit State(const EngineConfig& c)
      : cfg(c),
        n(c.nodes),
        resets(c.nodes, 0),
        limited(c.nodes, 0),
        tripped_in(c.nodes, 0),
        acc_e(c.nodes, 0.0),
        acc_d(c.nodes, 0.0),
        control(c.control_capacity),
        telemetry(c.telemetry_capacity ? c.telemetry_capacity : 1),
        energy(c.nodes, T{}) {
    // Rounded to nearest, the limit may be a hair above itself in T.
    out_clamp = static_cast<T>(std::min(c.watchdog_output_limit, static_cast<double>(std::numeric_limits<T>::max())));
    if (static_cast<double>(out_clamp) > c.watchdog_output_limit) out_clamp = std::nextafter(out_clamp, T{});
  }

  void reset_node(std::size_t k) noexcept { backend->reset_node(k); }

  /// A watchdog reset: clears node k (every node under the fusion centre,
  /// which shares one w, h) and reports it. A burst (every sample of a block
  /// non-finite, say) clears the node at each trip but counts and reports
  /// once per block and node.
  void trip(std::size_t k) noexcept {
    energy_valid = false;
    if (cfg.strategy == Strategy::centralized) {
      for (std::size_t j = 0; j < n; ++j) reset_node(j);
    } else {
      reset_node(k);
    }
    if (tripped_in[k] == blocks + 1) return;
    tripped_in[k] = blocks + 1;
    ++resets[k];
    if (cfg.telemetry_capacity) detail::report_divergence(telemetry, k, blocks, resets[k]);
  }

  void set_mu(int branch, double value) noexcept {
    if (!(value >= 0.0) || !std::isfinite(value)) return;
    (branch == 0 ? mu1 : mu2) = static_cast<T>(value);
  }

  /// ‖w_k‖² + ‖h_k‖² in T.
  T weight_energy(std::size_t k) const noexcept { return energy_valid ? energy[k] : backend->weight_energy(k); }

  static void trip_thunk(void* self, std::size_t k) noexcept { static_cast<State*>(self)->trip(k); }

  void process(const BlockIo<T>& io) noexcept {
    platform::ScopedNoDenormals no_denormals;
    std::chrono::steady_clock::time_point t0{};
    if (cfg.measure_time) t0 = std::chrono::steady_clock::now();
    energy_valid = false;
    detail::drain_control(*this, control);
    std::fill(acc_e.begin(), acc_e.end(), 0.0);
    std::fill(acc_d.begin(), acc_d.end(), 0.0);
    detail::BlockSched<T> sched;
    sched.until_slow = &until_slow;
    sched.until_combine = &until_combine;
    sched.mu1 = mu1;
    sched.mu2 = mu2;
    sched.frozen = frozen;
    sched.bypass = bypass;
    sched.trip = &State::trip_thunk;
    sched.ctx = this;
    backend->process(io, sched);
    limit_outputs(io);
    watch_weights();
    samples += io.frames;
    if (cfg.telemetry_capacity) report(io, t0);
    ++blocks;
    energy_valid = false;
  }

  /// The output limit on everything written: whatever a backend computed
  /// (a residual of a diverging plant, say), e and y stay within ±limit.
  void limit_outputs(const BlockIo<T>& io) noexcept {
    const T hi = out_clamp;
    for (std::size_t k = 0; k < n; ++k) {
      if (io.e) limited[k] += detail::clamp_output(io.e.channel(k), io.frames, -hi, hi);
      if (io.y) limited[k] += detail::clamp_output(io.y.channel(k), io.frames, -hi, hi);
    }
  }

  /// Block-rate watchdog on the weight norms.
  void watch_weights() noexcept {
    const double limit2 = cfg.watchdog_weight_limit * cfg.watchdog_weight_limit;
    if (const T* e = backend->block_energies()) {  // computed by the kernel at the end of the block
      std::copy_n(e, n, energy.data());
      energy_valid = true;
    }
    for (std::size_t k = 0; k < n; ++k) {
      const double norm2 = static_cast<double>(weight_energy(k));
      if (!(norm2 <= limit2)) trip(k);
    }
  }

  void report(const BlockIo<T>& io, std::chrono::steady_clock::time_point t0) noexcept {
    if (backend->block_energies() && !energy_valid) {  // a trip above changed the weights
      backend->weight_energies(energy.data(), n);
      energy_valid = true;
    }
    float us = 0.f;
    if (cfg.measure_time) us = std::chrono::duration<float, std::micro>(std::chrono::steady_clock::now() - t0).count();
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
};

template <class T>
Engine<T>::Engine(const EngineConfig& config) {
  validate_config(config, SampleFormat::floating);
  auto s = std::make_unique<State>(config);
  State& st = *s;
  const EngineConfig& c = st.cfg;
  st.mu1 = static_cast<T>(c.mu_fast);
  st.mu2 = static_cast<T>(c.mu_slow);

  const std::vector<double> dec = decimator_taps_for(c);
  st.dec_taps.assign(dec.begin(), dec.end());
  detail::BackendInputs<T> in;
  in.cfg = &st.cfg;
  in.dec_taps = st.dec_taps;
  std::vector<T> model_taps, plant_taps;
  if (c.coupled()) {  // N² rows, l·N + k
    const auto& model = c.secondary_model_matrix.empty() ? c.secondary_matrix : c.secondary_model_matrix;
    in.ls_model = detail::longest(model);
    model_taps = per_node_rows<T>(model, st.n * st.n, in.ls_model);
    in.model_taps = model_taps;
    if (c.mode == Mode::anc_offline) {
      in.ls_plant = detail::longest(c.secondary_matrix);
      plant_taps = per_node_rows<T>(c.secondary_matrix, st.n * st.n, in.ls_plant);
      in.plant_taps = plant_taps;
    }
  } else if (c.mode != Mode::estimation) {
    const auto& model = c.secondary_model.empty() ? c.secondary : c.secondary_model;
    in.ls_model = detail::longest(model);
    if (c.online.enabled()) in.ls_model = online_model_taps(c);  // zero-padded to L
    model_taps = per_node_rows<T>(model, st.n, in.ls_model);
    in.model_taps = model_taps;
  }
  std::vector<T> plant_taps_new;
  if (c.mode == Mode::anc_offline && !c.coupled()) {
    in.ls_plant = std::max(detail::longest(c.secondary), detail::longest(c.plant_change.secondary));
    plant_taps = per_node_rows<T>(c.secondary, st.n, in.ls_plant);
    in.plant_taps = plant_taps;
    if (c.plant_change.enabled()) {
      plant_taps_new = per_node_rows<T>(c.plant_change.secondary, st.n, in.ls_plant);
      in.plant_taps_new = plant_taps_new;
    }
  }
  st.model_rows = model_taps;
  st.ls_model = in.ls_model;
  in.acc_e = st.acc_e.data();
  in.acc_d = st.acc_d.data();
  // Dropped links (tests only), online modelling and the plant's change
  // are features of the reference path.
  const bool reference = c.reference || !c.drop_links.empty() || c.online.enabled() || c.plant_change.enabled();
  if (c.coupled()) {
    st.backend = detail::make_coupled_backend(in);
  } else {
    st.backend = reference ? detail::make_reference_backend(in) : detail::make_optimized_backend(in);
  }
  s_ = std::move(s);
  reset();
}

std::size_t simd_vector_bytes(EngineConfig::Simd simd) noexcept {
  switch (detail::resolve_simd(simd)) {
    case EngineConfig::Simd::avx512:
      return 64;
    case EngineConfig::Simd::avx2:
      return 32;
    default:
      return 0;
  }
}

Algorithm parse_algorithm(const std::string& name) {
  if (name == "fxdmlms") return Algorithm::fxdmlms;
  if (name == "adfxlms") return Algorithm::adfxlms;
  if (name == "multichannel") return Algorithm::multichannel;
  if (name == "none") return Algorithm::none;
  throw std::invalid_argument("unknown algorithm '" + name + "' (fxdmlms, adfxlms, multichannel, none)");
}

const char* to_string(Algorithm a) noexcept {
  switch (a) {
    case Algorithm::fxdmlms:
      return "fxdmlms";
    case Algorithm::adfxlms:
      return "adfxlms";
    case Algorithm::multichannel:
      return "multichannel";
    case Algorithm::none:
      return "none";
  }
  return "?";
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
ANC_REALTIME void Engine<T>::process(const BlockIo<T>& io) noexcept {
  s_->process(io);
}

template <class T>
void Engine<T>::reset() noexcept {
  State& st = *s_;
  st.backend->reset_all();
  st.until_slow = st.cfg.phase;
  st.until_combine = st.cfg.combine_every - 1;
  st.samples = 0;
  st.blocks = 0;
  std::fill(st.tripped_in.begin(), st.tripped_in.end(), std::uint64_t{0});
}

template <class T>
std::size_t Engine<T>::frames_to_combine() const noexcept {
  const State& st = *s_;
  if (st.frozen || st.bypass) return SIZE_MAX;
  // The (until_combine + 1)-th adaptation from now combines: every frame
  // adapts (every_sample), or the frames at the slow instants, the first
  // of them until_slow frames ahead (slow_rate).
  if (st.cfg.update == Update::every_sample) return st.until_combine + 1;
  return st.until_slow + st.until_combine * st.cfg.decimation + 1;
}

template <class T>
ANC_REALTIME bool Engine<T>::load_weights(std::size_t k, std::span<const T> w, std::span<const T> h) noexcept {
  State& st = *s_;
  if (k >= st.n || w.size() != st.cfg.fast_taps || h.size() != st.cfg.slow_taps) return false;
  st.energy_valid = false;
  return st.backend->load_weights(k, w.data(), h.data());
}

template <class T>
platform::SpscQueue<ControlMessage>& Engine<T>::control() noexcept {
  return s_->control;
}
template <class T>
platform::SpscQueue<TelemetryRecord>& Engine<T>::telemetry() noexcept {
  return s_->telemetry;
}
template <class T>
const EngineConfig& Engine<T>::config() const noexcept {
  return s_->cfg;
}
template <class T>
std::span<const T> Engine<T>::fast_weights(std::size_t k) const noexcept {
  return s_->backend->weights(k, false);
}
template <class T>
std::span<const T> Engine<T>::slow_weights(std::size_t k) const noexcept {
  return s_->backend->weights(k, true);
}
template <class T>
std::span<const T> Engine<T>::decimator_taps() const noexcept {
  return s_->dec_taps;
}
template <class T>
double Engine<T>::decimator_group_delay() const noexcept {
  return 0.5 * static_cast<double>(s_->dec_taps.size() - 1);
}
template <class T>
std::uint32_t Engine<T>::watchdog_resets(std::size_t k) const noexcept {
  return s_->resets[k];
}
template <class T>
std::span<const T> Engine<T>::secondary_model(std::size_t k) const noexcept {
  const State& st = *s_;
  if (k >= st.n || st.ls_model == 0) return {};
  if (auto m = st.backend->model(k); !m.empty()) return m;
  return {st.model_rows.data() + k * st.ls_model, st.ls_model};
}
template <class T>
double Engine<T>::auxiliary_rms(std::size_t k) const noexcept {
  return k < s_->n ? s_->backend->auxiliary_rms(k) : 0.0;
}
template <class T>
std::uint64_t Engine<T>::limited_samples(std::size_t k) const noexcept {
  return s_->limited[k];
}
template <class T>
std::uint64_t Engine<T>::samples_processed() const noexcept {
  return s_->samples;
}
template <class T>
const char* Engine<T>::kernel_name() const noexcept {
  return s_->backend->name();
}

template class Engine<float>;
template class Engine<double>;

}  // namespace anc
