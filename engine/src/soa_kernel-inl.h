// SPDX-License-Identifier: Apache-2.0
// The per-block kernel of the nodes-in-lanes engine path (soa_core.hpp),
// written once in Highway ops; compiled for every Highway target by
// foreach_target.h in soa_kernel_f32.cpp and soa_kernel_f64.cpp (one sample
// type each, which halves what one compiler process holds), which export it
// through HWY_EXPORT tables (simd_dispatch.hpp). The layers of the kernel,
// each deriving from the one before: soa_lines-inl.h (lines, dot products),
// soa_prepare-inl.h (the filters ahead of the frames), soa_io-inl.h (planar
// ↔ SoA copies), soa_combine-inl.h (adapt and combine rows), and here the
// sample and the block.
//
// Two variants per target, both compiled with -ffp-contract=off:
// - exact: every per-node sum is accumulated in the same order as the scalar
//   reference path (reference_backend.cpp) and no product is fused, so the
//   results are the reference's bit for bit;
// - fast: the dot products on the per-sample chain (y, plant, NLMS powers)
//   use 8 independent partial sums (a tree at the end) and MulAdd, which cuts
//   the dependency chain (y → e → update → combine → next y) several-fold;
//   the filters computed ahead of the frames keep the reference's order,
//   with MulAdd; results equal the reference within rounding (test_soa states
//   the tolerance). The fast variant is still deterministic and independent
//   of how a stream is split into blocks: the choice of the scalar
//   reference-order sample (non-finite input) is made per sample, not per
//   sub-block, and what is fused is written in the source, not left to the
//   compiler.
//
// Real-time: no allocation, no locks, no exceptions, no system calls.
#if defined(ANC_ENGINE_SOA_KERNEL_INL_H_) == defined(HWY_TARGET_TOGGLE)
#  ifdef ANC_ENGINE_SOA_KERNEL_INL_H_
#    undef ANC_ENGINE_SOA_KERNEL_INL_H_
#  else
#    define ANC_ENGINE_SOA_KERNEL_INL_H_
#  endif

#  include <hwy/highway.h>

#  include <cstddef>
#  include <cstdint>

#  include "soa_combine-inl.h"
#  include "soa_core.hpp"

HWY_BEFORE_NAMESPACE();
namespace anc::detail {
namespace HWY_NAMESPACE {
namespace soa {

template <class T>
inline bool finite(T v) noexcept {
  return (v - v) == T{};  // NOLINT(misc-redundant-expression): false for ±Inf and NaN
}

/// The write positions of the lines a sample pushes (undone when a
/// centralized trip replays the sample in reference order).
struct Positions {
  std::size_t x, s, u, xf, ub, f;
};

template <class T, std::size_t CH, bool X>
struct Kernel : Combine<T, CH, X> {
  using B = Combine<T, CH, X>;
  using B::advance;
  using B::B;
  using B::c;
  using B::dot_rows;
  using B::dotv;
  using B::fast_reg;
  using B::kPermute;
  using B::lane_dot_rows;
  using B::NC;
  using B::P;
  using B::put;
  using B::put_lane;
  using B::sc;
  using B::slot;
  using B::slow_reg;
  using B::W;

  void block(const BlockIo<T>& io) noexcept {
    for (std::size_t t0 = 0; t0 < io.frames; t0 += kSoaSubBlock) {
      const std::size_t nf = (io.frames - t0 < kSoaSubBlock) ? io.frames - t0 : kSoaSubBlock;
      const std::uint64_t careful = this->load_inputs(io, t0, nf);
      this->prepare(0, nf);
      for (std::size_t f = 0; f < nf; ++f) {
        sample(f, ((careful >> f) & 1u) != 0);
        if (this->redo_) {  // a lane was reset, or its input sanitized: the filters ahead
          this->redo_ = false;
          this->prepare(f + 1, nf);
        }
      }
      this->store_outputs(io, t0, nf);
    }
    // Weight energies for the block-rate watchdog and telemetry (exact
    // variant: reference order).
    for (std::size_t q = 0; q < NC(); ++q) {
      const V<T> a = dotv(c.w + q * W(), c.w + q * W(), c.m1);
      const V<T> b = dotv(c.h + q * W(), c.h + q * W(), c.m2);
      vstore(c.wenergy + q * W(), hn::Add(a, b));
    }
  }

