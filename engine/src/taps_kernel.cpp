// SPDX-License-Identifier: Apache-2.0
// The per-block kernel of the node-major engine path (taps_core.hpp), written
// once in Highway ops and compiled by foreach_target.h for every Highway
// target (simd_dispatch.hpp); taps_select picks one through the HWY_EXPORT
// tables at the end of this file.
//
// Per sample, node by node in the reference's order: the input check, the
// decimator (at slow instants), x′, ū and f, y with the output watchdog, e,
// and the adapt φ_k, ψ_k (it needs only node k's own state, so it follows
// node k's output directly, while its rows are in cache). Then the combine of
// every node over its CSR neighbour list. Dot products use partial sums and
// explicit MulAdd (an FMA where the target has one): results equal the
// reference within rounding (test_soa), and do not depend on what a compiler
// would contract (the file is compiled with -ffp-contract=off).
//
// The vector helpers are in taps_simd-inl.h.
//
// Real-time: no allocation, no locks, no exceptions, no system calls.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "taps_kernel.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include "simd_dispatch.hpp"
#include "taps_core.hpp"
#include "taps_simd-inl.h"

HWY_BEFORE_NAMESPACE();
namespace anc::detail {
namespace HWY_NAMESPACE {
namespace taps {
namespace {

template <class T>
struct TapsKernel {
  TapsCore<T>& c;
  BlockSched<T>& sc;
  std::size_t nf = 0;       // frames of the current sub-block
  std::size_t tfirst = 0;   // its first slow instant (frame index; >= nf: none)
  std::size_t fphase0 = 0;  // c.fphase at its start
  bool ynext_ok = false;    // c.ynext holds this frame's y (summed by the last combine)

  T* node(TapsLine<T>& L, std::size_t k) const noexcept { return L.buf + k * L.stride; }
  /// The window of length len of node k ending at the newest entry.
  const T* win(const TapsLine<T>& L, std::size_t k, std::size_t len) const noexcept {
    return L.buf + k * L.stride + L.cur + 1 - len;
  }
  /// Node k's entry of the sub-block's first frame (fast lines) or first
  /// slow instant / phase entry (slow lines).
  T* at0(TapsLine<T>& L, std::size_t k) const noexcept { return L.buf + k * L.stride + L.base; }

  /// Starts a sub-block on line L: when it has no room for another one, the
  /// newest `hist` entries of every node move to the front.
  void rebase(TapsLine<T>& L) const noexcept {
    if (!L.buf) return;
    if (L.cur + 1 + L.fresh > L.room) {
      const std::size_t from = L.cur + 1 - L.hist;
      for (std::size_t k = 0; k < c.n; ++k) {
        T* p = L.buf + k * L.stride;
        for (std::size_t i = 0; i < L.hist; ++i) p[i] = p[from + i];
      }
      L.cur = L.hist - 1;
    }
    L.base = L.cur + 1;
  }

  void block(const BlockIo<T>& io) noexcept {
    for (std::size_t t0 = 0; t0 < io.frames; t0 += kSoaSubBlock) {
      nf = (io.frames - t0 < kSoaSubBlock) ? io.frames - t0 : kSoaSubBlock;
      tfirst = *sc.until_slow;
      fphase0 = c.fphase;
      for (TapsLine<T>* L : {&c.x, &c.s, &c.u, &c.xf, &c.ub, &c.pl}) rebase(*L);
      for (std::size_t p = 0; p < c.factor && c.f; ++p) rebase(c.f[p]);
      const bool careful = load_inputs(io, t0);
      ynext_ok = false;
      for (std::size_t k = 0; k < c.n; ++k) derive(k, 0);
      if (careful) {
        for (std::size_t f = 0; f < nf; ++f) sample<true>(io, t0, f);
      } else {
        for (std::size_t f = 0; f < nf; ++f) sample<false>(io, t0, f);
      }
    }
    for (std::size_t k = 0; k < c.n; ++k) {
      const T* r = c.w + k * c.wstride;
      c.wenergy[k] = dot(r, r, c.m1p) + dot(r + c.m1p, r + c.m1p, c.m2p);
    }
  }

