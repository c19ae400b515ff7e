// SPDX-License-Identifier: Apache-2.0
// The network engine in Q15 fixed point (kernel = "q15"; §8 of the spec).
//
// Same configuration (anc::EngineConfig) and the same algorithm as Engine<T>
// (estimation, anc_offline with the plant simulated by a Q15 FIR, anc_live),
// on int16 planar blocks: x_k, d_k in and e_k, y_k out are Q15 samples. The
// constructor converts taps, step sizes, leakage, ε and the combination matrix
// to fixed point (combination columns sum exactly to one in Q15) and throws
// std::invalid_argument naming the config key when a value does not fit.
// The per-sample path is integer-only (dsp/q15*.hpp kernels): no float.
//
// Weights are int16 with headroom EngineConfig::q15_post_shift = p: a weight
// w stands for w·2^(p−15) (weight_lsb()). Supported: strategy = diffusion
// (any combination, combine_every, update = every_sample | slow_rate), plain
// or normalized LMS (power-of-two normalization, see q15_lms.hpp), leakage.
//
// Real-time contract as Engine<T>: process() is noexcept, allocates nothing,
// takes no lock, makes no system call (unless measure_time). Control arrives
// over a lock-free SPSC queue drained at block start (step sizes are converted
// to Q15 there, at block rate); telemetry leaves over another, in real units
// (full scale = 1). The watchdog resets a node whose output exceeds
// watchdog_output_limit or whose weight norm exceeds watchdog_weight_limit;
// outputs always saturate, never wrap, and a limit below full scale also
// clamps every e and y written to ±limit (rounded down to a whole LSB).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>

#include "anc/dsp/q15.hpp"
#include "anc/dsp/realtime.hpp"
#include "anc/engine/engine.hpp"

namespace anc {

using BlockIoQ15 = BlockIo<std::int16_t>;

class EngineQ15 {
 public:
  explicit EngineQ15(const EngineConfig& config);
  ~EngineQ15();
  EngineQ15(const EngineQ15&) = delete;
  EngineQ15& operator=(const EngineQ15&) = delete;

  ANC_REALTIME void process(const BlockIoQ15& io) noexcept;
  void reset() noexcept;

  /// Frames until (and including) the frame whose adaptation combines, as
  /// Engine::frames_to_combine (SIZE_MAX while frozen or bypassed).
  std::size_t frames_to_combine() const noexcept;
  /// Replaces node k's weights w_k, h_k (units weight_lsb()); false on a
  /// size mismatch. Between process() calls (a networked node's combine).
  ANC_REALTIME bool load_weights(std::size_t k, std::span<const std::int16_t> w,
                                 std::span<const std::int16_t> h) noexcept;

  platform::SpscQueue<ControlMessage>& control() noexcept;
  platform::SpscQueue<TelemetryRecord>& telemetry() noexcept;

  // Inspection (not thread-safe against process()).
  const EngineConfig& config() const noexcept;
  std::span<const std::int16_t> fast_weights(std::size_t k) const noexcept;  // w_k, units weight_lsb()
  std::span<const std::int16_t> slow_weights(std::size_t k) const noexcept;  // h_k, units weight_lsb()
  std::span<const std::int16_t> decimator_taps() const noexcept;             // Q15
  int post_shift() const noexcept;
  double weight_lsb() const noexcept;  // 2^(p − 15)
  double decimator_group_delay() const noexcept;
  std::uint32_t watchdog_resets(std::size_t k) const noexcept;
  /// Samples of node k whose output y or error e had to saturate.
  std::uint64_t saturations(std::size_t k) const noexcept;
  /// Samples of node k's e and y clamped to a limit below full scale.
  std::uint64_t limited_samples(std::size_t k) const noexcept;
  std::uint64_t samples_processed() const noexcept;

 private:
  struct State;
  std::unique_ptr<State> s_;
};

}  // namespace anc
