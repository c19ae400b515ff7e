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
// Vectors are at most one pad unit (64 bytes) wide: CappedTag, so a wider SVE
// implementation runs 64-byte vectors too. No vector is a class member or a
// lambda capture (SVE vectors are sizeless) except in the AVX-512 window
// reader.
//
// Real-time: no allocation, no locks, no exceptions, no system calls.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "taps_kernel.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include "simd_dispatch.hpp"
#include "taps_core.hpp"

HWY_BEFORE_NAMESPACE();
namespace anc::detail {
namespace HWY_NAMESPACE {
namespace {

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

#undef ANC_TAPS_PERMUTE
#if HWY_TARGET == HWY_AVX3 || HWY_TARGET == HWY_AVX3_DL
/// AVX-512: windows are read by aligned loads and one two-source permute per
/// vector (vpermt2ps/pd), instead of a 64-byte load across two cache lines,
/// which costs about two loads (docs/performance.md). Highway 1.0 has no
/// two-table lookup, so this one op is the intrinsic on Highway's vectors.
#  define ANC_TAPS_PERMUTE 1
HWY_INLINE hn::Vec512<float> permute2(hn::Vec512<float> lo, hn::Vec512<float> hi,
                                      hn::Vec512<std::int32_t> idx) noexcept {
  return hn::Vec512<float>{_mm512_permutex2var_ps(lo.raw, idx.raw, hi.raw)};
}
HWY_INLINE hn::Vec512<double> permute2(hn::Vec512<double> lo, hn::Vec512<double> hi,
                                       hn::Vec512<std::int64_t> idx) noexcept {
  return hn::Vec512<double>{_mm512_permutex2var_pd(lo.raw, idx.raw, hi.raw)};
}
#else
#  define ANC_TAPS_PERMUTE 0
#endif

/// The consecutive vectors of a window that starts anywhere (the history
/// windows move by one entry per frame). AVX-512: aligned loads and a
/// permute (ANC_TAPS_PERMUTE), the values the unaligned load gives (the dot
/// products are bit for bit those of dot_acc); reads up to one vector past
/// the window (every line has a pad unit of slack after its room). Other
/// targets: unaligned loads.
template <class T>
struct WinReader {
  const T* a = nullptr;
#if ANC_TAPS_PERMUTE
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
#endif

  WinReader() noexcept = default;  // reads nothing until assigned a window
  explicit WinReader(const T* p) noexcept : a(p) {
#if ANC_TAPS_PERMUTE
    E shift = 0;
    a = align_down(p, shift);
    idx = index(shift);
    lo = vload(a);
#endif
  }
  HWY_INLINE V<T> next() noexcept {
#if ANC_TAPS_PERMUTE
    const V<T> hi = hn::Load(Tag<T>(), a + kUnit<T>);
    const V<T> v = permute2(lo, hi, idx);
    lo = hi;
    a += kUnit<T>;
    return v;
#else
    const V<T> v = vload(a);
    a += lanes<T>();
    return v;
#endif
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

#if ANC_TAPS_PERMUTE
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
#endif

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
#if ANC_TAPS_PERMUTE
    block_fir4_permute(out + j, p, taps, len);
#else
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
#endif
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

void taps_block_f32(TapsCore<float>& core, const BlockIo<float>& io, BlockSched<float>& sched) noexcept {
  TapsKernel<float>{core, sched}.block(io);
}
void taps_block_f64(TapsCore<double>& core, const BlockIo<double>& io, BlockSched<double>& sched) noexcept {
  TapsKernel<double>{core, sched}.block(io);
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
