// SPDX-License-Identifier: Apache-2.0
// The weight-independent filters of the SoA kernel (soa_kernel-inl.h), ahead
// of the frames of a sub-block. Per Highway target (see soa_simd-inl.h).
//
// The decimator u, x′ = ŝ∗x and f = ŝ∗ū do not depend on the weights, so
// they are computed for the whole sub-block before its frames run, in blocks
// of kFir outputs and chunks of 8, 4, 2 or 1 taps: the taps of a chunk stay
// in registers and, for the filters over consecutive frames (x′, f), each
// source row is loaded once per chunk and feeds every output of the block
// it belongs to. Every output sums its taps in ascending order with one
// accumulator: the reference order, in both variants (the fast one fuses).
// Scalable targets (SVE) have no arrays of vectors: one output at a time.
#if defined(ANC_ENGINE_SOA_PREPARE_INL_H_) == defined(HWY_TARGET_TOGGLE)
#  ifdef ANC_ENGINE_SOA_PREPARE_INL_H_
#    undef ANC_ENGINE_SOA_PREPARE_INL_H_
#  else
#    define ANC_ENGINE_SOA_PREPARE_INL_H_
#  endif

#  include <cstddef>
#  include <utility>

#  include "soa_lines-inl.h"

HWY_BEFORE_NAMESPACE();
namespace anc::detail {
namespace HWY_NAMESPACE {
namespace soa {

/// Outputs of the blocks of kFir frames the filters ahead compute at once.
inline constexpr std::size_t kFir = 8;

#  if !HWY_HAVE_SCALABLE
// The blocks of kFir outputs, a chunk of TC taps tv[0..TC) at a time, for
// the outputs whose windows start at rows low + (kFir − 1 − r)·s (output r),
// rows p elements apart. Free functions of the sample type and the variant
// only (not of the lane count), each compiled once and called, so that no
// caller inlines the unrolled chunks: the accumulators and taps are local
// arrays of constant indices, which the compiler keeps in registers.

/// Output r's term for row I of a window of stride 1 (when row I is in it).
template <class T, bool X, std::size_t TC, std::size_t I, std::size_t R>
HWY_INLINE void fir_term(V<T> (&a)[kFir], const V<T> (&tv)[8], V<T> row) noexcept {
  constexpr long j = static_cast<long>(I) - static_cast<long>(kFir - 1 - R);
  if constexpr (j >= 0 && j < static_cast<long>(TC)) a[R] = madd<X>(tv[j], row, a[R]);
}
template <class T, bool X, std::size_t TC, std::size_t I, std::size_t... R>
HWY_INLINE void fir_shared_row(V<T> (&a)[kFir], const V<T> (&tv)[8], const T* low, std::size_t p,
                               std::index_sequence<R...> /*outputs*/) noexcept {
  const V<T> row = vload(low + I * p);
  (fir_term<T, X, TC, I, R>(a, tv, row), ...);
}
template <class T, bool X, std::size_t TC, std::size_t... I>
HWY_INLINE void fir_shared_rows(V<T> (&a)[kFir], const V<T> (&tv)[8], const T* low, std::size_t p,
                                std::index_sequence<I...> /*rows*/) noexcept {
  (fir_shared_row<T, X, TC, I>(a, tv, low, p, std::make_index_sequence<kFir>()), ...);
}
/// Stride 1: the rows the outputs share are loaded once.
template <class T, bool X, std::size_t TC>
HWY_NOINLINE void fir_shared(V<T> (&acc)[kFir], const V<T> (&taps)[8], const T* low, std::size_t p) noexcept {
  V<T> a[kFir], tv[8];
#    pragma GCC unroll 8
  for (std::size_t r = 0; r < kFir; ++r) a[r] = acc[r], tv[r] = taps[r];
  fir_shared_rows<T, X, TC>(a, tv, low, p, std::make_index_sequence<kFir - 1 + TC>());
#    pragma GCC unroll 8
  for (std::size_t r = 0; r < kFir; ++r) acc[r] = a[r];
}
/// Any stride s: each output loads its own rows.
template <class T, bool X, std::size_t TC>
HWY_NOINLINE void fir_strided(V<T> (&acc)[kFir], const V<T> (&taps)[8], const T* low, std::size_t s,
                              std::size_t p) noexcept {
  V<T> a[kFir], tv[8];
#    pragma GCC unroll 8
  for (std::size_t r = 0; r < kFir; ++r) a[r] = acc[r], tv[r] = taps[r];
#    pragma GCC unroll 8
  for (std::size_t j = 0; j < TC; ++j)
#    pragma GCC unroll 8
    for (std::size_t r = 0; r < kFir; ++r) a[r] = madd<X>(tv[j], vload(low + ((kFir - 1 - r) * s + j) * p), a[r]);
#    pragma GCC unroll 8
  for (std::size_t r = 0; r < kFir; ++r) acc[r] = a[r];
}
template <class T, bool X, std::size_t TC>
HWY_INLINE void fir_chunk(V<T> (&acc)[kFir], const V<T> (&tv)[8], const T* low, std::size_t s, std::size_t p) noexcept {
  if (s == 1) {
    fir_shared<T, X, TC>(acc, tv, low, p);
  } else {
    fir_strided<T, X, TC>(acc, tv, low, s, p);
  }
}
#  endif

template <class T, std::size_t CH, bool X>
struct Prep : Lines<T, CH, X> {
  using B = Lines<T, CH, X>;
  using B::B;
  using B::c;
  using B::NC;
  using B::P;
  using B::sc;
  using B::slot;
  using B::W;

