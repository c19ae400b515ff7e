// SPDX-License-Identifier: Apache-2.0
// The adapt-then-combine rows of the SoA kernel (soa_kernel-inl.h): φ rows =
// keep·w + step·r, then w ← Σ_l c_lk φ_l (or w ← φ without a combine). Per
// Highway target (see soa_simd-inl.h).
//
// Every output element sums its neighbours l in ascending order (the
// reference's order), in both variants (the fast one fuses), except the slot
// combine, which the fast variant alone plans (soa_core.cpp, plan_slots).
// With one vector of lanes (CH = 1, 64-byte vectors) lane l of φ is
// broadcast by a permute in a register: a wide store does not forward to a
// narrow load, so broadcast loads of a row just stored wait until the store
// commits, which would serialize the row groups of the combine. The mixed
// combine splits the broadcasts between permutes (shuffle port) and
// broadcast loads (load ports); the fixed latency of the loads only pays off
// for longer neighbour lists (kMixedMinNeighbours).
#if defined(ANC_ENGINE_SOA_COMBINE_INL_H_) == defined(HWY_TARGET_TOGGLE)
#  ifdef ANC_ENGINE_SOA_COMBINE_INL_H_
#    undef ANC_ENGINE_SOA_COMBINE_INL_H_
#  else
#    define ANC_ENGINE_SOA_COMBINE_INL_H_
#  endif

#  include <cstddef>
#  include <cstdint>

#  include "soa_io-inl.h"

HWY_BEFORE_NAMESPACE();
namespace anc::detail {
namespace HWY_NAMESPACE {
namespace soa {

/// Rows of the fused adapt-combine per pass (the combination column is loaded
/// once per group; the per-element summation order does not depend on it).
inline constexpr std::size_t kGroup = 8;
/// Of each group of kGroup rows of the mixed combine, this many broadcast by
/// a permute, the others by a broadcast load.
inline constexpr std::size_t kPermuteRows = 4;
/// The mixed combine from this many neighbours on; below, the unfused one.
inline constexpr std::uint32_t kMixedMinNeighbours = 6;

template <class T, std::size_t CH, bool X>
struct Combine : Io<T, CH, X> {
  using B = Io<T, CH, X>;
  using B::B;
  using B::c;
  using B::NC;
  using B::P;
  using B::W;
  using E = hn::TFromD<DI<T>>;
  /// One vector of lanes: the permute paths.
  static constexpr bool kPermute = !HWY_HAVE_SCALABLE && CH == 1;

  /// φ = keep·w + step·r (keep = 1: w + step·r, exact as well).
  template <bool Unit>
  static HWY_INLINE V<T> phi(V<T> kv, V<T> w, V<T> sv, V<T> r) noexcept {
    return madd<X>(sv, r, Unit ? w : hn::Mul(kv, w));
  }

  /// φ rows out[i] = keep·w[i] + step·r[i] (no combine, or its first phase);
  /// the step of chunk 0 in sv when reg (CH = 1), else the step row.
  void phi_rows(T* out, const T* wt, std::size_t rows, const T* rb, std::size_t rs, T keep, const T* step, bool reg,
                V<T> sv) const noexcept {
    const V<T> kv = splat(keep);
    if (reg) {
      if (keep == T(1)) {
        for (std::size_t i = 0; i < rows; ++i, out += P(), wt += P(), rb += rs)
          vstore(out, phi<true>(kv, vload(wt), sv, vload(rb)));
        return;
      }
      for (std::size_t i = 0; i < rows; ++i, out += P(), wt += P(), rb += rs)
        vstore(out, phi<false>(kv, vload(wt), sv, vload(rb)));
      return;
    }
    for (std::size_t i = 0; i < rows; ++i, out += P(), wt += P(), rb += rs)
      for (std::size_t q = 0; q < NC(); ++q)
        vstore(out + q * W(), phi<false>(kv, vload(wt + q * W()), vload(step + q * W()), vload(rb + q * W())));
  }