  /// The signals of node k that do not depend on the weights, for frames
  /// [j0, nf) of the sub-block, from its lines as they are now: the decimator
  /// output u at the slow instants (u line), the held ū (ub line), x′ = ŝ∗x
  /// (xf line) and f = ŝ∗ū (phase lines). Called for every node at the start
  /// of a sub-block, and for one node after its histories were reset.
  void derive(std::size_t k, std::size_t j0) noexcept {
    const bool slow = c.m2 > 0;
    const std::size_t D = c.factor;
    std::size_t first = tfirst;  // first slow instant >= j0
    if (first < j0) first += (j0 - first + D - 1) / D * D;
    // Frame j >= tfirst is slow entry (j − tfirst) / D; the loops below count
    // instead of dividing per frame.
    const std::size_t first_entry = first >= nf ? 0 : (first - tfirst) / D;
    if (slow) {
      const T* src = c.s.buf ? at0(c.s, k) : at0(c.x, k);
      T* ul = at0(c.u, k) + first_entry;
      for (std::size_t j = first; j < nf; j += D) *ul++ = dot_win(c.dec, src + j + 1 - c.ldp, c.ldp);
    }
    if (!c.filtered) return;
    const T* model = c.model + k * c.lsp;
    block_fir(at0(c.xf, k), at0(c.x, k), model, c.lsp, j0, nf);
    if (!slow) return;
    T* ub = at0(c.ub, k);
    const T* ul = at0(c.u, k);
    T h = j0 == 0 ? c.held[k] : ub[j0 - 1];
    const T* un = ul + first_entry;
    for (std::size_t j = j0; j < nf; ++j) {
      if (j == first) {
        h = *un++;
        first += D;
      }
      ub[j] = h;
    }
    c.held[k] = h;
    T* fs = c.scratch;
    block_fir(fs, ub, model, c.lsp, j0, nf);
    // Frame j goes to phase line (fphase0 + 1 + j mod D) mod D, entry j / D.
    std::size_t r = j0 % D, q = j0 / D, p = fphase0 + 1 + r;
    if (p >= D) p -= D;
    for (std::size_t j = j0; j < nf; ++j) {
      TapsLine<T>& L = c.f[p];
      L.buf[k * L.stride + L.base + q] = fs[j];
      if (++p == D) p = 0;
      if (++r == D) r = 0, ++q;
    }
  }

  /// Copies the raw inputs of the sub-block behind the newest history entry;
  /// true if any input sample is non-finite (then every sample is checked).
  bool load_inputs(const BlockIo<T>& io, std::size_t t0) noexcept {
    V<T> probe = vzero<T>();
    T tail{};
    for (std::size_t k = 0; k < c.n; ++k)
      probe = probe_copy(probe, io.x.data + k * io.x.stride + t0, at0(c.x, k), nf, tail);
    if (c.s.buf) {  // as the reference: no slow input = x
      const PlanarView<const T>& in = io.slow.data ? io.slow : io.x;
      for (std::size_t k = 0; k < c.n; ++k)
        probe = probe_copy(probe, in.data + k * in.stride + t0, at0(c.s, k), nf, tail);
    }
    if (io.d.data) {
      for (std::size_t k = 0; k < c.n; ++k)
        probe = probe_copy<T>(probe, io.d.data + k * io.d.stride + t0, nullptr, nf, tail);
    }
    return !hn::AllTrue(Tag<T>(), hn::Eq(probe, vzero<T>())) || tail != T{};
  }

