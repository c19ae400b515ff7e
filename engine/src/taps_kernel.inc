// The per-block kernel of the node-major engine path (taps_core.hpp), included
// by one translation unit per instruction set (taps_kernel_<isa>.cpp), each
// compiled with its own -m flags and -ffp-contract=fast. Internal linkage and
// no standard-library templates, as in soa_kernel.inc.
//
// Per sample, node by node in the reference's order: the input check, the
// decimator (at slow instants), x′, ū and f, y with the output watchdog, e,
// and the adapt φ_k, ψ_k (it needs only node k's own state, so it follows
// node k's output directly, while its rows are in cache). Then the combine of
// every node over its CSR neighbour list. Dot products use partial sums and
// FMAs: results equal the reference within rounding (test_soa).
//
// Real-time: no allocation, no locks, no exceptions, no system calls.
#include "taps_core.hpp"

#ifndef ANC_TAPS_KERNEL_NAME
#  error "define ANC_TAPS_KERNEL_NAME before including taps_kernel.inc"
#endif
#ifndef ANC_TAPS_VECTOR_BYTES
#  define ANC_TAPS_VECTOR_BYTES 64
#endif

namespace anc::detail {
namespace {

template <class T>
struct TVecOf;
template <>
struct TVecOf<float> {
  typedef float type __attribute__((vector_size(ANC_TAPS_VECTOR_BYTES)));
};
template <>
struct TVecOf<double> {
  typedef double type __attribute__((vector_size(ANC_TAPS_VECTOR_BYTES)));
};
template <class T>
using V = typename TVecOf<T>::type;
template <class T>
struct TIVecOf;
template <>
struct TIVecOf<float> {
  typedef std::int32_t elem;
  typedef std::int32_t type __attribute__((vector_size(ANC_TAPS_VECTOR_BYTES)));
};
template <>
struct TIVecOf<double> {
  typedef std::int64_t elem;
  typedef std::int64_t type __attribute__((vector_size(ANC_TAPS_VECTOR_BYTES)));
};
template <class T>
using IV = typename TIVecOf<T>::type;  // lane indices for __builtin_shuffle
template <class T>
constexpr std::size_t kW = ANC_TAPS_VECTOR_BYTES / sizeof(T);  // lanes per native vector
template <class T>
constexpr std::size_t kUnit = 64 / sizeof(T);  // the layout's pad unit

template <class T>
inline V<T> vload(const T* p) noexcept {
  V<T> v;
  __builtin_memcpy(&v, p, sizeof v);
  return v;
}
template <class T>
inline void vstore(T* p, V<T> v) noexcept {
  __builtin_memcpy(p, &v, sizeof v);
}
template <class T>
inline V<T> splat(T s) noexcept {
  return (V<T>{} + T(1)) * s;  // s·1 is exact; V{} + s would turn −0 into +0
}

/// Sum of the lanes, halving (512 → 256 → 128 bits → 1 lane; the wide adds
/// first), all in registers. Vector extensions and __builtin_shufflevector
/// (GCC >= 12, Clang): intrinsics with memcpy casts went through the stack,
/// and a wide store does not forward to the narrower reloads.
template <class T, std::size_t N>
struct Half {
  typedef T type __attribute__((vector_size(N * sizeof(T) / 2)));
};
template <class T>
inline T hsum(V<T> v) noexcept {
  constexpr std::size_t N = kW<T>;
  if constexpr (N == 16) {
    const typename Half<T, 16>::type a =
        __builtin_shufflevector(v, v, 0, 1, 2, 3, 4, 5, 6, 7) + __builtin_shufflevector(v, v, 8, 9, 10, 11, 12, 13, 14, 15);
    const typename Half<T, 8>::type b = __builtin_shufflevector(a, a, 0, 1, 2, 3) + __builtin_shufflevector(a, a, 4, 5, 6, 7);
    const typename Half<T, 4>::type c2 = __builtin_shufflevector(b, b, 0, 1) + __builtin_shufflevector(b, b, 2, 3);
    return c2[0] + c2[1];
  } else if constexpr (N == 8) {
    const typename Half<T, 8>::type b = __builtin_shufflevector(v, v, 0, 1, 2, 3) + __builtin_shufflevector(v, v, 4, 5, 6, 7);
    const typename Half<T, 4>::type c2 = __builtin_shufflevector(b, b, 0, 1) + __builtin_shufflevector(b, b, 2, 3);
    return c2[0] + c2[1];
  } else if constexpr (N == 4) {
    const typename Half<T, 4>::type c2 = __builtin_shufflevector(v, v, 0, 1) + __builtin_shufflevector(v, v, 2, 3);
    return c2[0] + c2[1];
  } else if constexpr (N == 2) {
    return v[0] + v[1];
  } else {
    T s{};
    for (std::size_t i = 0; i < N; ++i) s += v[i];
    return s;
  }
}

template <class T>
inline bool finite(T v) noexcept {
  return (v - v) == T{};  // false for ±Inf and NaN
}

/// The consecutive native vectors of a window that starts anywhere (the
/// history windows move by one entry per frame), read by aligned loads and
/// one two-source permute per vector (AVX-512: vpermt2ps/pd), instead of a
/// 64-byte load across two cache lines, which costs about two loads
/// (docs/performance.md). The vectors are the values the unaligned
/// load gives (the dot products are bit for bit those of dot_acc). Reads up to one vector past the
/// window (every line has a pad unit of slack after its room). Other builds:
/// unaligned loads (AVX2 has no two-source variable permute).
template <class T>
struct WinReader {
#if ANC_TAPS_VECTOR_BYTES == 64 && defined(__AVX512F__) && defined(__GNUC__) && !defined(__clang__)
  static constexpr bool kPermute = true;
#else
  static constexpr bool kPermute = false;
#endif
  static constexpr std::size_t W = kW<T>;
  const T* a = nullptr;
  V<T> lo{};
  IV<T> idx{};  // lane i: entry shift + i of lo ‖ hi