  void sample(std::size_t f, bool careful) noexcept {
    std::size_t& until_slow = *sc.until_slow;
    const bool tick = (until_slow == 0);
    until_slow = tick ? c.factor - 1 : until_slow - 1;
    const bool adapt = !sc.frozen && !sc.bypass && (c.every_sample || tick);
    // CH = 1, fast variant: e (and then μ'e) stays in a register from the
    // output to the φ rows, instead of a store and reload at every step of
    // the sample-to-sample chain y → e → step → φ → combine → next y.
    V<T> ev = vzero<T>();
    bool in_reg = false;
    if (careful) {
      careful_sample(f, tick);
    } else {
      in_reg = fast_sample(f, tick, ev);
    }
    if (!adapt) return;
    if (c.centralized) {
      adapt_centralized();
    } else {
      adapt_diffusion(in_reg, ev);
    }
  }

  // --- the vector sample ------------------------------------------------------
  /// Returns true with e in `ev` when the lanes are one vector (CH = 1).
  bool fast_sample(std::size_t f, bool tick, V<T>& ev) noexcept {
    const Positions saved{c.x.pos, c.s.pos, c.u.pos, c.xf.pos, c.ub.pos, c.f.pos};
    const bool slow = c.m2 > 0;
    if (c.centralized && slow)
      for (std::size_t i = 0; i < P(); ++i) c.tmp[i] = c.held[i];  // undo copy
    push_frame(f, tick);
    V<T> y0 = vzero<T>();  // y of chunk 0, kept in a register for CH = 1
    if (!output(f, y0)) {
      // A centralized trip resets every node in the middle of the sample:
      // undo the pushes and replay the sample in reference order.
      c.x.pos = saved.x, c.s.pos = saved.s, c.u.pos = saved.u, c.xf.pos = saved.xf;
      c.ub.pos = saved.ub, c.f.pos = saved.f;
      if (slow)
        for (std::size_t i = 0; i < P(); ++i) c.held[i] = c.tmp[i];
      careful_sample(f, tick);
      return false;
    }
    return error(f, y0, ev);
  }
  /// Frame f's inputs into the lines, and the filters computed ahead
  /// (prepare): upre holds ū after the frame (the new u on a tick).
  void push_frame(std::size_t f, bool tick) noexcept {
    const bool slow = c.m2 > 0;
    advance(c.x);
    for (std::size_t q = 0; q < NC(); ++q) put(c.x, q, vload(c.xin + f * P() + q * W()));
    if (c.s.buf) {
      advance(c.s);
      for (std::size_t q = 0; q < NC(); ++q) put(c.s, q, vload(c.sin + f * P() + q * W()));
    }
    const T* ur = c.upre + f * P();
    if (slow && tick) {
      advance(c.u);
      for (std::size_t q = 0; q < NC(); ++q) {
        const V<T> u = vload(ur + q * W());
        put(c.u, q, u);
        vstore(c.held + q * W(), u);
      }
    }
    if (!c.filtered) return;
    advance(c.xf);
    for (std::size_t q = 0; q < NC(); ++q) put(c.xf, q, vload(c.xfpre + f * P() + q * W()));
    if (!slow) return;
    advance(c.ub);
    for (std::size_t q = 0; q < NC(); ++q) put(c.ub, q, vload(ur + q * W()));
    advance(c.f);
    for (std::size_t q = 0; q < NC(); ++q) put(c.f, q, vload(c.fpre + f * P() + q * W()));
  }
  /// y of frame f into yout (zero in bypass), with the watchdog on the output
  /// (!(|y| <= limit) also catches NaN; padding lanes are zero): a tripped
  /// node is reset and outputs zero. False: a centralized trip, the sample
  /// is to be replayed.
  bool output(std::size_t f, V<T>& y0) noexcept {
    T* yr = c.yout + f * P();
    if (sc.bypass) {
      for (std::size_t q = 0; q < NC(); ++q) vstore(yr + q * W(), vzero<T>());
      return true;
    }
    for (std::size_t q = 0; q < NC(); ++q) {
      const V<T> a0 = dotv(c.w + q * W(), slot(c.x, 0) + q * W(), c.m1);
      const V<T> a1 = dotv(c.h + q * W(), slot(c.u, 0) + q * W(), c.m2);
      const V<T> y = hn::Add(a0, a1);
      if (q == 0) y0 = y;
      vstore(yr + q * W(), y);
    }
    const T lim = c.out_limit;
    const V<T> hi = splat(lim), lo = splat(-lim);
    bool ok = true;
    for (std::size_t q = 0; q < NC(); ++q) ok &= all_within<T>(CH == 1 ? y0 : vload(yr + q * W()), hi, lo);
    if (ok) return true;
    if (c.centralized) return false;
    for (std::size_t k = 0; k < c.n; ++k) {
      if (!(yr[k] <= lim && yr[k] >= -lim)) {
        sc.trip(sc.ctx, k);
        yr[k] = T{};
        this->redo_ = true;
      }
    }
    y0 = vload(yr);
    return true;
  }
  /// e of frame f into eout and err. CH = 1, fast variant: e in registers
  /// (returns true with it in ev), and the plant's taps 1.. over the y history
  /// (older rows) are added to tap 0 times this y, so the plant does not
  /// reload the y it has just stored.
  bool error(std::size_t f, V<T> y0, V<T>& ev) noexcept {
    const T* dr = c.din + f * P();
    T* er = c.eout + f * P();
    if constexpr (CH == 1 && !X) {
      if (c.mode == static_cast<int>(Mode::anc_offline)) {
        advance(c.pl);
        put(c.pl, 0, y0);
        ev = hn::Sub(vload(dr), hn::MulAdd(vload(c.plant), y0, dotv(c.plant + P(), slot(c.pl, 1), c.lp - 1)));
      } else if (c.mode == static_cast<int>(Mode::estimation)) {
        ev = hn::Sub(vload(dr), y0);
      } else {
        ev = vload(dr);
      }
      vstore(er, ev);
      if (c.centralized) vstore(c.err, ev);  // adapt_diffusion takes ev itself
      return true;
    }
    const T* yr = c.yout + f * P();
    if (c.mode == static_cast<int>(Mode::anc_offline)) {
      advance(c.pl);
      for (std::size_t q = 0; q < NC(); ++q) put(c.pl, q, vload(yr + q * W()));
      for (std::size_t q = 0; q < NC(); ++q)
        vstore(er + q * W(), hn::Sub(vload(dr + q * W()), dot_rows(c.plant, c.pl, c.lp, q)));
    } else if (c.mode == static_cast<int>(Mode::estimation)) {
      for (std::size_t q = 0; q < NC(); ++q) vstore(er + q * W(), hn::Sub(vload(dr + q * W()), vload(yr + q * W())));
    } else {
      for (std::size_t q = 0; q < NC(); ++q) vstore(er + q * W(), vload(dr + q * W()));
    }
    for (std::size_t q = 0; q < NC(); ++q) vstore(c.err + q * W(), vload(er + q * W()));
    return false;
  }

