// SPDX-License-Identifier: Apache-2.0
// One node of a networked run (SPEC §13): its own one-node engine
// (Engine<T> on the reference kernels for T = float, double; EngineQ15 for
// T = int16_t), with identity combination, so the engine's own combine is
// w = φ, and, at every combine step m, the network combine
//   w_k = Σ_l c_lk φ_l(m),  h_k = Σ_l c_lk ψ_l(m)
// with the column c_·k of the same combination matrix the single-process
// engine uses, summed in the same order (ascending l, the node itself in
// its place), so a lockstep run equals the single-process reference path.
// Q15: the column is quantized as EngineQ15 quantizes it (largest
// remainder, dsp::quantize_column_q15: int32 weights in [0, 2^15] summing
// to exactly 2^15), the products summed exactly in int64 and rounded once
// (dsp::combine_q15), so the combine is bit-identical to EngineQ15's in any
// order. A lost neighbour's integer weight is added to c_kk: the column
// still sums to exactly 2^15, and c_kk = 2^15 (1.0) is representable.
//
// The node publishes φ_k(m), ψ_k(m) through its Exchange (exchange.hpp) at
// the end of the segment that ends at step m, and applies the combine of
// step m before the next frame, from the neighbours' estimates it holds:
//   lockstep  the estimate of step m exactly; the caller sizes blocks to end
//             at a combine step (frames_to_combine()) and, between blocks,
//             waits until has_step() (a transport does the blocking);
//             a neighbour the caller declares lost (mark_lost) has its
//             weight c_lk moved to c_kk for the rest of the run;
//   latest    the newest estimate of step s with m − s ≤ max_staleness;
//             otherwise c_lk goes to c_kk for that step only.
// A block that spans several combine steps is split at them.
//
// Real-time: process() is noexcept and, like Engine::process(), allocates
// nothing, takes no lock and makes no system call. The constructor
// allocates and throws std::invalid_argument on a bad configuration.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "anc/dsp/realtime.hpp"
#include "anc/engine/engine.hpp"
#include "anc/engine/engine_q15.hpp"
#include "anc/engine/exchange.hpp"

namespace anc {

enum class SyncMode { lockstep, latest };

struct NodeConfig {
  /// The whole network's configuration (nodes = N, the combination matrix,
  /// per-node or shared paths), as the single-process engine takes it.
  EngineConfig network;
  std::uint32_t node = 0;  // k
  SyncMode sync = SyncMode::lockstep;
  std::size_t max_staleness = 0;  // latest: combine steps
  /// Exchange pool sizes. A block publishes every combine step it spans
  /// before the network thread can send any of them, and a neighbour's
  /// block arrives the same way: size them with exchange_slots() so that
  /// no estimate of a block is lost to a full pool (counted, never silent).
  std::size_t out_slots = 8;
  std::size_t in_slots = 0;  // 0: in_slots_per_neighbour per neighbour
  std::size_t in_slots_per_neighbour = 8;
};

/// The combine steps that a block of `block_frames` frames can end
/// (combine_every adaptations per step, every frame or every Δ-th one with
/// update = slow_rate), plus one for a block that straddles a step.
std::size_t combine_steps_per_block(const EngineConfig& network, std::size_t block_frames);

/// Exchange slots for blocks of `block_frames` frames with estimates held
/// `delay` steps before sending: the steps of two blocks (a neighbour may
/// run a block ahead), the delay, and 8 to spare; per neighbour for the
/// incoming pool, in total for the outgoing one.
std::size_t exchange_slots(const EngineConfig& network, std::size_t block_frames, std::size_t delay);

/// What a node's combines used (NodeEngine::stats).
struct NodeStats {
  std::uint64_t combines = 0;  // network combines applied
  std::uint64_t used = 0;      // neighbour estimates combined
  std::uint64_t missing = 0;   // neighbour estimates absent or too old at a combine
  std::uint64_t stale = 0;     // arrivals older than the one held, or from a lost neighbour
  std::uint64_t unknown = 0;   // arrivals from a node that is no in-neighbour
  std::uint64_t lost = 0;      // neighbours marked lost
};

/// The one-node engine a NodeEngine<T> runs.
template <class T>
struct NodeEngineOf {
  using type = Engine<T>;
};
template <>
struct NodeEngineOf<std::int16_t> {
  using type = EngineQ15;
};

/// One node's one-channel block: x_k, d_k (or measured e_k), optional
/// slow source, outputs e_k, y_k; io.frames frames.
template <class T>
class NodeEngine {
 public:
  using EngineType = typename NodeEngineOf<T>::type;

  explicit NodeEngine(const NodeConfig& config);
  ~NodeEngine();
  NodeEngine(const NodeEngine&) = delete;
  NodeEngine& operator=(const NodeEngine&) = delete;

  /// Processes io.frames frames of this node (channel 0 of each view).
  ANC_REALTIME void process(const BlockIo<T>& io) noexcept;

  /// Frames to the end of the next combine step (Engine::frames_to_combine).
  std::size_t frames_to_combine() const noexcept;
  /// Combine steps published so far; the next combine applied is step
  /// published() − 1 when combine_pending().
  std::uint64_t published() const noexcept;
  bool combine_pending() const noexcept;

  /// Moves every estimate that arrived from the exchange into the node's
  /// slots (process() does it too). Processing thread.
  ANC_REALTIME void collect() noexcept;
  /// Collects, then applies the pending combine now (process() does it
  /// before its first frame otherwise), so that engine() holds the combined
  /// weights, e.g. after the last block. No-op without a pending combine.
  ANC_REALTIME void apply_combine() noexcept;
  /// Whether the node holds neighbour l's estimate of `step` (l an
  /// in-neighbour index, 0 ≤ l < in_neighbours().size()).
  bool holds(std::size_t l, std::uint64_t step) const noexcept;
  /// Every neighbour that is not lost has its estimate of `step` here.
  bool has_step(std::uint64_t step) const noexcept;
  /// Lockstep: neighbour l (in-neighbour index) is lost from the pending
  /// combine on; its weight moves to c_kk for the rest of the run.
  void mark_lost(std::size_t l) noexcept;
  bool lost(std::size_t l) const noexcept;
  /// The newest step held from neighbour l, or −1.
  std::int64_t newest(std::size_t l) const noexcept;

  /// The neighbours whose estimates node k combines (c_lk ≠ 0, l ≠ k) and
  /// those that combine node k's (c_kl ≠ 0), ascending.
  std::span<const std::uint32_t> in_neighbours() const noexcept;
  std::span<const std::uint32_t> out_neighbours() const noexcept;

  Exchange<T>& exchange() noexcept;
  EngineType& engine() noexcept;
  const NodeConfig& config() const noexcept;

  NodeStats stats() const noexcept;

 private:
  struct State;
  std::unique_ptr<State> s_;
};

extern template class NodeEngine<float>;
extern template class NodeEngine<double>;
extern template class NodeEngine<std::int16_t>;

/// The one-node EngineConfig of node k: row k of the paths, identity
/// combination, the reference kernels, no dropped links.
EngineConfig node_engine_config(const EngineConfig& network, std::uint32_t node);

}  // namespace anc
