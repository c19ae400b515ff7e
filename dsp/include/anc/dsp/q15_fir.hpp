// SPDX-License-Identifier: Apache-2.0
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

#include "anc/dsp/fir.hpp"
#include "anc/dsp/q15.hpp"

namespace anc::dsp {

/// The FIR of fir.hpp with Q15 arithmetic (same interface).
using FirQ15 = Fir<q15_t, Q15Arith>;

}  // namespace anc::dsp