  // --- one sample ------------------------------------------------------------
  /// y_k = w_k·x_k + h_k·u_k.
  /// Summed chunk by chunk of the adapt-combine (kTapsChunk pad units; four
  /// partial sums in each, as dot_acc assigns them), the chunks in order, then
  /// the lanes: the order in which adapt_combine sums the next frame's y
  /// from the weights it has just computed, so either gives the same bits.
  T node_y(std::size_t k) const noexcept {
    if (sc.bypass) return T{};
    constexpr std::size_t CW = kTapsChunk * kUnit<T>;
    const T* wk = c.w + k * c.wstride;
    V<T> total = vzero<T>();
    for (int seg = 0; seg < (c.m2 > 0 ? 2 : 1); ++seg) {
      const std::size_t base = seg ? c.m1p : 0, seglen = seg ? c.m2p : c.m1p;
      const T* const xw = seg ? win(c.u, k, c.m2p) : win(c.x, k, c.m1p);
      for (std::size_t i0 = 0; i0 < seglen; i0 += CW) {
        const std::size_t nv = (seglen - i0 < CW ? seglen - i0 : CW);
        V<T> a0 = vzero<T>(), a1 = vzero<T>(), a2 = vzero<T>(), a3 = vzero<T>();
        dot_acc_win(a0, a1, a2, a3, wk + base + i0, xw + i0, nv);
        const V<T> part = add(add(a0, a1), add(a2, a3));
        total = (seg == 0 && i0 == 0) ? part : add(total, part);
      }
    }
    return hsum<T>(total);
  }
  /// Σ_{j>=1} s_j·y(n − j): the plant's taps over the y history (the window
  /// ends one sample back, so it does not wait for this sample's y). With
  /// ahead = 1, the next frame's, once this frame's y is in the line.
  T node_plant_history(std::size_t k, std::size_t ahead = 0) const noexcept {
    return dot_win(c.plant + k * c.lpp, win(c.pl, k, c.lpp + 1) + ahead, c.lpp);
  }
  /// Output watchdog, e_k, the outputs and the telemetry sums of node k.
  void node_output(const BlockIo<T>& io, std::size_t t, std::size_t f, std::size_t k, T y, T d,
                   T plant_history) noexcept {
    const T lim = c.out_limit;
    if (!(y <= lim && y >= -lim)) {  // also catches NaN
      sc.trip(sc.ctx, k);
      y = T{};
      derive(k, f + 1);
    }
    T e;
    if (c.mode == static_cast<int>(Mode::anc_offline)) {
      node(c.pl, k)[c.pl.cur] = y;
      e = d - (c.plant0[k] * y + plant_history);
    } else if (c.mode == static_cast<int>(Mode::estimation)) {
      e = d - y;
    } else {
      e = d;
    }
    c.err[k] = e;
    if (io.e.data) io.e.data[k * io.e.stride + t] = e;
    if (io.y.data) io.y.data[k * io.y.stride + t] = y;
    if (c.telemetry) {
      c.acc_e[k] += static_cast<double>(e) * static_cast<double>(e);
      c.acc_d[k] += static_cast<double>(d) * static_cast<double>(d);
    }
  }
  /// This frame's entries (written by load_inputs and derive) become history.
  void advance_lines(bool tick) noexcept {
    const bool slow = c.m2 > 0;
    ++c.x.cur;
    if (c.s.buf) ++c.s.cur;
    if (slow && tick) ++c.u.cur;
    if (c.filtered) {
      ++c.xf.cur;
      if (slow) {
        ++c.ub.cur;
        c.fphase = (c.fphase + 1 == c.factor) ? 0 : c.fphase + 1;
        ++c.f[c.fphase].cur;
      }
    }
    if (c.mode == static_cast<int>(Mode::anc_offline)) ++c.pl.cur;
  }
  /// Node after node, each input checked first, in the reference's order of
  /// events (a sub-block with a non-finite input).
  void outputs_careful(const BlockIo<T>& io, std::size_t t, std::size_t f) noexcept {
    const bool offline = c.mode == static_cast<int>(Mode::anc_offline);
    const T* dk = io.d.data ? io.d.data + t : nullptr;
    for (std::size_t k = 0; k < c.n; ++k) {
      T d = dk ? dk[k * io.d.stride] : T{};
      T& x = node(c.x, k)[c.x.cur];
      T* s = c.s.buf ? &node(c.s, k)[c.s.cur] : nullptr;
      if (!finite(x) || !finite(d) || (s && !finite(*s))) {
        c.keep_current_input = true;
        sc.trip(sc.ctx, k);
        c.keep_current_input = false;
        if (!finite(x)) x = T{};
        if (!finite(d)) d = T{};
        if (s && !finite(*s)) *s = T{};
        derive(k, f);
      }
      const T y = node_y(k);
      node_output(io, t, f, k, y, d, offline ? node_plant_history(k) : T{});
    }
  }
  /// Phase after phase over all nodes (every y, then the watchdog and e in
  /// node order), so the independent per-node chains (dot → sum → e → step)
  /// overlap in the out-of-order window instead of running one after the
  /// other; the events are those of outputs_careful.
  void outputs_phased(const BlockIo<T>& io, std::size_t t, std::size_t f) noexcept {
    const bool offline = c.mode == static_cast<int>(Mode::anc_offline);
    const T* dk = io.d.data ? io.d.data + t : nullptr;
    T* yv = c.yk;
    T* hv = c.hk;
    for (std::size_t k = 0; k < c.n; ++k) {
      yv[k] = ynext_ok ? c.ynext[k] : node_y(k);
      if (offline) hv[k] = ynext_ok ? c.hnext[k] : node_plant_history(k);
    }
    ynext_ok = false;
    for (std::size_t k = 0; k < c.n; ++k)
      node_output(io, t, f, k, yv[k], dk ? dk[k * io.d.stride] : T{}, offline ? hv[k] : T{});
  }
  template <bool Careful>
  void sample(const BlockIo<T>& io, std::size_t t0, std::size_t f) noexcept {
    std::size_t& until_slow = *sc.until_slow;
    const bool tick = (until_slow == 0);
    until_slow = tick ? c.factor - 1 : until_slow - 1;
    const bool adapt = !sc.frozen && !sc.bypass && (c.every_sample || tick);
    advance_lines(tick);
    if constexpr (Careful) {
      outputs_careful(io, t0 + f, f);
    } else {
      outputs_phased(io, t0 + f, f);
    }
    if (!adapt) return;
    std::size_t& until_combine = *sc.until_combine;
    const bool combine = until_combine == 0;
    until_combine = combine ? c.combine_every - 1 : until_combine - 1;
    // With a combine and the next frame in this sub-block (its inputs and
    // derived rows are in the lines already, and nothing else changes the
    // weights or the windows before its y), the combine sums that frame's y
    // from the new weights while they are in registers (node_y's order).
    ynext_ok = !Careful && combine && f + 1 < nf;
    adapt_combine(combine, ynext_ok);
  }

