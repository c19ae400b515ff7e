// Q15 direct-form FIR, taps in natural order: y(n) = Σ_i b[i]·x(n − i).
//
// The arithmetic of CMSIS-DSP's generic C arm_fir_q15.
// Scaling and overflow: Q15 × Q15 products (Q30) are summed exactly in an
// int64 accumulator; the output is acc >> 15 (arithmetic shift: truncation
// towards −∞) saturated to int16. Nothing wraps; the gain of the taps may
// exceed one, the output then saturates at −32768 / 32767.
//
// Memory: the caller provides the taps (kept by reference) and a state buffer
// of state_size(taps) samples (a doubled delay line). Any split of a signal
// into blocks gives identical output.
// Real-time: step()/process() never allocate, lock or throw; integer only.
#pragma once

#include <cstddef>
#include <span>

#include "anc/dsp/delay_line.hpp"
#include "anc/dsp/q15.hpp"

namespace anc::dsp {

class FirQ15 {
 public:
  static constexpr std::size_t state_size(std::size_t taps) noexcept { return DelayLine<q15_t>::storage_size(taps); }

  FirQ15() noexcept = default;
  FirQ15(std::span<const q15_t> taps, std::span<q15_t> state) noexcept : taps_(taps), line_(state, taps.size()) {}

  void reset() noexcept { line_.reset(); }

  ANC_REALTIME q15_t step(q15_t x) noexcept {
    line_.push(x);
    return dot_q15(taps_.data(), line_.window(), taps_.size());
  }

  /// out[i] = y(n + i); `in` and `out` have the same length and may alias.
  ANC_REALTIME void process(std::span<const q15_t> in, std::span<q15_t> out) noexcept {
    for (std::size_t i = 0; i < in.size(); ++i) out[i] = step(in[i]);
  }

  std::span<const q15_t> taps() const noexcept { return taps_; }
  const q15_t* history() const noexcept { return line_.window(); }

 private:
  std::span<const q15_t> taps_{};
  DelayLine<q15_t> line_{};
};

}  // namespace anc::dsp
