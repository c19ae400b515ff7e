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

#include <algorithm>
#include <cstddef>
#include <span>

#include "anc/dsp/arena.hpp"
#include "anc/dsp/delay_line.hpp"
#include "anc/dsp/q15.hpp"
#include "anc/dsp/q15_decimator.hpp"
#include "anc/dsp/two_rate_regressor.hpp"  // TwoRateShape

namespace anc::dsp {

class TwoRateRegressorQ15 {
 public:
  using Line = DelayLine<q15_t>;
  static std::size_t storage_size(const TwoRateShape& s) noexcept {
    std::size_t n = Line::storage_size(s.fast_history()) + Line::storage_size(s.slow_taps);
    if (s.slow_taps > 0) n += DecimatorQ15::state_size(s.decimator_taps);
    if (s.filtered()) {
      n += Line::storage_size(s.fast_taps);
      if (s.slow_taps > 0) n += Line::storage_size(s.model_taps) + Line::storage_size(s.f_history()) + s.slow_taps;
    }
    return n;
  }

  TwoRateRegressorQ15() noexcept = default;
  TwoRateRegressorQ15(const TwoRateShape& shape, std::span<const q15_t> decimator_taps,
                      std::span<const q15_t> model_taps, std::span<q15_t> storage) noexcept
      : shape_(shape), model_(model_taps) {
    Arena<q15_t> arena(storage);
    x_ = Line(arena.take(Line::storage_size(shape.fast_history())), shape.fast_history());
    u_ = Line(arena.take(Line::storage_size(shape.slow_taps)), shape.slow_taps);
    if (shape.slow_taps > 0)
      dec_ = DecimatorQ15(decimator_taps, shape.factor, shape.phase,
                          arena.take(DecimatorQ15::state_size(shape.decimator_taps)));
    if (shape.filtered()) {
      xf_ = Line(arena.take(Line::storage_size(shape.fast_taps)), shape.fast_taps);
      if (shape.slow_taps > 0) {
        ubar_ = Line(arena.take(Line::storage_size(shape.model_taps)), shape.model_taps);
        f_ = Line(arena.take(Line::storage_size(shape.f_history())), shape.f_history());
        uf_ = arena.take(shape.slow_taps).data();
      }
    }
    reset();
  }
  TwoRateRegressorQ15(const TwoRateRegressorQ15&) = delete;
  TwoRateRegressorQ15& operator=(const TwoRateRegressorQ15&) = delete;
  TwoRateRegressorQ15(TwoRateRegressorQ15&&) noexcept = default;
  TwoRateRegressorQ15& operator=(TwoRateRegressorQ15&&) noexcept = default;

  /// Clears every history and restarts the decimation schedule (time 0).
  void reset() noexcept {
    clear();
    dec_.reset();
  }

  /// Clears every history but keeps the decimation schedule on the running
  /// time, so slow samples stay at n = Δm + δ after a node reset.
  void clear() noexcept {
    x_.reset();
    u_.reset();
    dec_.clear();
    xf_.reset();
    ubar_.reset();
    f_.reset();
    for (std::size_t i = 0; uf_ != nullptr && i < shape_.slow_taps; ++i) uf_[i] = 0;
    held_ = 0;
    tick_ = false;
  }

  ANC_REALTIME void step(q15_t x, q15_t s) noexcept {
    x_.push(x);
    tick_ = false;
    if (shape_.slow_taps > 0) {
      q15_t u;
      if (dec_.push(s, u)) {
        u_.push(u);
        held_ = u;
        tick_ = true;
      }
    }
    if (!shape_.filtered()) return;
    xf_.push(dot_q15(model_.data(), x_.window(), shape_.model_taps));
    if (shape_.slow_taps == 0) return;
    ubar_.push(held_);
    f_.push(dot_q15(model_.data(), ubar_.window(), shape_.model_taps));
    const q15_t* f = f_.window();
    for (std::size_t i = 0; i < shape_.slow_taps; ++i) uf_[i] = f[i * shape_.factor];
  }

  bool slow_tick() const noexcept { return tick_; }
  q15_t held_slow() const noexcept { return held_; }
  const q15_t* fast() const noexcept { return x_.window(); }
  const q15_t* slow() const noexcept { return u_.window(); }
  const q15_t* filtered_fast() const noexcept { return xf_.window(); }
  const q15_t* filtered_slow() const noexcept { return uf_; }
  const TwoRateShape& shape() const noexcept { return shape_; }

 private:
  TwoRateShape shape_{};
  std::span<const q15_t> model_{};
  Line x_{}, u_{}, xf_{}, ubar_{}, f_{};
  DecimatorQ15 dec_{};
  q15_t* uf_ = nullptr;
  q15_t held_ = 0;
  bool tick_ = false;
};

}  // namespace anc::dsp
