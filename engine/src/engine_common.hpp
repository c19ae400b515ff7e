// SPDX-License-Identifier: Apache-2.0
// Shared by Engine<T> and EngineQ15: set-up helpers (path lengths, the
// combination columns), the combine_every schedule, the control messages
// applied at block start and the divergence record of a watchdog trip.
// Everything marked ANC_REALTIME is audio-path safe (no allocation, no locks).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "anc/dsp/two_rate_regressor.hpp"
#include "anc/engine/engine.hpp"

namespace anc::detail {

/// Clamps v[0..frames) to [lo, hi] and returns how many samples were
/// outside (the output limit, EngineConfig::watchdog_output_limit).
template <class T>
ANC_REALTIME inline std::uint64_t clamp_output(T* v, std::size_t frames, T lo, T hi) noexcept {
  std::uint64_t outside = 0;
  for (std::size_t i = 0; i < frames; ++i) {
    const T x = v[i];
    const bool over = x > hi, under = x < lo;
    outside += (over || under) ? 1u : 0u;
    v[i] = over ? hi : (under ? lo : x);
  }
  return outside;
}

/// The longest row of a per-node path list (rows are zero-padded to it).
inline std::size_t longest(const std::vector<std::vector<double>>& rows) {
  std::size_t n = 0;
  for (const auto& r : rows) n = std::max(n, r.size());
  return n;
}

/// c_lk of the configured combination; identity when none is given.
inline double combination_weight(const EngineConfig& c, std::size_t l, std::size_t k) {
  return c.combination.nodes ? c.combination(l, k) : (l == k ? 1.0 : 0.0);
}

/// The per-node units of the scalar state `st` (the reference backend of
/// Engine<T> and EngineQ15 keep the same members): the two-rate regressors over one
/// storage, the simulated plants (anc_offline), the double-buffered weights
/// w/φ and h/ψ and e_k, all zero. Set-up only.
template <class State>
void build_node_units(State& st, const EngineConfig& c) {
  using Reg = typename decltype(st.reg)::value_type;
  using Fir = typename decltype(st.plant)::value_type;
  using S = typename decltype(st.err)::value_type;
  dsp::TwoRateShape shape;
  shape.fast_taps = st.m1;
  shape.slow_taps = st.m2;
  shape.factor = c.decimation;
  shape.phase = c.phase;
  shape.decimator_taps = st.dec_taps.size();
  shape.model_taps = st.ls_model;
  const std::size_t per_reg = Reg::storage_size(shape);
  st.reg_storage.assign(per_reg * st.n, S{});
  st.reg.reserve(st.n);
  for (std::size_t k = 0; k < st.n; ++k) {
    std::span<const S> model;
    if (st.filtered) model = std::span<const S>(st.model_taps).subspan(k * st.ls_model, st.ls_model);
    st.reg.emplace_back(shape, std::span<const S>(st.dec_taps), model,
                        std::span<S>(st.reg_storage).subspan(k * per_reg, per_reg));
  }
  if (c.mode == Mode::anc_offline) {
    const std::size_t per_fir = Fir::state_size(st.ls_plant);
    st.plant_storage.assign(per_fir * st.n, S{});
    st.plant.reserve(st.n);
    for (std::size_t k = 0; k < st.n; ++k)
      st.plant.emplace_back(std::span<const S>(st.plant_taps).subspan(k * st.ls_plant, st.ls_plant),
                            std::span<S>(st.plant_storage).subspan(k * per_fir, per_fir));
  }
  for (int b = 0; b < 2; ++b) {
    st.wbuf[b].assign(st.n * st.m1, S{});
    st.hbuf[b].assign(st.n * st.m2, S{});
  }
  st.w = st.wbuf[0].data();
  st.phi = st.wbuf[1].data();
  st.h = st.hbuf[0].data();
  st.psi = st.hbuf[1].data();
  st.err.assign(st.n, S{});
}

/// The combine_every schedule, called once per adaptation: true when this
/// adaptation combines; otherwise the adapted buffers (phi, psi) simply
/// become the current weights (pointers swapped, nothing copied).
template <class W>
ANC_REALTIME bool combine_due(std::size_t& until, std::size_t every, W*& w, W*& phi, W*& h, W*& psi) noexcept {
  if (until != 0) {
    --until;
    std::swap(w, phi);
    std::swap(h, psi);
    return false;
  }
  until = every - 1;
  return true;
}

/// Applies every queued control message to `st`, which provides `n`,
/// `frozen`, `bypass`, `reset_node(k)` and `set_mu(branch, value)` (branch 0 =
/// fast, 1 = slow; the engine converts and validates the value in its format).
template <class State>
ANC_REALTIME void drain_control(State& st, platform::SpscQueue<ControlMessage>& queue) noexcept {
  ControlMessage m;
  while (queue.try_pop(m)) {
    switch (m.kind) {
      case ControlMessage::Kind::set_mu_fast:
        st.set_mu(0, m.value);
        break;
      case ControlMessage::Kind::set_mu_slow:
        st.set_mu(1, m.value);
        break;
      case ControlMessage::Kind::freeze:
        st.frozen = true;
        break;
      case ControlMessage::Kind::resume:
        st.frozen = false;
        break;
      case ControlMessage::Kind::bypass_on:
        st.bypass = true;
        break;
      case ControlMessage::Kind::bypass_off:
        st.bypass = false;
        break;
      case ControlMessage::Kind::reset:
        if (m.node < 0) {
          for (std::size_t k = 0; k < st.n; ++k) st.reset_node(k);
        } else if (static_cast<std::size_t>(m.node) < st.n) {
          st.reset_node(static_cast<std::size_t>(m.node));
        }
        break;
    }
  }
}

/// Reports a watchdog trip of `node` (its `resets`-th) in block `block`.
ANC_REALTIME inline void report_divergence(platform::SpscQueue<TelemetryRecord>& queue, std::size_t node,
                                           std::uint64_t block, std::uint32_t resets) noexcept {
  TelemetryRecord r;
  r.kind = TelemetryRecord::Kind::divergence;
  r.node = static_cast<std::uint32_t>(node);
  r.block = block;
  r.resets = resets;
  (void)queue.try_push(r);  // a full queue drops the record; the count in `resets` stays exact
}

}  // namespace anc::detail