  // --- the reference-order sample (non-finite input, centralized trips) ------
  void careful_sample(std::size_t f, bool tick) noexcept {
    this->redo_ = true;  // sanitized inputs or reset lanes: the filters ahead are stale
    const bool slow = c.m2 > 0;
    advance(c.x);
    if (c.s.buf) advance(c.s);
    if (slow && tick) advance(c.u);
    if (c.filtered) {
      advance(c.xf);
      if (slow) {
        advance(c.ub);
        advance(c.f);
      }
    }
    if (c.mode == static_cast<int>(Mode::anc_offline)) advance(c.pl);
    for (std::size_t k = 0; k < c.n; ++k) careful_lane(f, k, tick);
  }
  /// Node k of a reference-order sample: input check, pushes, y with the
  /// watchdog, e.
  void careful_lane(std::size_t f, std::size_t k, bool tick) noexcept {
    const bool slow = c.m2 > 0;
    T x = c.xin[f * P() + k];
    T d = c.din[f * P() + k];
    T s = c.separate_slow ? c.sin[f * P() + k] : x;
    if (!finite(x) || !finite(d) || !finite(s)) {
      sc.trip(sc.ctx, k);
      if (!finite(x)) x = T{};
      if (!finite(d)) d = T{};
      if (!finite(s)) s = T{};
      c.din[f * P() + k] = d;  // the telemetry sums use the sanitized value
    }
    put_lane(c.x, k, x);
    if (c.s.buf) put_lane(c.s, k, s);
    if (slow && tick) {
      const SoaLine<T>& src = c.s.buf ? c.s : c.x;
      T u{};
      const T* r = slot(src, 0) + k;
      for (std::size_t j = 0; j < c.ld; ++j) u += c.dec[j] * r[j * P()];
      put_lane(c.u, k, u);
      c.held[k] = u;
    }
    if (c.filtered) {
      put_lane(c.xf, k, lane_dot_rows(c.model, c.x, c.ls, k));
      if (slow) {
        put_lane(c.ub, k, c.held[k]);
        put_lane(c.f, k, lane_dot_rows(c.model, c.ub, c.ls, k));
      }
    }
    T y{};
    if (!sc.bypass) {
      T a0{}, a1{};
      const T* xw = slot(c.x, 0) + k;
      for (std::size_t i = 0; i < c.m1; ++i) a0 += c.w[i * P() + k] * xw[i * P()];
      const T* uw = slot(c.u, 0) + k;
      for (std::size_t i = 0; i < c.m2; ++i) a1 += c.h[i * P() + k] * uw[i * P()];
      y = a0 + a1;
    }
    if (!(y <= c.out_limit && y >= -c.out_limit)) {
      sc.trip(sc.ctx, k);
      y = T{};
    }
    T e = d;
    if (c.mode == static_cast<int>(Mode::anc_offline)) {
      put_lane(c.pl, k, y);
      e = d - lane_dot_rows(c.plant, c.pl, c.lp, k);
    } else if (c.mode == static_cast<int>(Mode::estimation)) {
      e = d - y;
    }
    c.err[k] = e;
    c.eout[f * P() + k] = e;
    c.yout[f * P() + k] = y;
  }

