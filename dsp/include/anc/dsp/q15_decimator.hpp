// Q15 polyphase decimator by Δ with phase δ (§2, §8 of the spec).
//
// Slow sample m is produced at fast time n_m = Δm + δ:
//     u(m) = sat16((Σ_{i=0}^{L−1} b[i]·x(Δm + δ − i)) >> 15)
// Only the kept outputs are computed. With δ = 0 this is CMSIS-DSP's generic C
// arm_fir_decimate_q15 (whose output m uses x(Δm) as newest sample); every
// δ < Δ is supported.
// Scaling and overflow: as FirQ15 — exact int64 sum of Q30 products, arithmetic
// shift right by 15 (truncation towards −∞), saturation to int16.
// (CMSIS's DSP-extension build of the decimator may differ by 1 LSB where tap
// and sample are both negative; this follows the exact formula.)
//
// Memory: caller-provided state of state_size(L) samples; taps by reference.
// Set-up is checked once by decimator_config_error() (decimator.hpp).
// Real-time: push()/process() never allocate, lock or throw; integer only.
#pragma once

#include <cstddef>
#include <span>

#include "anc/dsp/decimator.hpp"
#include "anc/dsp/delay_line.hpp"
#include "anc/dsp/q15.hpp"

namespace anc::dsp {

class DecimatorQ15 {
 public:
  static constexpr std::size_t state_size(std::size_t taps) noexcept { return DelayLine<q15_t>::storage_size(taps); }
  static constexpr std::size_t max_outputs(std::size_t frames, std::size_t factor) noexcept {
    return (frames + factor - 1) / factor;
  }

  DecimatorQ15() noexcept = default;
  /// Preconditions: decimator_config_error(factor, phase, taps.size()) == nullptr.
  DecimatorQ15(std::span<const q15_t> taps, std::size_t factor, std::size_t phase, std::span<q15_t> state) noexcept
      : taps_(taps), line_(state, taps.size()), factor_(factor), phase_(phase) {
    reset();
  }

  /// Clears the history and restarts the schedule: the next push is fast time 0.
  void reset() noexcept {
    clear();
    until_ = phase_;
  }
  /// Clears the history only: outputs stay at n = Δm + δ of the running time.
  void clear() noexcept { line_.reset(); }

  /// Pushes x(n); returns true and writes u(m) when n is a kept instant.
  ANC_REALTIME bool push(q15_t x, q15_t& out) noexcept {
    line_.push(x);
    if (until_ != 0) {
      --until_;
      return false;
    }
    until_ = factor_ - 1;
    out = dot_q15(taps_.data(), line_.window(), taps_.size());
    return true;
  }

  /// Returns the number of slow samples written (<= max_outputs(in.size(), factor())).
  ANC_REALTIME std::size_t process(std::span<const q15_t> in, std::span<q15_t> out) noexcept {
    std::size_t count = 0;
    for (q15_t x : in) {
      q15_t u;
      if (push(x, u)) out[count++] = u;
    }
    return count;
  }

  std::size_t factor() const noexcept { return factor_; }
  std::size_t phase() const noexcept { return phase_; }
  std::span<const q15_t> taps() const noexcept { return taps_; }
  /// Group delay in fast samples, (L − 1)/2 (exact for symmetric taps).
  double group_delay() const noexcept { return 0.5 * static_cast<double>(taps_.size() - 1); }

 private:
  std::span<const q15_t> taps_{};
  DelayLine<q15_t> line_{};
  std::size_t factor_ = 1;
  std::size_t phase_ = 0;
  std::size_t until_ = 0;
};

}  // namespace anc::dsp
