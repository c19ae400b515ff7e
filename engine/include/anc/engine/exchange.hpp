// SPDX-License-Identifier: Apache-2.0
// The neighbour exchange of a networked node (SPEC §13): the lock-free
// boundary between the node's processing thread and a transport's network
// thread. The engine defines it; a transport (anc::net, ZeroMQ) lives above
// the engine and only moves these buffers over the wire.
//
// Estimates travel in preallocated slots of m1 + m2 values (φ then ψ).
// Outgoing: the node takes a free slot, writes its φ_k(m), ψ_k(m) and pushes
// it onto `outbox`; the network thread pops it, sends it to every neighbour
// and gives the slot back. Incoming: the network thread takes a free slot,
// decodes a neighbour's estimate into it and pushes it onto `inbox`; the node
// pops it at its next combine and gives the slot back. Each of the four
// queues has one producer and one consumer (platform::SpscQueue).
//
// Real-time: every method marked ANC_REALTIME allocates nothing, takes no
// lock and makes no system call; a full queue or pool is counted, never
// silent. Construction allocates.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "anc/dsp/realtime.hpp"
#include "anc/platform/spsc_queue.hpp"

namespace anc {

/// One estimate in flight: the pool slot that holds its values, its sender
/// (node index) and its combine step (counted from the start of the run).
struct EstimateMsg {
  std::uint32_t slot = 0;
  std::uint32_t sender = 0;
  std::uint64_t step = 0;
};

template <class T>
class Exchange {
 public:
  /// `values` = m1 + m2 per estimate; `out_slots`, `in_slots`: the pool sizes.
  Exchange(std::size_t values, std::size_t out_slots, std::size_t in_slots)
      : values_(values),
        out_pool_(values * out_slots),
        in_pool_(values * in_slots),
        out_free_(out_slots),
        outbox_(out_slots),
        in_free_(in_slots),
        inbox_(in_slots) {
    for (std::uint32_t i = 0; i < out_slots; ++i) (void)out_free_.try_push(i);
    for (std::uint32_t i = 0; i < in_slots; ++i) (void)in_free_.try_push(i);
  }
  Exchange(const Exchange&) = delete;
  Exchange& operator=(const Exchange&) = delete;

  std::size_t values() const noexcept { return values_; }

  // --- node side (the processing thread) ---

  /// Queues (w, h) of `step` for sending; false (and counted in
  /// out_full) when every outgoing slot is in flight.
  ANC_REALTIME bool publish(std::uint32_t self, std::uint64_t step, std::span<const T> w,
                            std::span<const T> h) noexcept {
    std::uint32_t slot = 0;
    if (!out_free_.try_pop(slot)) {
      out_full.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    T* p = out_pool_.data() + slot * values_;
    for (std::size_t i = 0; i < w.size(); ++i) p[i] = w[i];
    for (std::size_t i = 0; i < h.size(); ++i) p[w.size() + i] = h[i];
    (void)outbox_.try_push({slot, self, step});  // cannot fail: as many entries as slots
    published.fetch_add(1, std::memory_order_relaxed);
    return true;
  }
  /// The next estimate that arrived, or false. Its values stay valid until
  /// release_incoming(msg.slot).
  ANC_REALTIME bool next_incoming(EstimateMsg& msg) noexcept { return inbox_.try_pop(msg); }
  ANC_REALTIME const T* incoming_values(std::uint32_t slot) const noexcept { return in_pool_.data() + slot * values_; }
  ANC_REALTIME void release_incoming(std::uint32_t slot) noexcept { (void)in_free_.try_push(slot); }

  // --- network side (the transport's thread) ---

  /// The next estimate to send, or false; its values stay valid until
  /// release_outgoing(msg.slot).
  bool next_outgoing(EstimateMsg& msg) noexcept { return outbox_.try_pop(msg); }
  const T* outgoing_values(std::uint32_t slot) const noexcept { return out_pool_.data() + slot * values_; }
  void release_outgoing(std::uint32_t slot) noexcept { (void)out_free_.try_push(slot); }
  /// A free slot to decode into, or nullptr (counted in in_full: the node is
  /// not collecting).
  T* acquire_incoming(std::uint32_t& slot) noexcept {
    if (!in_free_.try_pop(slot)) {
      in_full.fetch_add(1, std::memory_order_relaxed);
      return nullptr;
    }
    return in_pool_.data() + slot * values_;
  }
  void deliver(const EstimateMsg& msg) noexcept { (void)inbox_.try_push(msg); }

  // Counters (either side may read them at any time).
  std::atomic<std::uint64_t> published{0};  // estimates queued by the node
  std::atomic<std::uint64_t> out_full{0};   // estimates not queued: no free outgoing slot
  std::atomic<std::uint64_t> in_full{0};    // arrivals dropped: no free incoming slot

 private:
  std::size_t values_;
  std::vector<T> out_pool_, in_pool_;
  platform::SpscQueue<std::uint32_t> out_free_;  // network -> node
  platform::SpscQueue<EstimateMsg> outbox_;      // node -> network
  platform::SpscQueue<std::uint32_t> in_free_;   // node -> network
  platform::SpscQueue<EstimateMsg> inbox_;       // network -> node
};

}  // namespace anc