  /// The regressor windows and the step sizes μ·e (NLMS: over the power of
  /// the windows) of every node for the current sample.
  void prepare_steps() noexcept {
    const std::size_t n = c.n;
    const bool slow = c.m2 > 0;
    const bool estimation = c.mode == static_cast<int>(Mode::estimation);
    const T** const r1 = c.rows;
    const T** const r2 = c.rows + n;
    for (std::size_t k = 0; k < n; ++k) {
      r1[k] = estimation ? win(c.x, k, c.m1p) : win(c.xf, k, c.m1p);
      r2[k] = slow ? (estimation ? win(c.u, k, c.m2p) : win(c.f[c.fphase], k, c.m2p)) : nullptr;
      T scale = c.err[k];
      if (c.normalized) {
        T p = masked_power(r1[k], c.mask, c.m1p);
        if (slow) p += masked_power(r2[k], c.mask + kUnit<T>, c.m2p);
        scale = (T(1) / (c.eps + p)) * scale;
      }
      c.steps[k] = sc.mu1 * scale;
      c.steps[n + k] = sc.mu2 * scale;
    }
  }

  /// φ = keep·w + step·r of one node over one chunk (nv values from i0)
  /// into out; without leakage w + step·r, one rounding where the target
  /// has FMA. In the first pad unit the padding lanes stay zero.
  template <bool Leak>
  static HWY_INLINE void adapt_chunk(T* out, const T* wk, const T* r, const T* mask, T keep, T step, std::size_t i0,
                                     std::size_t nv) noexcept {
    const std::size_t W = lanes<T>();
    WinReader<T> rk(r);
    const V<T> kv = splat(keep), sv = splat(step);
    std::size_t i = 0;
    if (i0 == 0) {
      for (; i < kUnit<T>; i += W) {
        const V<T> w = vload(wk + i);
        const V<T> v = fma(sv, rk.next(), Leak ? hn::Mul(kv, w) : w);
        vstore(out + i, keep_where(mask + i, v));
      }
    }
    for (; i < nv; i += W) {
      const V<T> w = vload(wk + i);
      vstore(out + i, fma(sv, rk.next(), Leak ? hn::Mul(kv, w) : w));
    }
  }