  // --- adapt then combine -----------------------------------------------------
  /// reg: e of the one lane vector in ev (CH = 1), else from c.err.
  void adapt_diffusion(bool reg, V<T> ev) noexcept {
    const T keep1 = T(1) - sc.mu1 * c.leakage;
    const T keep2 = T(1) - sc.mu2 * c.leakage;
    T* step1 = c.steps;
    T* step2 = c.steps + P();
    V<T> s1v = vzero<T>(), s2v = vzero<T>();  // the steps of chunk 0 (registers, for CH = 1)
    for (std::size_t q = 0; q < NC(); ++q) {
      V<T> scale = (reg && q == 0) ? ev : vload(c.err + q * W());
      if (c.normalized) {
        const V<T> p1 = dotv(fast_reg(0) + q * W(), fast_reg(0) + q * W(), c.m1);
        const V<T> p2 = this->slow_power(q);
        scale = hn::Mul(hn::Div(splat(T(1)), hn::Add(splat(c.eps), hn::Add(p1, p2))), scale);
      }
      s1v = hn::Mul(splat(sc.mu1), scale);
      s2v = hn::Mul(splat(sc.mu2), scale);
      if (CH == 1 && reg) continue;  // the steps stay in registers
      vstore(step1 + q * W(), s1v);
      vstore(step2 + q * W(), s2v);
    }
    const bool sreg = CH == 1 && reg;
    std::size_t& until_combine = *sc.until_combine;
    bool combine = true;
    if (until_combine != 0) {
      --until_combine;
      combine = false;
    } else {
      until_combine = c.combine_every - 1;
    }
    // Regressor rows: fast x' (or x), stride one slot; slow ū' rows are Δ
    // slots apart in the f line (or consecutive u slots without filtering).
    const T* r1 = slot(c.filtered ? c.xf : c.x, 0);
    const T* r2 = c.filtered ? slot(c.f, 0) : slot(c.u, 0);
    const std::size_t rs2 = c.filtered ? c.factor * P() : P();
    if (combine) {
      if constexpr (kPermute) {
        // One vector of lanes: the slot combine where planned (φ in
        // registers, straight into it), else the mixed one for longer
        // neighbour lists (φ from scratch), else update_rows' permutes.
        if (c.nslots > 0) {
          this->fused_slots(c.w, c.m1, r1, P(), keep1, sreg ? s1v : vload(step1));
          this->fused_slots(c.h, c.m2, r2, rs2, keep2, sreg ? s2v : vload(step2));
          return;
        }
        if (c.chunk_row[1] - c.chunk_row[0] >= kMixedMinNeighbours) {
          this->phi_rows(c.tmp, c.w, c.m1, r1, P(), keep1, step1, sreg, s1v);
          this->phi_rows(c.tmp + c.m1 * P(), c.h, c.m2, r2, rs2, keep2, step2, sreg, s2v);
          this->combine_rows_mixed(c.w, c.tmp, c.m1);
          this->combine_rows_mixed(c.h, c.tmp + c.m1 * P(), c.m2);
          return;
        }
      } else {
        // All φ rows first, then the combine reads them: the narrow reloads
        // of a row then find its store long retired.
        this->phi_rows(c.tmp, c.w, c.m1, r1, P(), keep1, step1, sreg, s1v);
        this->phi_rows(c.tmp + c.m1 * P(), c.h, c.m2, r2, rs2, keep2, step2, sreg, s2v);
        this->combine_rows(c.w, c.tmp, c.m1);
        this->combine_rows(c.h, c.tmp + c.m1 * P(), c.m2);
        return;
      }
    }
    this->update_rows(c.w, c.m1, r1, P(), keep1, step1, combine, sreg, s1v);
    this->update_rows(c.h, c.m2, r2, rs2, keep2, step2, combine, sreg, s2v);
  }