  /// w[i] = Σ_l c_lk φ[i]_l for rows [i0, i0 + 8) of chunk q, the neighbours
  /// [lb, le) (broadcast loads of φ).
  void combine_eight(T* wt, const T* phi_rows_, std::size_t i0, std::size_t q, const std::uint32_t* lb,
                     const std::uint32_t* le) const noexcept {
    const T* t = phi_rows_ + i0 * P();
    const T* cb = c.comb + q * W();
    V<T> a0 = vzero<T>(), a1 = a0, a2 = a0, a3 = a0, a4 = a0, a5 = a0, a6 = a0, a7 = a0;
    for (const std::uint32_t* j = lb; j != le; ++j) {
      const std::size_t l = *j;
      const V<T> cv = vload(cb + l * P());
      a0 = madd<X>(splat(t[l]), cv, a0);
      a1 = madd<X>(splat(t[P() + l]), cv, a1);
      a2 = madd<X>(splat(t[2 * P() + l]), cv, a2);
      a3 = madd<X>(splat(t[3 * P() + l]), cv, a3);
      a4 = madd<X>(splat(t[4 * P() + l]), cv, a4);
      a5 = madd<X>(splat(t[5 * P() + l]), cv, a5);
      a6 = madd<X>(splat(t[6 * P() + l]), cv, a6);
      a7 = madd<X>(splat(t[7 * P() + l]), cv, a7);
    }
    T* o = wt + i0 * P() + q * W();
    vstore(o, a0);
    vstore(o + P(), a1);
    vstore(o + 2 * P(), a2);
    vstore(o + 3 * P(), a3);
    vstore(o + 4 * P(), a4);
    vstore(o + 5 * P(), a5);
    vstore(o + 6 * P(), a6);
    vstore(o + 7 * P(), a7);
  }
  /// w[i] = Σ_l c_lk φ[i]_l, kGroup rows at a time (l ascending per element).
  void combine_rows(T* wt, const T* phi_src, std::size_t rows) const noexcept {
    for (std::size_t q = 0; q < NC(); ++q) {
      const std::size_t lq = q * W() / (64 / sizeof(T));
      const std::uint32_t* lb = c.chunk_l + c.chunk_row[lq];
      const std::uint32_t* le = c.chunk_l + c.chunk_row[lq + 1];
      const T* cb = c.comb + q * W();
      std::size_t i0 = 0;
      for (; i0 + kGroup <= rows; i0 += kGroup) combine_eight(wt, phi_src, i0, q, lb, le);
      for (; i0 < rows; ++i0) {
        V<T> a = vzero<T>();
        for (const std::uint32_t* j = lb; j != le; ++j)
          a = madd<X>(splat(phi_src[i0 * P() + *j]), vload(cb + *j * P()), a);
        vstore(wt + i0 * P() + q * W(), a);
      }
    }
  }

  /// φ rows and, with combine, w ← Σ_l c_lk φ_l, kGroup rows at a time: each
  /// weight row is read and written once (φ of a group in c.tmp).
  void update_rows(T* wt, std::size_t rows, const T* rb, std::size_t rs, T keep, const T* step, bool combine, bool reg,
                   V<T> sv) noexcept {
    if constexpr (kPermute) {
      if (combine) {
        update_rows_permute(wt, rows, rb, rs, splat(keep), reg ? sv : vload(step));
        return;
      }
    }
    for (std::size_t i0 = 0; i0 < rows; i0 += kGroup) {
      const std::size_t nr = (rows - i0 < kGroup) ? rows - i0 : kGroup;
      phi_rows(combine ? c.tmp : wt + i0 * P(), wt + i0 * P(), nr, rb + i0 * rs, rs, keep, step, reg, sv);
      if (!combine) continue;
      for (std::size_t q = 0; q < NC(); ++q) {
        const std::size_t lq = q * W() / (64 / sizeof(T));
        const std::uint32_t* lb = c.chunk_l + c.chunk_row[lq];
        const std::uint32_t* le = c.chunk_l + c.chunk_row[lq + 1];
        if (nr == kGroup) {
          combine_eight(wt + i0 * P(), c.tmp, 0, q, lb, le);
          continue;
        }
        for (std::size_t r = 0; r < nr; ++r) {
          V<T> a = vzero<T>();
          for (const std::uint32_t* j = lb; j != le; ++j)
            a = madd<X>(splat(c.tmp[r * P() + *j]), vload(c.comb + *j * P() + q * W()), a);
          vstore(wt + (i0 + r) * P() + q * W(), a);
        }
      }
    }
  }

#  if !HWY_HAVE_SCALABLE
  /// update_rows with combine for one vector of lanes: φ rows stay in
  /// registers; lane l is broadcast by a permute. Same per-element order.
  void update_rows_permute(T* wt, std::size_t rows, const T* rb, std::size_t rs, V<T> kv, V<T> sv) noexcept {
    const std::uint32_t* lb = c.chunk_l + c.chunk_row[0];
    const std::uint32_t* le = c.chunk_l + c.chunk_row[1];
    std::size_t i0 = 0;
    for (; i0 + kGroup <= rows; i0 += kGroup) {
      const T* wr = wt + i0 * W();
      const T* rr = rb + i0 * rs;
      V<T> p[kGroup], a[kGroup];
#    pragma GCC unroll 8
      for (std::size_t r = 0; r < kGroup; ++r) {
        p[r] = phi<false>(kv, vload(wr + r * W()), sv, vload(rr + r * rs));
        a[r] = vzero<T>();
      }
      for (const std::uint32_t* j = lb; j != le; ++j) {
        const V<T> cv = vload(c.comb + *j * W());
        const VI<T> ix = lane_index<T>(*j);
#    pragma GCC unroll 8
        for (std::size_t r = 0; r < kGroup; ++r) a[r] = madd<X>(permute<T>(p[r], ix), cv, a[r]);
      }
#    pragma GCC unroll 8
      for (std::size_t r = 0; r < kGroup; ++r) vstore(wt + (i0 + r) * W(), a[r]);
    }
    for (; i0 < rows; ++i0) {
      const V<T> p = phi<false>(kv, vload(wt + i0 * W()), sv, vload(rb + i0 * rs));
      V<T> a = vzero<T>();
      for (const std::uint32_t* j = lb; j != le; ++j)
        a = madd<X>(permute<T>(p, lane_index<T>(*j)), vload(c.comb + *j * W()), a);
      vstore(wt + i0 * W(), a);
    }
  }

