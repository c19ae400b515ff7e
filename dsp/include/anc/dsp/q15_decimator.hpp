// SPDX-License-Identifier: Apache-2.0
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

#include "anc/dsp/decimator.hpp"
#include "anc/dsp/q15.hpp"

namespace anc::dsp {

/// The polyphase decimator of decimator.hpp with Q15 arithmetic (same interface).
using DecimatorQ15 = PolyphaseDecimator<q15_t, Q15Arith>;

}  // namespace anc::dsp
