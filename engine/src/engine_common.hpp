// Shared by Engine<T> and EngineQ15: set-up helpers (path lengths, the
// combination columns), the combine_every schedule, the control messages
// applied at block start and the divergence record of a watchdog trip.
// Everything marked ANC_REALTIME is audio-path safe (no allocation, no locks).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "anc/engine/engine.hpp"

namespace anc::detail {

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
      case ControlMessage::Kind::set_mu_fast: st.set_mu(0, m.value); break;
      case ControlMessage::Kind::set_mu_slow: st.set_mu(1, m.value); break;
      case ControlMessage::Kind::freeze: st.frozen = true; break;
      case ControlMessage::Kind::resume: st.frozen = false; break;
      case ControlMessage::Kind::bypass_on: st.bypass = true; break;
      case ControlMessage::Kind::bypass_off: st.bypass = false; break;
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