  /// The combine for one vector of lanes from φ rows in scratch, balancing
  /// the shuffle and the load ports (see the file comment): 16 rows per pass
  /// where possible (the per-neighbour overhead is shared by twice the rows),
  /// then 8. Same per-element order (l ascending).
  void combine_rows_mixed(T* wt, const T* phi_src, std::size_t rows) const noexcept {
    std::size_t i0 = 0;
    for (; i0 + 2 * kGroup <= rows; i0 += 2 * kGroup) combine_group<2 * kGroup, 2 * kPermuteRows>(wt, phi_src, i0);
    for (; i0 + kGroup <= rows; i0 += kGroup) combine_group<kGroup, kPermuteRows>(wt, phi_src, i0);
    const std::uint32_t* lb = c.chunk_l + c.chunk_row[0];
    const std::uint32_t* le = c.chunk_l + c.chunk_row[1];
    for (; i0 < rows; ++i0) {
      const V<T> p = vload(phi_src + i0 * W());
      V<T> a = vzero<T>();
      for (const std::uint32_t* j = lb; j != le; ++j)
        a = madd<X>(permute<T>(p, lane_index<T>(*j)), vload(c.comb + *j * W()), a);
      vstore(wt + i0 * W(), a);
    }
  }
  /// G rows from i0: the first PR broadcast lane l by a permute of the row,
  /// the others by a broadcast load (l ascending per element).
  template <std::size_t G, std::size_t PR>
  void combine_group(T* wt, const T* phi_src, std::size_t i0) const noexcept {
    const std::uint32_t* lb = c.chunk_l + c.chunk_row[0];
    const std::uint32_t* le = c.chunk_l + c.chunk_row[1];
    const T* t = phi_src + i0 * W();
    V<T> p[PR], a[G];
#    pragma GCC unroll 16
    for (std::size_t r = 0; r < PR; ++r) p[r] = vload(t + r * W());
#    pragma GCC unroll 16
    for (std::size_t r = 0; r < G; ++r) a[r] = vzero<T>();
    for (const std::uint32_t* j = lb; j != le; ++j) {
      const std::size_t l = *j;
      const V<T> cv = vload(c.comb + l * W());
      const VI<T> ix = lane_index<T>(l);
#    pragma GCC unroll 16
      for (std::size_t r = 0; r < PR; ++r) a[r] = madd<X>(permute<T>(p[r], ix), cv, a[r]);
#    pragma GCC unroll 16
      for (std::size_t r = PR; r < G; ++r) a[r] = madd<X>(splat(t[r * W() + l]), cv, a[r]);
    }
    T* o = wt + i0 * W();
#    pragma GCC unroll 16
    for (std::size_t r = 0; r < G; ++r) vstore(o + r * W(), a[r]);
  }