  /// Adapt then combine, chunk by chunk over the taps (kChunk vectors): φ of
  /// every node for one chunk goes to scratch, then w_k ← Σ_{l∈N_k} c_lk φ_l
  /// for that chunk, in place (l ascending). Without a combine, w ← φ. The
  /// working set of a chunk stays in L1, and there is no whole-row φ array
  /// (at N = 10, M1 + M2 = 320 the rows alone would fill most of L1).
  ///
  /// What a frame touches (weights, windows, the plant's taps and y history)
  /// can exceed L1 at large sizes (about 65 KB at N = 10, M1 + M2 = 320,
  /// Ls = 128, against 48 KB). Walked in the same order every frame, an LRU
  /// cache then misses on nearly everything, because each frame evicts the
  /// data the next frame needs first. So every other frame runs the chunks
  /// in reverse, and the next frame's plant history is summed at the end
  /// where the next frame starts: a frame begins with what the previous one
  /// touched last. The chunks are independent and the y partial sums are kept
  /// per chunk and added in order, so the order changes no bit.
  void adapt_combine(bool combine, bool next_y) noexcept {
    const std::size_t W = lanes<T>();
    constexpr std::size_t CW = kTapsChunk * kUnit<T>;
    const std::size_t n = c.n, len = c.wstride;
    prepare_steps();
    T* const w = c.w;
    T* const tmp = c.phi;                        // n × CW
    const bool tick_next = *sc.until_slow == 0;  // the next frame is a slow instant
    // Chunks 0 .. q1 − 1 cover w, q1 .. qn − 1 cover h; every other call in
    // reverse, the next frame's plant history at the end the next call starts from.
    const std::size_t q1 = c.wchunks, qn = c.wchunks + c.hchunks;
    const bool rev = c.reverse;
    c.reverse = !c.reverse;
    const bool plant_next = next_y && c.mode == static_cast<int>(Mode::anc_offline);
    if (plant_next && !rev)
      for (std::size_t k = 0; k < n; ++k) c.hnext[k] = node_plant_history(k, 1);
    for (std::size_t qi = 0; qi < qn; ++qi) {
      const std::size_t q = rev ? qn - 1 - qi : qi;
      const int seg = q >= q1 ? 1 : 0;
      const std::size_t base = seg ? c.m1p : 0, seglen = seg ? c.m2p : c.m1p;
      const T keep = T(1) - (seg ? sc.mu2 : sc.mu1) * c.leakage;
      const T* const* const rr = c.rows + (seg ? n : 0);
      const T* const st = c.steps + (seg ? n : 0);
      const std::size_t i0 = (seg ? q - q1 : q) * CW;
      const std::size_t nv = (seglen - i0 < CW ? seglen - i0 : CW);
      for (std::size_t k = 0; k < n; ++k) {
        T* const out = combine ? tmp + k * CW : w + k * len + base + i0;
        const T* const mask = c.mask + (seg ? kUnit<T> : 0);
        if (keep != T(1)) {
          adapt_chunk<true>(out, w + k * len + base + i0, rr[k] + i0, mask, keep, st[k], i0, nv);
        } else {
          adapt_chunk<false>(out, w + k * len + base + i0, rr[k] + i0, mask, keep, st[k], i0, nv);
        }
      }
      if (!combine) continue;
      for (std::size_t k = 0; k < n; ++k) {
        const std::uint32_t b = c.nb_row[k], e = c.nb_row[k + 1];
        T* const out = w + k * len + base + i0;
        // The next frame's regressor window (u advances at its slow instants).
        WinReader<T> rd;
        if (next_y) {
          const TapsLine<T>& L = seg ? c.u : c.x;
          rd = WinReader<T>(L.buf + k * L.stride + L.cur + (seg && !tick_next ? 0 : 1) + 1 - seglen + i0);
        }
        V<T> y0 = vzero<T>(), y1 = vzero<T>(), y2 = vzero<T>(), y3 = vzero<T>();
        std::size_t i = 0;
        for (; i + 8 * W <= nv; i += 8 * W)
          combine_run<T, 8>(out, tmp, c.nb_off, c.nb_c, b, e, i, next_y, rd, y0, y1, y2, y3);
        for (; i + 4 * W <= nv; i += 4 * W)
          combine_run<T, 4>(out, tmp, c.nb_off, c.nb_c, b, e, i, next_y, rd, y0, y1, y2, y3);
        for (; i < nv; i += W) combine_run<T, 1>(out, tmp, c.nb_off, c.nb_c, b, e, i, next_y, rd, y0, y1, y2, y3);
        if (next_y) vstore(c.ypart + (k * qn + q) * W, add(add(y0, y1), add(y2, y3)));
      }
    }
    if (plant_next && rev)
      for (std::size_t k = 0; k < n; ++k) c.hnext[k] = node_plant_history(k, 1);
    if (next_y)
      for (std::size_t k = 0; k < n; ++k) {  // the chunks' sums in order, as node_y
        const T* pk = c.ypart + k * qn * W;
        V<T> total = vload(pk);
        for (std::size_t q = 1; q < qn; ++q) total = add(total, vload(pk + q * W));
        c.ynext[k] = hsum<T>(total);
      }
  }
};

}  // namespace
}  // namespace taps

void taps_block_f32(TapsCore<float>& core, const BlockIo<float>& io, BlockSched<float>& sched) noexcept {
  taps::TapsKernel<float>{core, sched}.block(io);
}
void taps_block_f64(TapsCore<double>& core, const BlockIo<double>& io, BlockSched<double>& sched) noexcept {
  taps::TapsKernel<double>{core, sched}.block(io);
}
// What the dispatch tables hold: the kernels themselves are noexcept, which
// HWY_EXPORT's first-call wrapper cannot take.
TapsBlockFn<float> taps_kernel_f32() { return &taps_block_f32; }
TapsBlockFn<double> taps_kernel_f64() { return &taps_block_f64; }

}  // namespace HWY_NAMESPACE
}  // namespace anc::detail
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace anc::detail {

HWY_EXPORT(taps_kernel_f32);
HWY_EXPORT(taps_kernel_f64);

template <class T>
TapsBlockFn<T> taps_select(EngineConfig::Simd want, const char** name) noexcept {
  const std::int64_t target = simd_choose(want);
  *name = simd_names(target).taps;
  if constexpr (sizeof(T) == sizeof(float)) {
    return HWY_DISPATCH_TABLE(taps_kernel_f32)[simd_table_index(target)]();
  } else {
    return HWY_DISPATCH_TABLE(taps_kernel_f64)[simd_table_index(target)]();
  }
}

template TapsBlockFn<float> taps_select<float>(EngineConfig::Simd, const char**) noexcept;
template TapsBlockFn<double> taps_select<double>(EngineConfig::Simd, const char**) noexcept;

}  // namespace anc::detail
#endif  // HWY_ONCE
