// SPDX-License-Identifier: Apache-2.0
// The vector helpers of the node-major kernel (taps_kernel.cpp), in Highway
// ops: loads and stores, the window reader, dot products, the block FIR and
// the combine runs. Included once per Highway target by foreach_target.h
// (the guard toggles with HWY_TARGET_TOGGLE), so everything here lives in
// the target's own namespace.
//
// Vectors are at most one pad unit (64 bytes) wide: CappedTag, so a wider SVE
// implementation runs 64-byte vectors too. No vector is a class member or a
// lambda capture (SVE vectors are sizeless) except in the AVX-512 window
// reader.
#if defined(ANC_ENGINE_TAPS_SIMD_INL_H_) == defined(HWY_TARGET_TOGGLE)
#  ifdef ANC_ENGINE_TAPS_SIMD_INL_H_
#    undef ANC_ENGINE_TAPS_SIMD_INL_H_
#  else
#    define ANC_ENGINE_TAPS_SIMD_INL_H_
#  endif

#  include <hwy/highway.h>

#  include <cstddef>
#  include <cstdint>

HWY_BEFORE_NAMESPACE();
namespace anc::detail {
namespace HWY_NAMESPACE {
namespace taps {

namespace hn = hwy::HWY_NAMESPACE;

template <class T>
constexpr std::size_t kUnit = 64 / sizeof(T);  // the layout's pad unit
template <class T>
using Tag = hn::CappedTag<T, kUnit<T>>;
template <class T>
using V = hn::Vec<Tag<T>>;

template <class T>
HWY_INLINE std::size_t lanes() noexcept {
  return hn::Lanes(Tag<T>());
}
template <class T>
HWY_INLINE V<T> vload(const T* p) noexcept {
  return hn::LoadU(Tag<T>(), p);
}
template <class T>
HWY_INLINE void vstore(T* p, V<T> v) noexcept {
  hn::StoreU(v, Tag<T>(), p);
}
template <class T>
HWY_INLINE V<T> splat(T s) noexcept {
  return hn::Set(Tag<T>(), s);
}
template <class T>
HWY_INLINE V<T> vzero() noexcept {
  return hn::Zero(Tag<T>());
}
/// acc + a·b (fused where the target has FMA).
template <class V>
HWY_INLINE V fma(V a, V b, V acc) noexcept {
  return hn::MulAdd(a, b, acc);
}
template <class V>
HWY_INLINE V add(V a, V b) noexcept {
  return hn::Add(a, b);
}
/// Sum of the lanes (a fixed order per target).
template <class T>
HWY_INLINE T hsum(V<T> v) noexcept {
  return hn::GetLane(hn::SumOfLanes(Tag<T>(), v));
}
/// v where mask is non-zero, else +0.
template <class T>
HWY_INLINE V<T> keep_where(const T* mask, V<T> v) noexcept {
  return hn::IfThenZeroElse(hn::Eq(vload(mask), vzero<T>()), v);
}

template <class T>
inline bool finite(T v) noexcept {
  return (v - v) == T{};  // NOLINT(misc-redundant-expression): false for ±Inf and NaN
}

#  undef ANC_TAPS_PERMUTE
#  if HWY_TARGET == HWY_AVX3 || HWY_TARGET == HWY_AVX3_DL
/// AVX-512: windows are read by aligned loads and one two-source permute per
/// vector (vpermt2ps/pd), instead of a 64-byte load across two cache lines,
/// which costs about two loads (docs/performance.md). Highway 1.0 has no
/// two-table lookup, so this one op is the intrinsic on Highway's vectors.
#    define ANC_TAPS_PERMUTE 1
HWY_INLINE hn::Vec512<float> permute2(hn::Vec512<float> lo, hn::Vec512<float> hi,
                                      hn::Vec512<std::int32_t> idx) noexcept {
  return hn::Vec512<float>{_mm512_permutex2var_ps(lo.raw, idx.raw, hi.raw)};
}
HWY_INLINE hn::Vec512<double> permute2(hn::Vec512<double> lo, hn::Vec512<double> hi,
                                       hn::Vec512<std::int64_t> idx) noexcept {
  return hn::Vec512<double>{_mm512_permutex2var_pd(lo.raw, idx.raw, hi.raw)};
}
#  else
#    define ANC_TAPS_PERMUTE 0
#  endif

/// The consecutive vectors of a window that starts anywhere (the history
/// windows move by one entry per frame). AVX-512: aligned loads and a
/// permute (ANC_TAPS_PERMUTE), the values the unaligned load gives (the dot
/// products are bit for bit those of dot_acc); reads up to one vector past
/// the window (every line has a pad unit of slack after its room). Other
/// targets: unaligned loads.
template <class T>
struct WinReader {
  const T* a = nullptr;
#  if ANC_TAPS_PERMUTE
  using DI = hn::RebindToSigned<Tag<T>>;
  using E = hn::TFromD<DI>;
  V<T> lo{};
  hn::Vec<DI> idx{};  // lane i: entry shift + i of lo ‖ hi

