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

#if defined(__SSE2__)
#  include <immintrin.h>
#endif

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

/// Sum of the lanes, halving (512 → 256 → 128 → 1; the wide adds first).
/// Not _mm512_reduce_add_*: GCC 12 warns (-Wmaybe-uninitialized) inside it.
#if defined(__AVX__)
inline float hsum256(__m256 z) noexcept {
  __m128 a = _mm_add_ps(_mm256_castps256_ps128(z), _mm256_extractf128_ps(z, 1));
  a = _mm_add_ps(a, _mm_movehl_ps(a, a));
  a = _mm_add_ss(a, _mm_movehdup_ps(a));
  return _mm_cvtss_f32(a);
}
inline double hsum256(__m256d z) noexcept {
  __m128d a = _mm_add_pd(_mm256_castpd256_pd128(z), _mm256_extractf128_pd(z, 1));
  a = _mm_add_sd(a, _mm_unpackhi_pd(a, a));
  return _mm_cvtsd_f64(a);
}
#endif
inline float hsum(V<float> v) noexcept {
#if ANC_TAPS_VECTOR_BYTES == 64 && defined(__AVX512F__)
  __m256 lo, hi;  // the halves by memcpy: the extract intrinsics warn
  __builtin_memcpy(&lo, &v, sizeof lo);
  __builtin_memcpy(&hi, reinterpret_cast<const char*>(&v) + sizeof lo, sizeof hi);
  return hsum256(_mm256_add_ps(lo, hi));
#elif ANC_TAPS_VECTOR_BYTES == 32 && defined(__AVX__)
  __m256 z;
  __builtin_memcpy(&z, &v, sizeof z);
  return hsum256(z);
#else
  float s = 0.f;
  for (std::size_t i = 0; i < kW<float>; ++i) s += v[i];
  return s;
#endif
}
inline double hsum(V<double> v) noexcept {
#if ANC_TAPS_VECTOR_BYTES == 64 && defined(__AVX512F__)
  __m256d lo, hi;
  __builtin_memcpy(&lo, &v, sizeof lo);
  __builtin_memcpy(&hi, reinterpret_cast<const char*>(&v) + sizeof lo, sizeof hi);
  return hsum256(_mm256_add_pd(lo, hi));
#elif ANC_TAPS_VECTOR_BYTES == 32 && defined(__AVX__)
  __m256d z;
  __builtin_memcpy(&z, &v, sizeof z);
  return hsum256(z);
#else
  double s = 0.0;
  for (std::size_t i = 0; i < kW<double>; ++i) s += v[i];
  return s;
#endif
}

template <class T>
inline bool finite(T v) noexcept {
  return (v - v) == T{};  // false for ±Inf and NaN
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
  return hsum((a0 + a1) + (a2 + a3));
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
  return hsum(a0 + a1);
}
/// out = keep·w + step·r over len, the first pad unit's padding lanes zero.
template <class T>
inline void adapt_row(T* out, const T* w, const T* r, const T* mask, T keep, T step, std::size_t len) noexcept {
  constexpr std::size_t W = kW<T>;
  const V<T> kv = splat(keep), sv = splat(step);
  std::size_t i = 0;
  for (; i < kUnit<T> && i < len; i += W) {
    const V<T> v = kv * vload(w + i) + sv * vload(r + i);
    vstore(out + i, vload(mask + i) != V<T>{} ? v : V<T>{});
  }
  for (; i < len; i += W) vstore(out + i, kv * vload(w + i) + sv * vload(r + i));
}

template <class T>
struct TapsKernel {
  TapsCore<T>& c;
  SoaSched<T>& sc;

  T* node(TapsLine<T>& L, std::size_t k) const noexcept { return L.buf + k * L.stride; }
  /// The window of length len of node k ending at the newest entry.
  const T* win(const TapsLine<T>& L, std::size_t k, std::size_t len) const noexcept {
    return L.buf + k * L.stride + L.cur + 1 - len;
  }

  /// Moves the newest `hist` entries of every node to the front.
  void rebase(TapsLine<T>& L) const noexcept {
    if (!L.buf || L.cur + 1 == L.hist) return;
    const std::size_t from = L.cur + 1 - L.hist;
    for (std::size_t k = 0; k < c.n; ++k) {
      T* p = L.buf + k * L.stride;
      for (std::size_t i = 0; i < L.hist; ++i) p[i] = p[from + i];
    }
    L.cur = L.hist - 1;
  }