  /// One output over the window at win: Σ_j tap_j ⊙ win[j·P() + q·W], tap_j
  /// = rows[j·P() + q·W] (per-lane taps) or splat(scalars[j]).
  V<T> fir_one(const T* win, const T* rows, const T* scalars, std::size_t len, std::size_t q) const noexcept {
    V<T> acc = vzero<T>();
    for (std::size_t j = 0; j < len; ++j)
      acc = madd<X>(rows ? vload(rows + j * P() + q * W()) : splat(scalars[j]), vload(win + j * P() + q * W()), acc);
    return acc;
  }

#  if !HWY_HAVE_SCALABLE
  /// acc[r] = Σ_{j<len} tap_j ⊙ lin[(low_row + (kFir − 1 − r)·s + j)·P() + q·W]
  /// (taps as fir_one), in chunks of 8, 4, 2 and 1 taps (fir_chunk).
  void fir_block(V<T> (&acc)[kFir], const T* lin, std::size_t low_row, std::size_t s, const T* rows, const T* scalars,
                 std::size_t len, std::size_t q) const noexcept {
#    pragma GCC unroll 8
    for (std::size_t r = 0; r < kFir; ++r) acc[r] = vzero<T>();
    for (std::size_t j0 = 0; j0 < len;) {
      const std::size_t left = len - j0;
      const std::size_t tc = left >= 8 ? 8 : left >= 4 ? 4 : left >= 2 ? 2 : 1;
      V<T> tv[8];
#    pragma GCC unroll 8
      for (std::size_t j = 0; j < 8; ++j)
        tv[j] = (j >= tc) ? vzero<T>() : rows ? vload(rows + (j0 + j) * P() + q * W()) : splat(scalars[j0 + j]);
      const T* low = lin + (low_row + j0) * P() + q * W();
      if (tc == 8) {
        fir_chunk<T, X, 8>(acc, tv, low, s, P());
      } else if (tc == 4) {
        fir_chunk<T, X, 4>(acc, tv, low, s, P());
      } else if (tc == 2) {
        fir_chunk<T, X, 2>(acc, tv, low, s, P());
      } else {
        fir_chunk<T, X, 1>(acc, tv, low, s, P());
      }
      j0 += tc;
    }
  }
#  endif