  /// The slot combine for one vector of lanes (SoaCore::nslots), fused with
  /// the φ rows: φ never goes to scratch. Per row, the node's own term, one
  /// permute and MulAdd per further slot, the extra neighbours' lanes
  /// broadcast by permutes, then the helper lanes folded in (each slot's
  /// index and coefficients loaded once for a group of rows).
  void fused_slots(T* wt, std::size_t rows, const T* rb, std::size_t rs, T keep, V<T> sv) const noexcept {
    if (keep == T(1)) {
      fused_slots<true>(wt, rows, rb, rs, splat(keep), sv);
    } else {
      fused_slots<false>(wt, rows, rb, rs, splat(keep), sv);
    }
  }
  template <bool Unit>
  void fused_slots(T* wt, std::size_t rows, const T* rb, std::size_t rs, V<T> kv, V<T> sv) const noexcept {
    std::size_t i0 = 0;
    for (; i0 + 2 * kGroup <= rows; i0 += 2 * kGroup) slots_fused<2 * kGroup, Unit>(wt, rb, rs, kv, sv, i0);
    for (; i0 + kGroup <= rows; i0 += kGroup) slots_fused<kGroup, Unit>(wt, rb, rs, kv, sv, i0);
    for (; i0 < rows; ++i0) slots_fused<1, Unit>(wt, rb, rs, kv, sv, i0);
  }
  template <std::size_t G, bool Unit>
  void slots_fused(T* wt, const T* rb, std::size_t rs, V<T> kv, V<T> sv, std::size_t i0) const noexcept {
    T* o = wt + i0 * W();
    const T* rr = rb + i0 * rs;
    V<T> p[G], a[G];
    const V<T> c0 = vload(c.slot_coef);
#    pragma GCC unroll 16
    for (std::size_t r = 0; r < G; ++r) {
      p[r] = phi<Unit>(kv, vload(o + r * W()), sv, vload(rr + r * rs));
      a[r] = hn::Mul(c0, p[r]);
    }
    for (std::size_t s = 1; s < c.nslots; ++s) {
      const VI<T> ix = hn::LoadU(DI<T>(), reinterpret_cast<const E*>(c.slot_idx + s * 64));
      const V<T> cf = vload(c.slot_coef + s * W());
#    pragma GCC unroll 16
      for (std::size_t r = 0; r < G; ++r) a[r] = madd<X>(cf, permute<T>(p[r], ix), a[r]);
    }
    for (std::size_t e = 0; e < c.nextra; ++e) {
      const VI<T> ix = lane_index<T>(c.extra_l[e]);
      const V<T> cf = vload(c.extra_coef + e * W());
#    pragma GCC unroll 16
      for (std::size_t r = 0; r < G; ++r) a[r] = madd<X>(cf, permute<T>(p[r], ix), a[r]);
    }
    fold_helpers<G>(a);
#    pragma GCC unroll 16
    for (std::size_t r = 0; r < G; ++r) vstore(o + r * W(), a[r]);
  }
  /// Each helper lane's sum into its node's lane (lane k takes lane
  /// fold_idx[k] of the sum, or zero from W on), the helper lanes cleared
  /// (fold_keep), so padding lanes of w stay zero (SoaCore::nhelp).
  template <std::size_t G>
  void fold_helpers(V<T> (&a)[G]) const noexcept {
    if (c.nhelp == 0) return;
    const DI<T> di;
    const VI<T> fx = hn::LoadU(di, reinterpret_cast<const E*>(c.fold_idx));
    const VI<T> ix = hn::And(fx, hn::Set(di, static_cast<E>(W() - 1)));
    const V<T> inside = hn::BitCast(D<T>(), hn::VecFromMask(di, hn::Lt(fx, hn::Set(di, static_cast<E>(W())))));
    const V<T> keep = hn::BitCast(D<T>(), hn::LoadU(di, reinterpret_cast<const E*>(c.fold_keep)));
#    pragma GCC unroll 16
    for (std::size_t r = 0; r < G; ++r) a[r] = hn::Add(hn::And(a[r], keep), hn::And(permute<T>(a[r], ix), inside));
  }
#  else
  void update_rows_permute(T*, std::size_t, const T*, std::size_t, V<T>, V<T>) noexcept {}
  void combine_rows_mixed(T* wt, const T* phi_src, std::size_t rows) const noexcept { combine_rows(wt, phi_src, rows); }
  void fused_slots(T*, std::size_t, const T*, std::size_t, T, V<T>) const noexcept {}
#  endif
};

}  // namespace soa
}  // namespace HWY_NAMESPACE
}  // namespace anc::detail
HWY_AFTER_NAMESPACE();

#endif  // ANC_ENGINE_SOA_COMBINE_INL_H_