  using E = typename TIVecOf<T>::elem;
  /// Lane i = i (kPermute builds: 16 floats or 8 doubles).
  static IV<T> iota() noexcept {
    if constexpr (W == 16) {
      return IV<T>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};
    } else {
      return IV<T>{0, 1, 2, 3, 4, 5, 6, 7};
    }
  }
  /// The aligned vector at or before p, and p's offset from it in elements.
  static const T* align_down(const T* p, E& shift) noexcept {
    const std::uintptr_t u = reinterpret_cast<std::uintptr_t>(p);
    shift = static_cast<E>((u & (sizeof(V<T>) - 1)) / sizeof(T));
    return reinterpret_cast<const T*>(u & ~std::uintptr_t{sizeof(V<T>) - 1});
  }

  WinReader() noexcept = default;  // reads nothing until assigned a window
  explicit WinReader(const T* p) noexcept : a(p) {
    if constexpr (kPermute) {
      E shift = 0;
      a = align_down(p, shift);
      idx = iota() + shift;
      lo = vload(a);
    }
  }
  V<T> next() noexcept {
    if constexpr (kPermute) {
      const V<T> hi = vload(a + W);
      const V<T> v = __builtin_shuffle(lo, hi, idx);
      lo = hi;
      a += W;
      return v;
    } else {
      const V<T> v = vload(a);
      a += W;
      return v;
    }
  }
};

/// Σ w[i]·r[i] over len (a multiple of the pad unit) into four partial sums,
/// r a window (WinReader): the same sums as dot_acc.
template <class T>
inline void dot_acc_win(V<T>& a0, V<T>& a1, V<T>& a2, V<T>& a3, const T* w, const T* r, std::size_t len) noexcept {
  constexpr std::size_t W = kW<T>;
  WinReader<T> rd(r);
  std::size_t i = 0;
  for (; i + 4 * W <= len; i += 4 * W) {
    a0 += vload(w + i) * rd.next();
    a1 += vload(w + i + W) * rd.next();
    a2 += vload(w + i + 2 * W) * rd.next();
    a3 += vload(w + i + 3 * W) * rd.next();
  }
  for (; i + W <= len; i += W) a0 += vload(w + i) * rd.next();
}
template <class T>
inline T dot_win(const T* w, const T* r, std::size_t len) noexcept {
  V<T> a0{}, a1{}, a2{}, a3{};
  dot_acc_win(a0, a1, a2, a3, w, r, len);
  return hsum<T>((a0 + a1) + (a2 + a3));
}

/// Σ a[i]·b[i] over len (a multiple of the pad unit) into four partial sums.
template <class T>
inline void dot_acc(V<T>& a0, V<T>& a1, V<T>& a2, V<T>& a3, const T* a, const T* b, std::size_t len) noexcept {
  constexpr std::size_t W = kW<T>;
  std::size_t i = 0;
  for (; i + 4 * W <= len; i += 4 * W) {
    a0 += vload(a + i) * vload(b + i);
    a1 += vload(a + i + W) * vload(b + i + W);
    a2 += vload(a + i + 2 * W) * vload(b + i + 2 * W);
    a3 += vload(a + i + 3 * W) * vload(b + i + 3 * W);
  }
  for (; i + W <= len; i += W) a0 += vload(a + i) * vload(b + i);
}
template <class T>
inline T dot(const T* a, const T* b, std::size_t len) noexcept {
  V<T> a0{}, a1{}, a2{}, a3{};
  dot_acc(a0, a1, a2, a3, a, b, len);
  return hsum<T>((a0 + a1) + (a2 + a3));
}
/// Σ r[i]² over a window whose first pad unit is masked (padding lanes out).
template <class T>
inline T masked_power(const T* r, const T* mask, std::size_t len) noexcept {
  constexpr std::size_t W = kW<T>;
  V<T> a0{}, a1{};
  for (std::size_t i = 0; i < kUnit<T> && i < len; i += W) {
    const V<T> v = vload(r + i);
    const V<T> m = vload(mask + i);
    const V<T> z = m != V<T>{} ? v : V<T>{};
    a0 += z * z;
  }
  for (std::size_t i = kUnit<T>; i < len; i += W) {
    const V<T> v = vload(r + i);
    a1 += v * v;
  }
  return hsum<T>(a0 + a1);
}
/// out[j] = Σ_i taps[i]·in[j − len + 1 + i] for j in [j0, j1) (in and out point
/// at frame 0), vectorized over j: four vectors of frames at a time, even and
/// odd taps in separate sums (eight independent chains), then single vectors.
/// The last vector is computed and stored whole past j1 (the lines have a
/// pad unit of slack). Every output lane sums its taps in the same order
/// whichever loop computes it, so x′ and f do not depend on the block split
/// (a per-frame dot product for short tails would, and test_soa catches it).
template <class T>
inline void block_fir(T* out, const T* in, const T* taps, std::size_t len, std::size_t j0, std::size_t j1) noexcept {
  constexpr std::size_t W = kW<T>;
  std::size_t j = j0;
  for (; j + 4 * W <= j1; j += 4 * W) {
    const T* p = in + j + 1 - len;
    V<T> a0{}, a1{}, a2{}, a3{}, b0{}, b1{}, b2{}, b3{};
    if constexpr (WinReader<T>::kPermute) {
      // The same vectors from aligned loads: five aligned vectors x0..x4 in
      // registers, and per tap a two-source permute at the tap's shift
      // (WinReader); the loads move on by one vector every W taps.
      using E = typename WinReader<T>::E;
      E sh = 0;
      const T* a = WinReader<T>::align_down(p, sh);
      const IV<T> iota = WinReader<T>::iota();
      V<T> x0 = vload(a), x1 = vload(a + W), x2 = vload(a + 2 * W), x3 = vload(a + 3 * W), x4 = vload(a + 4 * W);
      for (std::size_t i = 0; i < len; i += 2) {
        const IV<T> i0 = iota + sh, i1 = iota + (sh + 1);  // sh + 1 <= W: the second source
        const V<T> t0 = splat(taps[i]), t1 = splat(taps[i + 1]);
        a0 += t0 * __builtin_shuffle(x0, x1, i0);
        a1 += t0 * __builtin_shuffle(x1, x2, i0);
        a2 += t0 * __builtin_shuffle(x2, x3, i0);
        a3 += t0 * __builtin_shuffle(x3, x4, i0);
        b0 += t1 * __builtin_shuffle(x0, x1, i1);
        b1 += t1 * __builtin_shuffle(x1, x2, i1);
        b2 += t1 * __builtin_shuffle(x2, x3, i1);
        b3 += t1 * __builtin_shuffle(x3, x4, i1);
        sh += 2;
        if (sh >= static_cast<E>(W)) {
          sh -= static_cast<E>(W);
          a += W;
          x0 = x1, x1 = x2, x2 = x3, x3 = x4, x4 = vload(a + 4 * W);
        }
      }
      vstore(out + j, a0 + b0);
      vstore(out + j + W, a1 + b1);
      vstore(out + j + 2 * W, a2 + b2);
      vstore(out + j + 3 * W, a3 + b3);
      continue;
    }
    for (std::size_t i = 0; i < len; i += 2, p += 2) {
      const V<T> t0 = splat(taps[i]), t1 = splat(taps[i + 1]);
      a0 += t0 * vload(p);
      a1 += t0 * vload(p + W);
      a2 += t0 * vload(p + 2 * W);
      a3 += t0 * vload(p + 3 * W);
      b0 += t1 * vload(p + 1);
      b1 += t1 * vload(p + 1 + W);
      b2 += t1 * vload(p + 1 + 2 * W);
      b3 += t1 * vload(p + 1 + 3 * W);
    }
    vstore(out + j, a0 + b0);
    vstore(out + j + W, a1 + b1);
    vstore(out + j + 2 * W, a2 + b2);
    vstore(out + j + 3 * W, a3 + b3);
  }
  for (; j < j1; j += W) {
    const T* p = in + j + 1 - len;
    V<T> a0{}, b0{};
    for (std::size_t i = 0; i < len; i += 2, p += 2) {
      a0 += splat(taps[i]) * vload(p);
      b0 += splat(taps[i + 1]) * vload(p + 1);
    }
    vstore(out + j, a0 + b0);
  }
}

template <class T>
struct TapsKernel {
  TapsCore<T>& c;
  BlockSched<T>& sc;
  std::size_t nf = 0;      // frames of the current sub-block
  std::size_t tfirst = 0;  // its first slow instant (frame index; >= nf: none)
  std::size_t fphase0 = 0; // c.fphase at its start
  bool ynext_ok = false;   // c.ynext holds this frame's y (summed by the last combine)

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
    V<T> probe{};
    const V<T> zero{};
    auto copy = [&](TapsLine<T>& L, const PlanarView<const T>& in) {
      for (std::size_t k = 0; k < c.n; ++k) {
        const T* src = in.data + k * in.stride + t0;
        T* dst = at0(L, k);
        std::size_t i = 0;
        for (; i + kW<T> <= nf; i += kW<T>) {
          const V<T> v = vload(src + i);
          probe += v * zero;
          vstore(dst + i, v);
        }
        for (; i < nf; ++i) {
          dst[i] = src[i];
          probe[0] += src[i] * T{};
        }
      }
    };
    copy(c.x, io.x);
    if (c.s.buf) copy(c.s, io.slow.data ? io.slow : io.x);  // as the reference: no slow input = x
    if (io.d.data) {
      for (std::size_t k = 0; k < c.n; ++k) {
        const T* src = io.d.data + k * io.d.stride + t0;
        std::size_t i = 0;
        for (; i + kW<T> <= nf; i += kW<T>) probe += vload(src + i) * zero;
        for (; i < nf; ++i) probe[0] += src[i] * T{};
      }
    }
    bool bad = false;
    for (std::size_t i = 0; i < kW<T>; ++i) bad |= (probe[i] != T{});
    return bad;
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
    V<T> total{};
    for (int seg = 0; seg < (c.m2 > 0 ? 2 : 1); ++seg) {
      const std::size_t base = seg ? c.m1p : 0, seglen = seg ? c.m2p : c.m1p;
      const T* const xw = seg ? win(c.u, k, c.m2p) : win(c.x, k, c.m1p);
      for (std::size_t i0 = 0; i0 < seglen; i0 += CW) {
        const std::size_t nv = (seglen - i0 < CW ? seglen - i0 : CW);
        V<T> a0{}, a1{}, a2{}, a3{};
        dot_acc_win(a0, a1, a2, a3, wk + base + i0, xw + i0, nv);
        const V<T> part = (a0 + a1) + (a2 + a3);
        total = (seg == 0 && i0 == 0) ? part : total + part;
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
  /// Careful = true (a sub-block with a non-finite input): node after node,
  /// each checked first, in the reference's order of events. Otherwise phase
  /// after phase over all nodes (every y, then the watchdog and e in node
  /// order, then every adapt), so the independent per-node chains
  /// (dot → sum → e → step) overlap in the out-of-order window instead of
  /// running one after the other; the events are the same.
  template <bool Careful>
  void sample(const BlockIo<T>& io, std::size_t t0, std::size_t f) noexcept {
    std::size_t& until_slow = *sc.until_slow;
    const bool tick = (until_slow == 0);
    until_slow = tick ? c.factor - 1 : until_slow - 1;
    const bool adapt = !sc.frozen && !sc.bypass && (c.every_sample || tick);
    const bool slow = c.m2 > 0;
    const bool offline = c.mode == static_cast<int>(Mode::anc_offline);
    const std::size_t t = t0 + f;

    // This frame's entries (written by load_inputs and derive) become history.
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
    if (offline) ++c.pl.cur;

    const T* dk = io.d.data ? io.d.data + t : nullptr;
    if constexpr (Careful) {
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
    } else {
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
  ///
  /// Everything is hoisted into locals: the vector stores are memcpys, which
  /// the compiler must assume may alias the core.
  void adapt_combine(bool combine, bool next_y) noexcept {
    constexpr std::size_t W = kW<T>, CW = kTapsChunk * kUnit<T>;
    const std::size_t n = c.n, len = c.wstride;
    const bool slow = c.m2 > 0;
    const bool estimation = c.mode == static_cast<int>(Mode::estimation);
    T* const w = c.w;
    T* const tmp = c.phi;  // n × CW
    const T** const r1 = c.rows;
    const T** const r2 = c.rows + n;
    T* const s1 = c.steps;
    T* const s2 = c.steps + n;
    for (std::size_t k = 0; k < n; ++k) {
      r1[k] = estimation ? win(c.x, k, c.m1p) : win(c.xf, k, c.m1p);
      r2[k] = slow ? (estimation ? win(c.u, k, c.m2p) : win(c.f[c.fphase], k, c.m2p)) : nullptr;
      T scale = c.err[k];
      if (c.normalized) {
        T p = masked_power(r1[k], c.mask, c.m1p);
        if (slow) p += masked_power(r2[k], c.mask + kUnit<T>, c.m2p);
        scale = (T(1) / (c.eps + p)) * scale;
      }
      s1[k] = sc.mu1 * scale;
      s2[k] = sc.mu2 * scale;
    }
    const bool tick_next = *sc.until_slow == 0;  // the next frame is a slow instant
    const std::uint32_t* const row = c.nb_row;
    const std::size_t* const off = c.nb_off;  // l·CW
    const T* const cw = c.nb_c;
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
      const bool leak = keep != T(1);
      const T* const mask = c.mask + (seg ? kUnit<T> : 0);
      const T* const* const rr = seg ? r2 : r1;
      const T* const st = seg ? s2 : s1;
      const std::size_t i0 = (seg ? q - q1 : q) * CW;
      const std::size_t nv = (seglen - i0 < CW ? seglen - i0 : CW);
      for (std::size_t k = 0; k < n; ++k) {
        T* const out = combine ? tmp + k * CW : w + k * len + base + i0;
        const T* const wk = w + k * len + base + i0;
        WinReader<T> rk(rr[k] + i0);
        const V<T> kv = splat(keep), sv = splat(st[k]);
        // φ = keep·w + step·r; without leakage w + step·r, one rounding
        // (FMA), whatever the compiler would pair up in the general form.
        auto phi = [&](const T* wp) {
          const V<T> r = rk.next();
          return leak ? kv * vload(wp) + sv * r : vload(wp) + sv * r;
        };
        std::size_t i = 0;
        if (i0 == 0) {  // the first pad unit: padding lanes stay zero
          for (; i < kUnit<T>; i += W) {
            const V<T> v = phi(wk + i);
            vstore(out + i, vload(mask + i) != V<T>{} ? v : V<T>{});
          }
        }
        for (; i < nv; i += W) vstore(out + i, phi(wk + i));
      }
      if (!combine) continue;
      for (std::size_t k = 0; k < n; ++k) {
        const std::uint32_t b = row[k], e = row[k + 1];
        T* const out = w + k * len + base + i0;
        // The next frame's regressor window (u advances at its slow instants).
        WinReader<T> rd;
        if (next_y) {
          const TapsLine<T>& L = seg ? c.u : c.x;
          rd = WinReader<T>(L.buf + k * L.stride + L.cur + (seg && !tick_next ? 0 : 1) + 1 - seglen + i0);
        }
        V<T> y0{}, y1{}, y2{}, y3{};
        std::size_t i = 0;
        for (; i + 8 * W <= nv; i += 8 * W) {
          V<T> a0{}, a1{}, a2{}, a3{}, a4{}, a5{}, a6{}, a7{};
          for (std::uint32_t j = b; j < e; ++j) {
            const V<T> cv = splat(cw[j]);
            const T* p = tmp + off[j] + i;
            a0 += cv * vload(p);
            a1 += cv * vload(p + W);
            a2 += cv * vload(p + 2 * W);
            a3 += cv * vload(p + 3 * W);
            a4 += cv * vload(p + 4 * W);
            a5 += cv * vload(p + 5 * W);
            a6 += cv * vload(p + 6 * W);
            a7 += cv * vload(p + 7 * W);
          }
          vstore(out + i, a0);
          vstore(out + i + W, a1);
          vstore(out + i + 2 * W, a2);
          vstore(out + i + 3 * W, a3);
          vstore(out + i + 4 * W, a4);
          vstore(out + i + 5 * W, a5);
          vstore(out + i + 6 * W, a6);
          vstore(out + i + 7 * W, a7);
          if (next_y) {
            y0 += a0 * rd.next();
            y1 += a1 * rd.next();
            y2 += a2 * rd.next();
            y3 += a3 * rd.next();
            y0 += a4 * rd.next();
            y1 += a5 * rd.next();
            y2 += a6 * rd.next();
            y3 += a7 * rd.next();
          }
        }
        for (; i + 4 * W <= nv; i += 4 * W) {
          V<T> a0{}, a1{}, a2{}, a3{};
          for (std::uint32_t j = b; j < e; ++j) {
            const V<T> cv = splat(cw[j]);
            const T* p = tmp + off[j] + i;
            a0 += cv * vload(p);
            a1 += cv * vload(p + W);
            a2 += cv * vload(p + 2 * W);
            a3 += cv * vload(p + 3 * W);
          }
          vstore(out + i, a0);
          vstore(out + i + W, a1);
          vstore(out + i + 2 * W, a2);
          vstore(out + i + 3 * W, a3);
          if (next_y) {
            y0 += a0 * rd.next();
            y1 += a1 * rd.next();
            y2 += a2 * rd.next();
            y3 += a3 * rd.next();
          }
        }
        for (; i < nv; i += W) {
          V<T> a{};
          for (std::uint32_t j = b; j < e; ++j) a += splat(cw[j]) * vload(tmp + off[j] + i);
          vstore(out + i, a);
          if (next_y) y0 += a * rd.next();
        }
        if (next_y) {
          vstore(c.ypart + (k * qn + q) * W, (y0 + y1) + (y2 + y3));
        }
      }
    }
    if (plant_next && rev)
      for (std::size_t k = 0; k < n; ++k) c.hnext[k] = node_plant_history(k, 1);
    if (next_y)
      for (std::size_t k = 0; k < n; ++k) {  // the chunks' sums in order, as node_y
        const T* pk = c.ypart + k * qn * W;
        V<T> total = vload(pk);
        for (std::size_t q = 1; q < qn; ++q) total = total + vload(pk + q * W);
        c.ynext[k] = hsum<T>(total);
      }
  }
};

}  // namespace

template <class T>
void ANC_TAPS_KERNEL_NAME(TapsCore<T>& core, const BlockIo<T>& io, BlockSched<T>& sched) noexcept {
  TapsKernel<T>{core, sched}.block(io);
}

template void ANC_TAPS_KERNEL_NAME<float>(TapsCore<float>&, const BlockIo<float>&, BlockSched<float>&) noexcept;
template void ANC_TAPS_KERNEL_NAME<double>(TapsCore<double>&, const BlockIo<double>&, BlockSched<double>&) noexcept;

}  // namespace anc::detail