  /// Outputs at frames first, first + s, ... (< nf) of the filter over lin
  /// (frame f's newest source row at top − f), into out's rows.
  void fir_frames(T* out, const T* lin, std::size_t top, std::size_t first, std::size_t s, std::size_t nf,
                  const T* rows, const T* scalars, std::size_t len) const noexcept {
#  if HWY_HAVE_SCALABLE
    for (std::size_t f = first; f < nf; f += s)
      for (std::size_t q = 0; q < NC(); ++q)
        vstore(out + f * P() + q * W(), fir_one(lin + (top - f) * P(), rows, scalars, len, q));
#  else
    for (std::size_t f = first; f < nf; f += kFir * s)
      for (std::size_t q = 0; q < NC(); ++q) {
        V<T> acc[kFir];
        fir_block(acc, lin, top - (f + (kFir - 1) * s), s, rows, scalars, len, q);
        for (std::size_t r = 0; r < kFir && f + r * s < nf; ++r) vstore(out + (f + r * s) * P() + q * W(), acc[r]);
      }
#  endif
  }
  /// Newest-first source rows: frames [fa, nf) of `in`, then `hist` rows of
  /// history from L (its slot j is frame fa − 1 − j).
  void fill_lin(T* lin, std::size_t top, const T* in, const SoaLine<T>& L, std::size_t hist, std::size_t fa,
                std::size_t nf) const noexcept {
    for (std::size_t f = fa; f < nf; ++f)
      for (std::size_t q = 0; q < NC(); ++q) vstore(lin + (top - f) * P() + q * W(), vload(in + f * P() + q * W()));
    for (std::size_t j = 0; j < hist; ++j)
      for (std::size_t q = 0; q < NC(); ++q)
        vstore(lin + (top - fa + 1 + j) * P() + q * W(), vload(slot(L, j) + q * W()));
  }
  /// One frame (B = 1: the copies and the blocks of 8 outputs would cost more
  /// than the frame). The frame's source rows go into the lines' next slots
  /// ahead of their pushes (the same values; the spare slot is outside every
  /// window), and each output is one accumulator over the line window, taps
  /// ascending: the same sums as fir_block.
  T* next_slot(SoaLine<T>& L, const T* row) const noexcept {
    T* p = L.buf + (L.pos == 0 ? L.cap - 1 : L.pos - 1) * P();
    for (std::size_t q = 0; q < NC(); ++q) {
      const V<T> v = vload(row + q * W());
      vstore(p + q * W(), v);
      vstore(p + L.cap * P() + q * W(), v);
    }
    return p;
  }
  void prepare_one(std::size_t f) noexcept {
    const bool slow = c.m2 > 0;
    const T* xw = next_slot(c.x, c.xin + f * P());
    if (c.filtered)
      for (std::size_t q = 0; q < NC(); ++q)
        vstore(c.xfpre + f * P() + q * W(), fir_one(xw, c.model, nullptr, c.ls, q));
    if (!slow) return;
    const T* sw = c.s.buf ? next_slot(c.s, c.sin + f * P()) : xw;
    T* ur = c.upre + f * P();
    for (std::size_t q = 0; q < NC(); ++q)
      vstore(ur + q * W(), *sc.until_slow == 0 ? fir_one(sw, nullptr, c.dec, c.ld, q) : vload(c.held + q * W()));
    if (!c.filtered) return;
    const T* uw = next_slot(c.ub, ur);
    for (std::size_t q = 0; q < NC(); ++q) vstore(c.fpre + f * P() + q * W(), fir_one(uw, c.model, nullptr, c.ls, q));
  }

  /// The filters ahead for frames [fa, nf) of the sub-block, from the lines'
  /// state before frame fa (slot 0 = frame fa − 1), c.held and the slow
  /// schedule.
  void prepare(std::size_t fa, std::size_t nf) noexcept {
    if (fa >= nf) return;
    if (nf - fa == 1) {
      prepare_one(fa);
      return;
    }
    const bool slow = c.m2 > 0;
    const std::size_t top = c.lin_pad + nf - 1;  // row of frame f: top − f
    const bool own_s = c.s.buf != nullptr;
    const std::size_t hx = (c.filtered && c.ls > 0) ? c.ls - 1 : 0;
    const std::size_t hd = (slow && c.ld > 0) ? c.ld - 1 : 0;
    fill_lin(c.xlin, top, c.xin, c.x, (!own_s && hd > hx) ? hd : hx, fa, nf);
    if (own_s) fill_lin(c.slin, top, c.sin, c.s, hd, fa, nf);
    if (c.filtered) fir_frames(c.xfpre, c.xlin, top, fa, 1, nf, c.model, nullptr, c.ls);
    if (!slow) return;
    // Decimator outputs at the tick frames (the schedule as in the sample),
    // then ū per frame.
    const std::size_t first = fa + *sc.until_slow;
    fir_frames(c.upre, own_s ? c.slin : c.xlin, top, first, c.factor, nf, nullptr, c.dec, c.ld);
    std::size_t next = first;  // the next tick frame
    for (std::size_t f = fa; f < nf; ++f) {
      if (f == next) {
        next += c.factor;
        continue;
      }
      const T* prev = (f == fa) ? c.held : c.upre + (f - 1) * P();
      for (std::size_t q = 0; q < NC(); ++q) vstore(c.upre + f * P() + q * W(), vload(prev + q * W()));
    }
    if (!c.filtered) return;
    fill_lin(c.ulin, top, c.upre, c.ub, c.ls > 0 ? c.ls - 1 : 0, fa, nf);
    fir_frames(c.fpre, c.ulin, top, fa, 1, nf, c.model, nullptr, c.ls);
  }
};

}  // namespace soa
}  // namespace HWY_NAMESPACE
}  // namespace anc::detail
HWY_AFTER_NAMESPACE();

#endif  // ANC_ENGINE_SOA_PREPARE_INL_H_
