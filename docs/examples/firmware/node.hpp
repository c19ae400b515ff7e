// SPDX-License-Identifier: Apache-2.0
// One Q15 FxDMLMS node for a microcontroller, from dsp/ alone: no heap, no
// exceptions, no RTTI, integer-only per sample. Every buffer is a member
// array sized by the constexpr storage helpers, so a node is one static
// object of sizeof(Node) bytes (docs/embedded.md gives the formula).
//
// Per fast sample n the application calls, in this order:
//   y = node.output(x)     reference sample in; loudspeaker sample out
//   (play y, record the error microphone sample e)
//   node.adapt(e)          φ = [w; h] + μ e [x'; u'] (the intermediate estimate)
//   node.combine(fetch)    w, h = Σ_l c_lk φ_l over the closed neighbourhood
// combine() may run every sample or less often (once per block): between
// combines the node runs on its own estimate, w, h ← φ (§3 of the spec).
// combine() asks the application, through `fetch`, for each neighbour's φ:
// the application sends this node's φ (phi()) to its neighbours and hands
// back theirs — the diffusion exchange, over whatever link the board has.
#pragma once

// dsp/'s set-up checks (arena.hpp) go to a trap here instead of assert(),
// which would link the C library's stdio (and with it malloc).
#ifndef ANC_DSP_ASSERT
#  define ANC_DSP_ASSERT(cond) ((cond) ? static_cast<void>(0) : __builtin_trap())
#endif

#include <cstddef>
#include <cstdint>
#include <span>

#include "anc/dsp/q15.hpp"
#include "anc/dsp/q15_combine.hpp"
#include "anc/dsp/q15_lms.hpp"
#include "anc/dsp/q15_two_rate_regressor.hpp"

namespace fw {

using anc::dsp::q15_t;

/// M1 fast taps, M2 slow taps, decimation Δ, Ld decimator taps, Ls taps of
/// the secondary-path model ŝ, up to K neighbours.
template <std::size_t M1, std::size_t M2, std::size_t Delta, std::size_t Ld, std::size_t Ls, std::size_t K>
class Node {
 public:
  static constexpr anc::dsp::TwoRateShape kShape{M1, M2, Delta, 0, Ld, Ls};
  static constexpr std::size_t kRegressorSize = anc::dsp::TwoRateRegressorQ15::storage_size(kShape);
  static constexpr std::size_t kPhi = M1 + M2;  // length of φ = [w; h]

  /// The neighbour's φ (kPhi values) for neighbour slot j < neighbours.
  using Fetch = const q15_t* (*)(void* ctx, std::size_t j);

  /// decimator taps (Ld) and ŝ (Ls) in Q15, kept by reference; c_self and
  /// c[j] the Q15 combination weights of this node's column (they sum to
  /// 32768, quantize_column_q15); mu in Q15; post_shift p: weights span ±2^p.
  Node(const q15_t* decimator, const q15_t* model, std::size_t neighbours, const std::int32_t* c, q15_t mu,
       int post_shift) noexcept
      : reg_(kShape, std::span<const q15_t>(decimator, Ld), std::span<const q15_t>(model, Ls), regressor_),
        neighbours_(neighbours > K ? K : neighbours),
        mu_(mu),
        p_(post_shift) {
    for (std::size_t j = 0; j <= neighbours_; ++j) {
      c_[j] = c[j];
      idx_[j] = static_cast<std::uint32_t>(j);
    }
  }
  Node(const Node&) = delete;  // holds a pointer into itself (cur_)
  Node& operator=(const Node&) = delete;
  /// False when the regressor storage did not fit (never, with kRegressorSize).
  bool ok() const noexcept { return reg_.ok(); }

  q15_t output(q15_t x) noexcept {
    reg_.step(x, x);  // the slow channel decimates the node's own reference
    return anc::dsp::lms_output_q15(cur_, reg_.fast(), M1, cur_ + M1, reg_.slow(), M2, p_);
  }
  /// φ into slot 0 of the exchange, from w, h after a combine or from the
  /// previous φ (in place) between combines; the weights in use are then φ.
  void adapt(q15_t e) noexcept {
    const anc::dsp::LmsStepQ15 st = anc::dsp::lms_step_q15(mu_, e, 0, p_);
    anc::dsp::lms_update_q15_fast(gather_, cur_, reg_.filtered_fast(), M1, st);
    anc::dsp::lms_update_q15_fast(gather_ + M1, cur_ + M1, reg_.filtered_slow(), M2, st);
    cur_ = gather_;
  }
  /// This node's φ, to send to the neighbours (valid after adapt()).
  const q15_t* phi() const noexcept { return gather_; }
  void combine(Fetch fetch, void* ctx) noexcept {
    for (std::size_t j = 0; j < neighbours_; ++j) {
      const q15_t* phi = fetch(ctx, j);
      for (std::size_t i = 0; i < kPhi; ++i) gather_[(j + 1) * kPhi + i] = phi[i];
    }
    anc::dsp::combine_q15(w_, M1, gather_, kPhi, idx_, c_, neighbours_ + 1);
    anc::dsp::combine_q15(w_ + M1, M2, gather_ + M1, kPhi, idx_, c_, neighbours_ + 1);
    cur_ = w_;  // φ stays in slot 0 for neighbours that combine after this node
  }

  const q15_t* fast_weights() const noexcept { return cur_; }
  const q15_t* slow_weights() const noexcept { return cur_ + M1; }

 private:
  q15_t regressor_[kRegressorSize] = {};
  anc::dsp::TwoRateRegressorQ15 reg_;
  q15_t w_[kPhi] = {};                 // w then h, as combined
  q15_t gather_[(K + 1) * kPhi] = {};  // φ of this node, then of each neighbour
  std::int32_t c_[K + 1] = {};
  std::uint32_t idx_[K + 1] = {};
  const q15_t* cur_ = w_;  // the weights in use: w_ after a combine, else φ (slot 0)
  std::size_t neighbours_;
  q15_t mu_;
  int p_;
};

}  // namespace fw
