// SPDX-License-Identifier: Apache-2.0
// The two-rate (filtered-x) regressor state of one node in Q15; mirrors
// two_rate_regressor.hpp (§2, §4 of the spec) with the Q15 FIR arithmetic.
//
// At every fast time n, step(x(n), s(n)) advances the fast history x(n), the
// Q15 decimator on s producing u(m) at n = Δm + δ and the slow history u(n),
// and (when a model ŝ is given) the filtered-x histories
//     x'(n) = Σ_j ŝ_j x(n−j)        f(n) = Σ_j ŝ_j ū(n−j)
//     u'(n) = [f(n), f(n−Δ), …, f(n−(M2−1)Δ)]
// Scaling and overflow: u, x' and f are each one FirQ15-style dot product —
// exact int64 sum, >> 15 (truncation), saturation to int16. They are therefore
// Q15 signals like x; a model with gain above one saturates rather than wraps.
//
// Memory: one caller buffer of storage_size(shape) samples; decimator and
// model taps by reference. Real-time: step() never allocates, locks or throws.
#pragma once

#include "anc/dsp/q15.hpp"
#include "anc/dsp/two_rate_regressor.hpp"

namespace anc::dsp {

/// The two-rate regressor of two_rate_regressor.hpp with Q15 arithmetic (same interface).
using TwoRateRegressorQ15 = TwoRateRegressor<q15_t, Q15Arith>;

}  // namespace anc::dsp