  void block(const BlockIo<T>& io) noexcept {
    for (std::size_t t0 = 0; t0 < io.frames; t0 += kSoaSubBlock) {
      const std::size_t nf = (io.frames - t0 < kSoaSubBlock) ? io.frames - t0 : kSoaSubBlock;
      for (TapsLine<T>* L : {&c.x, &c.s, &c.u, &c.xf, &c.ub, &c.pl}) rebase(*L);
      for (std::size_t p = 0; p < c.factor && c.f; ++p) rebase(c.f[p]);
      const bool careful = load_inputs(io, t0, nf);
      if (careful) {
        for (std::size_t f = 0; f < nf; ++f) sample<true>(io, t0 + f);
      } else {
        for (std::size_t f = 0; f < nf; ++f) sample<false>(io, t0 + f);
      }
    }
    for (std::size_t k = 0; k < c.n; ++k) {
      const T* r = c.w + k * c.wstride;
      c.wenergy[k] = dot(r, r, c.m1p) + dot(r + c.m1p, r + c.m1p, c.m2p);
    }
  }

  /// Copies the raw inputs of the sub-block behind the newest history entry;
  /// true if any input sample is non-finite (then every sample is checked).
  bool load_inputs(const BlockIo<T>& io, std::size_t t0, std::size_t nf) noexcept {
    V<T> probe{};
    const V<T> zero{};
    auto copy = [&](TapsLine<T>& L, const PlanarView<const T>& in) {
      for (std::size_t k = 0; k < c.n; ++k) {
        const T* src = in.data + k * in.stride + t0;
        T* dst = L.buf + k * L.stride + L.cur + 1;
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

  template <bool Careful>
  void sample(const BlockIo<T>& io, std::size_t t) noexcept {
    std::size_t& until_slow = *sc.until_slow;
    const bool tick = (until_slow == 0);
    until_slow = tick ? c.factor - 1 : until_slow - 1;
    const bool adapt = !sc.frozen && !sc.bypass && (c.every_sample || tick);
    const bool slow = c.m2 > 0;
    const bool offline = c.mode == static_cast<int>(Mode::anc_offline);
    const bool estimation = c.mode == static_cast<int>(Mode::estimation);

    // This frame's entries (x and s were copied in by load_inputs).
    ++c.x.cur;
    if (c.s.buf) ++c.s.cur;
    if (slow && tick) ++c.u.cur;
    TapsLine<T>* fl = nullptr;
    if (c.filtered) {
      ++c.xf.cur;
      if (slow) {
        ++c.ub.cur;
        c.fphase = (c.fphase + 1 == c.factor) ? 0 : c.fphase + 1;
        fl = &c.f[c.fphase];
        ++fl->cur;
      }
    }
    if (offline) ++c.pl.cur;

    const T lim = c.out_limit;
    const T keep1 = T(1) - sc.mu1 * c.leakage;
    const T keep2 = T(1) - sc.mu2 * c.leakage;
    for (std::size_t k = 0; k < c.n; ++k) {
      T d = io.d.data ? io.d.data[k * io.d.stride + t] : T{};
      if constexpr (Careful) {
        T& x = node(c.x, k)[c.x.cur];
        T* s = c.s.buf ? &node(c.s, k)[c.s.cur] : nullptr;
        if (!finite(x) || !finite(d) || (s && !finite(*s))) {
          c.keep_current_input = true;
          sc.trip(sc.ctx, k);
          c.keep_current_input = false;
          if (!finite(x)) x = T{};
          if (!finite(d)) d = T{};
          if (s && !finite(*s)) *s = T{};
        }
      }
      if (slow && tick) {
        const T u = dot(c.dec, c.s.buf ? win(c.s, k, c.ldp) : win(c.x, k, c.ldp), c.ldp);
        node(c.u, k)[c.u.cur] = u;
        c.held[k] = u;
      }
      const T* model = c.model + k * c.lsp;
      if (c.filtered) {
        node(c.xf, k)[c.xf.cur] = dot(model, win(c.x, k, c.lsp), c.lsp);
        if (slow) {
          node(c.ub, k)[c.ub.cur] = c.held[k];
          node(*fl, k)[fl->cur] = dot(model, win(c.ub, k, c.lsp), c.lsp);
        }
      }
      T* wk = c.w + k * c.wstride;
      T y{};
      if (!sc.bypass) {
        V<T> a0{}, a1{}, a2{}, a3{};
        dot_acc(a0, a1, a2, a3, wk, win(c.x, k, c.m1p), c.m1p);
        if (slow) dot_acc(a0, a1, a2, a3, wk + c.m1p, win(c.u, k, c.m2p), c.m2p);
        y = hsum((a0 + a1) + (a2 + a3));
      }
      if (!(y <= lim && y >= -lim)) {  // also catches NaN
        sc.trip(sc.ctx, k);
        y = T{};
      }
      T e;
      if (offline) {
        node(c.pl, k)[c.pl.cur] = y;
        e = d - dot(c.plant + k * c.lpp, win(c.pl, k, c.lpp), c.lpp);
      } else if (estimation) {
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
      if (!adapt) continue;
      // Adapt (only node k's own state): φ_k = keep·w_k + μ'e·r_k.
      const T* r1 = estimation ? win(c.x, k, c.m1p) : win(c.xf, k, c.m1p);
      const T* r2 = slow ? (estimation ? win(c.u, k, c.m2p) : win(*fl, k, c.m2p)) : nullptr;
      T scale = e;
      if (c.normalized) {
        T p = masked_power(r1, c.mask, c.m1p);
        if (slow) p += masked_power(r2, c.mask + kUnit<T>, c.m2p);
        scale = (T(1) / (c.eps + p)) * e;
      }
      T* pk = c.phi + k * c.wstride;
      adapt_row(pk, wk, r1, c.mask, keep1, sc.mu1 * scale, c.m1p);
      if (slow) adapt_row(pk + c.m1p, wk + c.m1p, r2, c.mask + kUnit<T>, keep2, sc.mu2 * scale, c.m2p);
    }
    if (!adapt) return;
    std::size_t& until_combine = *sc.until_combine;
    if (until_combine != 0) {  // w ← φ
      --until_combine;
      T* tmp = c.w;
      c.w = c.phi;
      c.phi = tmp;
      return;
    }
    until_combine = c.combine_every - 1;
    combine();
  }

  /// w_k = Σ_{l∈N_k} c_lk φ_l, four vectors of a row at a time (l ascending).
  void combine() noexcept {
    constexpr std::size_t W = kW<T>;
    const std::size_t len = c.wstride;
    for (std::size_t k = 0; k < c.n; ++k) {
      const std::uint32_t b = c.nb_row[k], e = c.nb_row[k + 1];
      T* out = c.w + k * len;
      std::size_t i = 0;
      for (; i + 4 * W <= len; i += 4 * W) {
        V<T> a0{}, a1{}, a2{}, a3{};
        for (std::uint32_t j = b; j < e; ++j) {
          const V<T> cv = splat(c.nb_c[j]);
          const T* p = c.phi + c.nb_col[j] * len + i;
          a0 += cv * vload(p);
          a1 += cv * vload(p + W);
          a2 += cv * vload(p + 2 * W);
          a3 += cv * vload(p + 3 * W);
        }
        vstore(out + i, a0);
        vstore(out + i + W, a1);
        vstore(out + i + 2 * W, a2);
        vstore(out + i + 3 * W, a3);
      }
      for (; i < len; i += W) {
        V<T> a{};
        for (std::uint32_t j = b; j < e; ++j) a += splat(c.nb_c[j]) * vload(c.phi + c.nb_col[j] * len + i);
        vstore(out + i, a);
      }
    }
  }
};

}  // namespace

template <class T>
void ANC_TAPS_KERNEL_NAME(TapsCore<T>& core, const BlockIo<T>& io, SoaSched<T>& sched) noexcept {
  TapsKernel<T>{core, sched}.block(io);
}

template void ANC_TAPS_KERNEL_NAME<float>(TapsCore<float>&, const BlockIo<float>&, SoaSched<float>&) noexcept;
template void ANC_TAPS_KERNEL_NAME<double>(TapsCore<double>&, const BlockIo<double>&, SoaSched<double>&) noexcept;

}  // namespace anc::detail
