// Shared by Engine<T> and EngineQ15: the control messages applied at block
// start and the divergence record of a watchdog trip. Real-time safe: no
// allocation, no locks, queue operations only.
#pragma once

#include <cstddef>
#include <cstdint>

#include "anc/engine/engine.hpp"

namespace anc::detail {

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