  /// The aligned vector at or before p, and p's offset from it in elements.
  static const T* align_down(const T* p, E& shift) noexcept {
    const std::uintptr_t u = reinterpret_cast<std::uintptr_t>(p);
    shift = static_cast<E>((u & 63) / sizeof(T));
    return reinterpret_cast<const T*>(u & ~std::uintptr_t{63});
  }
  /// Lane i = shift + i. Iota(d, 0) is a constant; Iota(d, shift) would
  /// build the vector through memory (Highway 1.0), a store-forwarding stall.
  static HWY_INLINE hn::Vec<DI> index(E shift) noexcept { return hn::Add(hn::Iota(DI(), 0), hn::Set(DI(), shift)); }
#  endif

  WinReader() noexcept = default;  // reads nothing until assigned a window
  explicit WinReader(const T* p) noexcept : a(p) {
#  if ANC_TAPS_PERMUTE
    E shift = 0;
    a = align_down(p, shift);
    idx = index(shift);
    lo = vload(a);
#  endif
  }
  HWY_INLINE V<T> next() noexcept {
#  if ANC_TAPS_PERMUTE
    const V<T> hi = hn::Load(Tag<T>(), a + kUnit<T>);
    const V<T> v = permute2(lo, hi, idx);
    lo = hi;
    a += kUnit<T>;
    return v;
#  else
    const V<T> v = vload(a);
    a += lanes<T>();
    return v;
#  endif
  }
};

/// Σ w[i]·r[i] over len (a multiple of the pad unit) into four partial sums,
/// r a window (WinReader): the same sums as dot_acc.
template <class T>
HWY_INLINE void dot_acc_win(V<T>& a0, V<T>& a1, V<T>& a2, V<T>& a3, const T* w, const T* r, std::size_t len) noexcept {
  const std::size_t W = lanes<T>();
  WinReader<T> rd(r);
  std::size_t i = 0;
  for (; i + 4 * W <= len; i += 4 * W) {
    a0 = fma(vload(w + i), rd.next(), a0);
    a1 = fma(vload(w + i + W), rd.next(), a1);
    a2 = fma(vload(w + i + 2 * W), rd.next(), a2);
    a3 = fma(vload(w + i + 3 * W), rd.next(), a3);
  }
  for (; i + W <= len; i += W) a0 = fma(vload(w + i), rd.next(), a0);
}
template <class T>
HWY_INLINE T dot_win(const T* w, const T* r, std::size_t len) noexcept {
  V<T> a0 = vzero<T>(), a1 = vzero<T>(), a2 = vzero<T>(), a3 = vzero<T>();
  dot_acc_win(a0, a1, a2, a3, w, r, len);
  return hsum<T>(add(add(a0, a1), add(a2, a3)));
}

/// Σ a[i]·b[i] over len (a multiple of the pad unit) in four partial sums.
template <class T>
HWY_INLINE T dot(const T* a, const T* b, std::size_t len) noexcept {
  const std::size_t W = lanes<T>();
  V<T> a0 = vzero<T>(), a1 = vzero<T>(), a2 = vzero<T>(), a3 = vzero<T>();
  std::size_t i = 0;
  for (; i + 4 * W <= len; i += 4 * W) {
    a0 = fma(vload(a + i), vload(b + i), a0);
    a1 = fma(vload(a + i + W), vload(b + i + W), a1);
    a2 = fma(vload(a + i + 2 * W), vload(b + i + 2 * W), a2);
    a3 = fma(vload(a + i + 3 * W), vload(b + i + 3 * W), a3);
  }
  for (; i + W <= len; i += W) a0 = fma(vload(a + i), vload(b + i), a0);
  return hsum<T>(add(add(a0, a1), add(a2, a3)));
}
/// Σ r[i]² over a window whose first pad unit is masked (padding lanes out).
template <class T>
HWY_INLINE T masked_power(const T* r, const T* mask, std::size_t len) noexcept {
  const std::size_t W = lanes<T>();
  V<T> a0 = vzero<T>(), a1 = vzero<T>();
  for (std::size_t i = 0; i < kUnit<T> && i < len; i += W) {
    const V<T> z = keep_where(mask + i, vload(r + i));
    a0 = fma(z, z, a0);
  }
  for (std::size_t i = kUnit<T>; i < len; i += W) {
    const V<T> v = vload(r + i);
    a1 = fma(v, v, a1);
  }
  return hsum<T>(add(a0, a1));
}

#  if ANC_TAPS_PERMUTE
/// block_fir's four output vectors from aligned loads: five aligned vectors
/// x0..x4 in registers, and per tap a two-source permute at the tap's shift
/// (WinReader); the loads move on by one vector every W taps. The same
/// vectors as the unaligned loads, so the same sums.
template <class T>
HWY_INLINE void block_fir4_permute(T* out, const T* p, const T* taps, std::size_t len) noexcept {
  using R = WinReader<T>;
  using E = typename R::E;
  constexpr std::size_t W = kUnit<T>;
  E sh = 0;
  const T* a = R::align_down(p, sh);
  const Tag<T> d;
  V<T> x0 = hn::Load(d, a), x1 = hn::Load(d, a + W), x2 = hn::Load(d, a + 2 * W), x3 = hn::Load(d, a + 3 * W),
       x4 = hn::Load(d, a + 4 * W);
  V<T> a0 = vzero<T>(), a1 = vzero<T>(), a2 = vzero<T>(), a3 = vzero<T>();
  V<T> b0 = vzero<T>(), b1 = vzero<T>(), b2 = vzero<T>(), b3 = vzero<T>();
  for (std::size_t i = 0; i < len; i += 2) {
    const auto i0 = R::index(sh), i1 = R::index(static_cast<E>(sh + 1));  // sh + 1 <= W: the second source
    const V<T> t0 = splat(taps[i]), t1 = splat(taps[i + 1]);
    a0 = fma(t0, permute2(x0, x1, i0), a0);
    a1 = fma(t0, permute2(x1, x2, i0), a1);
    a2 = fma(t0, permute2(x2, x3, i0), a2);
    a3 = fma(t0, permute2(x3, x4, i0), a3);
    b0 = fma(t1, permute2(x0, x1, i1), b0);
    b1 = fma(t1, permute2(x1, x2, i1), b1);
    b2 = fma(t1, permute2(x2, x3, i1), b2);
    b3 = fma(t1, permute2(x3, x4, i1), b3);
    sh = static_cast<E>(sh + 2);
    if (sh >= static_cast<E>(W)) {
      sh = static_cast<E>(sh - static_cast<E>(W));
      a += W;
      x0 = x1, x1 = x2, x2 = x3, x3 = x4, x4 = hn::Load(d, a + 4 * W);
    }
  }
  vstore(out, add(a0, b0));
  vstore(out + W, add(a1, b1));
  vstore(out + 2 * W, add(a2, b2));
  vstore(out + 3 * W, add(a3, b3));
}
#  endif

/// out[j] = Σ_i taps[i]·in[j − len + 1 + i] for j in [j0, j1) (in and out point
/// at frame 0), vectorized over j: four vectors of frames at a time, even and
/// odd taps in separate sums (eight independent chains), then single vectors.
/// The last vector is computed and stored whole past j1 (the lines have a
/// pad unit of slack). Every output lane sums its taps in the same order
/// whichever loop computes it, so x′ and f do not depend on the block split
/// (a per-frame dot product for short tails would, and test_soa catches it).
template <class T>
HWY_INLINE void block_fir(T* out, const T* in, const T* taps, std::size_t len, std::size_t j0,
                          std::size_t j1) noexcept {
  const std::size_t W = lanes<T>();
  std::size_t j = j0;
  for (; j + 4 * W <= j1; j += 4 * W) {
    const T* p = in + j + 1 - len;
#  if ANC_TAPS_PERMUTE
    block_fir4_permute(out + j, p, taps, len);
#  else
    V<T> a0 = vzero<T>(), a1 = vzero<T>(), a2 = vzero<T>(), a3 = vzero<T>();
    V<T> b0 = vzero<T>(), b1 = vzero<T>(), b2 = vzero<T>(), b3 = vzero<T>();
    for (std::size_t i = 0; i < len; i += 2, p += 2) {
      const V<T> t0 = splat(taps[i]), t1 = splat(taps[i + 1]);
      a0 = fma(t0, vload(p), a0);
      a1 = fma(t0, vload(p + W), a1);
      a2 = fma(t0, vload(p + 2 * W), a2);
      a3 = fma(t0, vload(p + 3 * W), a3);
      b0 = fma(t1, vload(p + 1), b0);
      b1 = fma(t1, vload(p + 1 + W), b1);
      b2 = fma(t1, vload(p + 1 + 2 * W), b2);
      b3 = fma(t1, vload(p + 1 + 3 * W), b3);
    }
    vstore(out + j, add(a0, b0));
    vstore(out + j + W, add(a1, b1));
    vstore(out + j + 2 * W, add(a2, b2));
    vstore(out + j + 3 * W, add(a3, b3));
#  endif
  }
  for (; j < j1; j += W) {
    const T* p = in + j + 1 - len;
    V<T> a0 = vzero<T>(), b0 = vzero<T>();
    for (std::size_t i = 0; i < len; i += 2, p += 2) {
      a0 = fma(splat(taps[i]), vload(p), a0);
      b0 = fma(splat(taps[i + 1]), vload(p + 1), b0);
    }
    vstore(out + j, add(a0, b0));
  }
}

/// NaN or ±Inf anywhere in n values: any v·0 is then NaN. Returns the
/// running check (probe stays zero while every value is finite).
template <class T>
HWY_INLINE V<T> probe_copy(V<T> probe, const T* src, T* dst, std::size_t n, T& tail) noexcept {
  const std::size_t W = lanes<T>();
  const V<T> zero = vzero<T>();
  std::size_t i = 0;
  for (; i + W <= n; i += W) {
    const V<T> v = vload(src + i);
    probe = add(probe, hn::Mul(v, zero));
    if (dst) vstore(dst + i, v);
  }
  for (; i < n; ++i) {
    if (dst) dst[i] = src[i];
    tail += src[i] * T{};
  }
  return probe;
}

/// The combine of one node over one chunk of taps: out = Σ_j cw[j]·φ_{l_j},
/// Vectors at a time (1, 4 or 8), and with next_y the partial sums of the
/// next frame's y from the new weights against its window.
template <class T, std::size_t Vectors>
HWY_INLINE void combine_run(T* out, const T* tmp, const std::size_t* off, const T* cw, std::uint32_t b, std::uint32_t e,
                            std::size_t i, bool next_y, WinReader<T>& rd, V<T>& y0, V<T>& y1, V<T>& y2,
                            V<T>& y3) noexcept {
  const std::size_t W = lanes<T>();
  V<T> a0 = vzero<T>(), a1 = vzero<T>(), a2 = vzero<T>(), a3 = vzero<T>();
  V<T> a4 = vzero<T>(), a5 = vzero<T>(), a6 = vzero<T>(), a7 = vzero<T>();
  for (std::uint32_t j = b; j < e; ++j) {
    const V<T> cv = splat(cw[j]);
    const T* p = tmp + off[j] + i;
    a0 = fma(cv, vload(p), a0);
    if constexpr (Vectors >= 4) {
      a1 = fma(cv, vload(p + W), a1);
      a2 = fma(cv, vload(p + 2 * W), a2);
      a3 = fma(cv, vload(p + 3 * W), a3);
    }
    if constexpr (Vectors == 8) {
      a4 = fma(cv, vload(p + 4 * W), a4);
      a5 = fma(cv, vload(p + 5 * W), a5);
      a6 = fma(cv, vload(p + 6 * W), a6);
      a7 = fma(cv, vload(p + 7 * W), a7);
    }
  }
  vstore(out + i, a0);
  if constexpr (Vectors >= 4) {
    vstore(out + i + W, a1);
    vstore(out + i + 2 * W, a2);
    vstore(out + i + 3 * W, a3);
  }
  if constexpr (Vectors == 8) {
    vstore(out + i + 4 * W, a4);
    vstore(out + i + 5 * W, a5);
    vstore(out + i + 6 * W, a6);
    vstore(out + i + 7 * W, a7);
  }
  if (!next_y) return;
  y0 = fma(a0, rd.next(), y0);
  if constexpr (Vectors >= 4) {
    y1 = fma(a1, rd.next(), y1);
    y2 = fma(a2, rd.next(), y2);
    y3 = fma(a3, rd.next(), y3);
  }
  if constexpr (Vectors == 8) {
    y0 = fma(a4, rd.next(), y0);
    y1 = fma(a5, rd.next(), y1);
    y2 = fma(a6, rd.next(), y2);
    y3 = fma(a7, rd.next(), y3);
  }
}

}  // namespace taps
}  // namespace HWY_NAMESPACE
}  // namespace anc::detail
HWY_AFTER_NAMESPACE();

#endif  // ANC_ENGINE_TAPS_SIMD_INL_H_