  /// Fusion centre (reference order): one shared (w, h) copied to every node.
  void adapt_centralized() noexcept {
    const T keep1 = T(1) - sc.mu1 * c.leakage;
    const T keep2 = T(1) - sc.mu2 * c.leakage;
    const T inv_n = T(1) / static_cast<T>(c.n);
    // φ, ψ accumulate in lane 0 of w, h (the regressors do not depend on them).
    for (std::size_t i = 0; i < c.m1; ++i) c.w[i * P()] = keep1 * c.w[i * P()] + T{} * c.w[i * P()];
    for (std::size_t i = 0; i < c.m2; ++i) c.h[i * P()] = keep2 * c.h[i * P()] + T{} * c.h[i * P()];
    for (std::size_t k = 0; k < c.n; ++k) {
      T ns = T(1);
      if (c.normalized) {
        T p1{}, p2{};
        for (std::size_t i = 0; i < c.m1; ++i) p1 += fast_reg(i)[k] * fast_reg(i)[k];
        for (std::size_t i = 0; i < c.m2; ++i) p2 += slow_reg(i)[k] * slow_reg(i)[k];
        ns = T(1) / (c.eps + (p1 + p2));
      }
      const T scale = ns * c.err[k] * inv_n;
      const T s1 = sc.mu1 * scale, s2 = sc.mu2 * scale;
      for (std::size_t i = 0; i < c.m1; ++i) c.w[i * P()] += s1 * fast_reg(i)[k];
      for (std::size_t i = 0; i < c.m2; ++i) c.h[i * P()] += s2 * slow_reg(i)[k];
    }
    for (std::size_t i = 0; i < c.m1; ++i)
      for (std::size_t k = 1; k < c.n; ++k) c.w[i * P() + k] = c.w[i * P()];
    for (std::size_t i = 0; i < c.m2; ++i)
      for (std::size_t k = 1; k < c.n; ++k) c.h[i * P() + k] = c.h[i * P()];
  }
};

/// The kernel for the core's lane count: one or two vectors of lanes at a
/// compile-time stride, else any.
template <class T, bool X>
void soa_block(SoaCore<T>& core, const BlockIo<T>& io, BlockSched<T>& sched) noexcept {
#  if !HWY_HAVE_SCALABLE
  constexpr std::size_t kW = hn::MaxLanes(D<T>());
  if constexpr (kW * sizeof(T) == 64) {
    if (core.lanes == kW) {
      Kernel<T, 1, X>(core, sched).block(io);
      return;
    }
  }
  if constexpr (kW * sizeof(T) >= 32) {
    if (core.lanes == 2 * kW) {
      Kernel<T, 2, X>(core, sched).block(io);
      return;
    }
  }
#  endif
  Kernel<T, 0, X>(core, sched).block(io);
}

}  // namespace soa
}  // namespace HWY_NAMESPACE
}  // namespace anc::detail
HWY_AFTER_NAMESPACE();

#endif  // ANC_ENGINE_SOA_KERNEL_INL_H_
