// SPDX-License-Identifier: Apache-2.0
// The per-block kernel of the optimized engine path, included by one
// translation unit per instruction set (soa_kernel_generic/avx2/avx512.cpp),
// each compiled with its own -m flags. Everything here has internal linkage
// (anonymous namespace) and uses no standard-library templates, so code built
// for one instruction set can never be picked by the linker for another.
//
// Vectors are GCC/Clang vector extensions; lanes run nodes. Two variants per
// instruction set:
// - exact (ANC_SOA_EXACT = 1, soa_kernel_<isa>.cpp, -ffp-contract=off): every
//   per-node sum is accumulated in the same order as the scalar reference path
//   (reference_backend.cpp), so on the same compiler flags the results
//   are the reference's bit for bit;
// - fast (ANC_SOA_EXACT = 0, soa_kernel_fast_<isa>.cpp, -ffp-contract=fast):
//   the dot products on the per-sample chain (y, plant, NLMS powers) use 8
//   independent partial sums (a tree at the end) and FMAs, which cuts the
//   dependency chain (y → e → update → combine → next y) several-fold; the
//   filters computed ahead of the frames (prepare) keep the reference's
//   order, with FMAs; results equal the reference within
//   rounding (test_soa states the tolerance). The fast variant is still
//   deterministic and independent of how a stream is split into blocks: the
//   choice of the scalar reference-order sample (non-finite input) is made
//   per sample, not per sub-block.
//
// Real-time: no allocation, no locks, no exceptions, no system calls.
#include "soa_core.hpp"

#if defined(__SSE2__)
#  include <immintrin.h>  // mask extraction for the per-sample output watchdog
#endif

#ifndef ANC_SOA_KERNEL_NAME
#  error "define ANC_SOA_KERNEL_NAME before including soa_kernel.inc"
#endif
#ifndef ANC_SOA_EXACT
#  error "define ANC_SOA_EXACT (1: reference summation order, 0: partial sums and FMA)"
#endif

namespace anc::detail {
namespace {

// The native vector width of the TU (64 bytes AVX-512, 32 AVX2, 16 SSE2); the
// layout's lane padding (64 bytes) is a multiple of every one of them.
#ifndef ANC_SOA_VECTOR_BYTES
#  define ANC_SOA_VECTOR_BYTES 64
#endif
template <class T>
struct VecOf;
template <>
struct VecOf<float> {
  typedef float type __attribute__((vector_size(ANC_SOA_VECTOR_BYTES)));
};
template <>
struct VecOf<double> {
  typedef double type __attribute__((vector_size(ANC_SOA_VECTOR_BYTES)));
};
template <class T>
using V = typename VecOf<T>::type;
/// Integer vectors of the same shape (lane indices for __builtin_shuffle).
template <class T>
struct IVecOf;
template <>
struct IVecOf<float> {
  typedef std::int32_t elem;
  typedef std::int32_t type __attribute__((vector_size(ANC_SOA_VECTOR_BYTES)));
};
template <>
struct IVecOf<double> {
  typedef std::int64_t elem;
  typedef std::int64_t type __attribute__((vector_size(ANC_SOA_VECTOR_BYTES)));
};
template <class T>
using IV = typename IVecOf<T>::type;
/// Combine by broadcasting lane l of φ in a register (one permute) instead of
/// a store and 4-byte reloads: a wide store does not forward to a narrow
/// load, so the reloads wait until the store retires, which serializes the
/// row groups of the combine. Needs a one-instruction variable permute (AVX2
/// vpermps/vpermpd over a whole vector, AVX-512); GCC's __builtin_shuffle.
#if ANC_SOA_VECTOR_BYTES >= 32 && defined(__GNUC__) && !defined(__clang__)
constexpr bool kPermuteCombine = true;
#else
constexpr bool kPermuteCombine = false;
#endif
/// Otherwise the fused adapt-combine runs in two phases: all φ rows to
/// scratch, then the combine broadcasts φ lanes from scratch, whose stores
/// have retired by then. (The permute paths are used at every filter length:
/// with the helper-lane slot combine they are the faster ones at N = 1..16,
/// M1 + M2 = 96..320; docs/performance.md.)
/// With permutes, the φ rows still go to scratch first, and of each group of 8
/// rows kPermuteRows broadcast lane l by a permute, the rest by a broadcast
/// load (combine_rows_mixed): that splits the work between the shuffle and the
/// load ports (4 of 8 is the best split on Zen 5; docs/performance.md).
/// The broadcast loads of a row just stored wait for the store to commit (a
/// wide store does not forward to a narrow load): a fixed latency on the
/// sample-to-sample chain, which only pays off for longer neighbour lists;
/// below this many, all-permute.
constexpr bool kMixedCombine = true;
#ifndef ANC_SOA_MIXED_MIN
#  define ANC_SOA_MIXED_MIN 6
#endif
constexpr std::uint32_t kMixedMinNeighbours = ANC_SOA_MIXED_MIN;
#ifndef ANC_SOA_PERMUTE_ROWS
#  define ANC_SOA_PERMUTE_ROWS 4
#endif
constexpr std::size_t kPermuteRows = ANC_SOA_PERMUTE_ROWS;
template <class T>
constexpr std::size_t kLanes = ANC_SOA_VECTOR_BYTES / sizeof(T);
template <class T>
constexpr std::size_t kLayoutLanes = 64 / sizeof(T);  // lanes per combine-list chunk
constexpr bool kExact = ANC_SOA_EXACT != 0;
/// Rows of the fused adapt-combine per pass (the combination column is loaded
/// once per group; the per-element summation order does not depend on it).
constexpr std::size_t kGroup = 8;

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
/// Broadcast. Not V{} + s: that is an FP add the compiler must keep (it
/// turns −0 into +0); s·1 is exact and folds to a plain broadcast.
template <class T>
inline V<T> splat(T s) noexcept {
  return (V<T>{} + T(1)) * s;
}
/// Every lane of a comparison result (-1 / 0 per lane) set: one mask
/// extraction (vptestmd / movmskps) instead of a lane-by-lane extract-and-test
/// chain, which sat on the per-sample path of the output watchdog. A 64-bit
/// true lane has both 32-bit halves set, so the 32-bit forms serve both types.
template <class T>
inline bool all_set(IV<T> m) noexcept {
#if ANC_SOA_VECTOR_BYTES == 64 && defined(__AVX512F__)
  __m512i v;
  __builtin_memcpy(&v, &m, sizeof v);
  return _mm512_test_epi32_mask(v, v) == 0xFFFF;
#elif ANC_SOA_VECTOR_BYTES == 32 && defined(__AVX__)
  __m256 v;
  __builtin_memcpy(&v, &m, sizeof v);
  return _mm256_movemask_ps(v) == 0xFF;
#elif ANC_SOA_VECTOR_BYTES == 16 && defined(__SSE2__)
  __m128 v;
  __builtin_memcpy(&v, &m, sizeof v);
  return _mm_movemask_ps(v) == 0xF;
#else
  bool all = true;
  for (std::size_t i = 0; i < sizeof(IV<T>) / sizeof(typename IVecOf<T>::elem); ++i) all &= (m[i] != 0);
  return all;
#endif
}
template <class T>
inline bool finite(T v) noexcept {
  return (v - v) == T{};  // NOLINT(misc-redundant-expression): false for ±Inf and NaN
}

/// Compile-time index packs (no standard-library templates in the kernels).
template <std::size_t... J>
struct Seq {};
template <std::size_t N, std::size_t... J>
struct MakeSeq : MakeSeq<N - 1, N - 1, J...> {};
template <std::size_t... J>
struct MakeSeq<0, J...> {
  using type = Seq<J...>;
};

/// CH > 0: the lanes are exactly CH vectors (a compile-time row stride, no
/// chunk loops: the common small networks); CH = 0: any lane count.
template <class T, std::size_t CH>
struct Kernel {
  SoaCore<T>& c;
  BlockSched<T>& sc;
  const std::size_t lanes_;  // lanes

  Kernel(SoaCore<T>& core, BlockSched<T>& sched) noexcept : c(core), sc(sched), lanes_(core.lanes) {}

  static constexpr std::size_t W = kLanes<T>;
  /// Lanes (the row stride) and vectors per row.
  std::size_t P() const noexcept {
    if constexpr (CH != 0) {
      return CH * W;
    } else {
      return lanes_;
    }
  }
  std::size_t NC() const noexcept {
    if constexpr (CH != 0) {
      return CH;
    } else {
      return lanes_ / W;
    }
  }

  // --- delay lines (all lanes share the write position) ---------------------
  T* slot(const SoaLine<T>& L, std::size_t j) const noexcept { return L.buf + (L.pos + j) * P(); }
  static void advance(SoaLine<T>& L) noexcept { L.pos = (L.pos == 0 ? L.cap : L.pos) - 1; }
  void put(SoaLine<T>& L, std::size_t q, V<T> v) const noexcept {
    T* p = L.buf + L.pos * P() + q * W;
    vstore(p, v);
    vstore(p + L.cap * P(), v);
  }
  void put_lane(SoaLine<T>& L, std::size_t k, T v) const noexcept {
    T* p = L.buf + L.pos * P() + k;
    p[0] = v;
    p[L.cap * P()] = v;
  }
  /// Σ_j a[j·P()]·b[j·P()] over vectors (a, b already offset to a chunk). Exact:
  /// one accumulator, j ascending (the reference order). Fast: 8 partial sums.
  V<T> dotv(const T* a, const T* b, std::size_t len) const noexcept {
    if constexpr (kExact) {
      V<T> acc{};
      for (std::size_t j = 0; j < len; ++j) acc += vload(a + j * P()) * vload(b + j * P());
      return acc;
    } else {
      V<T> a0{}, a1{}, a2{}, a3{}, a4{}, a5{}, a6{}, a7{};
      std::size_t j = 0;
      for (; j + 8 <= len; j += 8, a += 8 * P(), b += 8 * P()) {
        a0 += vload(a) * vload(b);
        a1 += vload(a + P()) * vload(b + P());
        a2 += vload(a + 2 * P()) * vload(b + 2 * P());
        a3 += vload(a + 3 * P()) * vload(b + 3 * P());
        a4 += vload(a + 4 * P()) * vload(b + 4 * P());
        a5 += vload(a + 5 * P()) * vload(b + 5 * P());
        a6 += vload(a + 6 * P()) * vload(b + 6 * P());
        a7 += vload(a + 7 * P()) * vload(b + 7 * P());
      }
      for (; j + 2 <= len; j += 2, a += 2 * P(), b += 2 * P()) {
        a0 += vload(a) * vload(b);
        a1 += vload(a + P()) * vload(b + P());
      }
      if (j < len) a2 += vload(a) * vload(b);
      return ((a0 + a1) + (a2 + a3)) + ((a4 + a5) + (a6 + a7));
    }
  }
  /// Σ_j taps[j]·line(j) for chunk q; per-node taps (rows) or shared scalars.
  V<T> dot_rows(const T* taps, const SoaLine<T>& L, std::size_t len, std::size_t q) const noexcept {
    return dotv(taps + q * W, slot(L, 0) + q * W, len);
  }
  T lane_dot_rows(const T* taps, const SoaLine<T>& L, std::size_t len, std::size_t k) const noexcept {
    T acc{};
    const T* r = slot(L, 0) + k;
    for (std::size_t j = 0; j < len; ++j) acc += taps[j * P() + k] * r[j * P()];
    return acc;
  }

  /// In-register transpose of W rows of W lanes (r[i][j] ↔ r[j][i]): log2 W
  /// stages, each swapping the off-diagonal S×S blocks of every 2S×2S block
  /// with two-source shuffles (vpermt2ps/pd, constant masks); everything
  /// unrolled at compile time, so r stays in registers. Used for the planar
  /// ↔ SoA copies when the lanes are one vector (CH = 1), in place of W·n
  /// scalar loads and stores per group of W frames.
  /// The masks are constant index packs, so __builtin_shufflevector serves
  /// GCC and Clang alike (Clang has no __builtin_shuffle).
  template <std::size_t S, bool Hi, std::size_t... J>
  static V<T> stage_shuffle(V<T> a, V<T> b, Seq<J...>) noexcept {
    return __builtin_shufflevector(a, b, (Hi ? ((J & S) ? W + J : J + S) : ((J & S) ? W + J - S : J))...);
  }
  template <std::size_t S>
  static void transpose_stage(V<T>* r) noexcept {
#pragma GCC unroll 16
    for (std::size_t i = 0; i < W; ++i) {
      if ((i & S) != 0) continue;
      const V<T> a = r[i], b = r[i + S];
      r[i] = stage_shuffle<S, false>(a, b, typename MakeSeq<W>::type{});
      r[i + S] = stage_shuffle<S, true>(a, b, typename MakeSeq<W>::type{});
    }
    if constexpr (S > 1) transpose_stage<S / 2>(r);
  }
  static void transpose(V<T>* r) noexcept { transpose_stage<W / 2>(r); }
  /// A vector stored as 16-byte pieces: planar rows are only 16-byte aligned
  /// (malloc), and a whole-vector store across two cache lines costs more
  /// than the pieces.
  typedef T Quad __attribute__((vector_size(16)));
  static void store16(T* p, V<T> v) noexcept {
    if constexpr (sizeof(T) == 4 && W == 16) {
      store_q(p, __builtin_shufflevector(v, v, 0, 1, 2, 3));
      store_q(p + 4, __builtin_shufflevector(v, v, 4, 5, 6, 7));
      store_q(p + 8, __builtin_shufflevector(v, v, 8, 9, 10, 11));
      store_q(p + 12, __builtin_shufflevector(v, v, 12, 13, 14, 15));
    } else if constexpr (sizeof(T) == 4 && W == 8) {
      store_q(p, __builtin_shufflevector(v, v, 0, 1, 2, 3));
      store_q(p + 4, __builtin_shufflevector(v, v, 4, 5, 6, 7));
    } else if constexpr (sizeof(T) == 8 && W == 8) {
      store_q(p, __builtin_shufflevector(v, v, 0, 1));
      store_q(p + 2, __builtin_shufflevector(v, v, 2, 3));
      store_q(p + 4, __builtin_shufflevector(v, v, 4, 5));
      store_q(p + 6, __builtin_shufflevector(v, v, 6, 7));
    } else {
      vstore(p, v);
    }
  }
  static void store_q(T* p, Quad q) noexcept { __builtin_memcpy(p, &q, sizeof q); }
  static constexpr bool kVectorTranspose = CH == 1 && (W == 8 || W == 16);

  // --- one block ------------------------------------------------------------
  void block(const BlockIo<T>& io) noexcept {
    for (std::size_t t0 = 0; t0 < io.frames; t0 += kSoaSubBlock) {
      const std::size_t nf = (io.frames - t0 < kSoaSubBlock) ? io.frames - t0 : kSoaSubBlock;
      const std::uint64_t careful = load_inputs(io, t0, nf);
      prepare(0, nf);
      for (std::size_t f = 0; f < nf; ++f) {
        sample(f, ((careful >> f) & 1u) != 0);
        if (redo_) {  // a lane was reset, or its input sanitized: the filters ahead
          redo_ = false;
          prepare(f + 1, nf);
        }
      }
      store_outputs(io, t0, nf);
    }
    // Weight energies for the block-rate watchdog and telemetry, vectorized
    // here rather than in portable code (exact variant: reference order).
    for (std::size_t q = 0; q < NC(); ++q) {
      const V<T> a = dotv(c.w + q * W, c.w + q * W, c.m1);
      const V<T> b = dotv(c.h + q * W, c.h + q * W, c.m2);
      vstore(c.wenergy + q * W, a + b);
    }
  }

  // --- the weight-independent filters, ahead of the frames ---------------------
  // The decimator u, x′ = ŝ∗x and f = ŝ∗ū do not depend on the weights, so
  // they are computed for the whole sub-block before its frames run, in blocks
  // of kFir outputs: each source row is loaded once per chunk of up to 8 taps
  // and feeds every output of the block it belongs to, and the taps of a chunk
  // stay in registers (the decimator's 33 taps: ~13 loads per output, where
  // computing each output on its own would take 66).
  // Every output sums its taps in ascending order with one accumulator: the
  // reference order, in both variants.
  static constexpr std::size_t kFir = 8;
  bool redo_ = false;  // set when a frame reset a lane or sanitized an input

  /// Chunk of TC taps tv[0..TC) for the kFir outputs whose windows start at
  /// rows low + (kFir − 1 − r)·S (output r), S > 0 compile-time: the rows
  /// shared by the outputs are loaded once.
  template <std::size_t S, std::size_t TC, std::size_t I = 0>
  __attribute__((always_inline)) void fir_rows(V<T> (&acc)[kFir], const V<T> (&tv)[8], const T* low) const noexcept {
    if constexpr (I < (kFir - 1) * S + TC) {
      const V<T> row = vload(low + I * P());
      fir_row<S, TC, I>(acc, tv, row);
      fir_rows<S, TC, I + 1>(acc, tv, low);
    }
  }
  template <std::size_t S, std::size_t TC, std::size_t I, std::size_t R = 0>
  __attribute__((always_inline)) static void fir_row(V<T> (&acc)[kFir], const V<T> (&tv)[8], V<T> row) noexcept {
    if constexpr (R < kFir) {
      constexpr long j = static_cast<long>(I) - static_cast<long>((kFir - 1 - R) * S);
      if constexpr (j >= 0 && j < static_cast<long>(TC)) acc[R] += tv[j] * row;
      fir_row<S, TC, I, R + 1>(acc, tv, row);
    }
  }
  /// The same for a run-time stride s (no row sharing).
  template <std::size_t TC>
  __attribute__((always_inline)) void fir_strided(V<T> (&acc)[kFir], const V<T> (&tv)[8], const T* low,
                                                  std::size_t s) const noexcept {
#pragma GCC unroll 8
    for (std::size_t r = 0; r < kFir; ++r)
#pragma GCC unroll 8
      for (std::size_t j = 0; j < TC; ++j) acc[r] += tv[j] * vload(low + ((kFir - 1 - r) * s + j) * P());
  }
  template <std::size_t TC>
  void fir_chunk(V<T> (&acc)[kFir], const V<T> (&tv)[8], const T* low, std::size_t s) const noexcept {
    if (s == 1) {
      fir_rows<1, TC>(acc, tv, low);
    } else if (s == 2) {
      fir_rows<2, TC>(acc, tv, low);
    } else {
      fir_strided<TC>(acc, tv, low, s);
    }
  }
  /// acc[r] = Σ_{j<len} tap_j ⊙ lin[(low_row + (kFir − 1 − r)·s + j)·P() + q·W],
  /// tap_j = rows[j·P() + q·W] (per-lane taps) or splat(scalars[j]).
  void fir_block(V<T> (&acc)[kFir], const T* lin, std::size_t low_row, std::size_t s, const T* rows,
                 const T* scalars, std::size_t len, std::size_t q) const noexcept {
#pragma GCC unroll 8
    for (std::size_t r = 0; r < kFir; ++r) acc[r] = V<T>{};
    for (std::size_t j0 = 0; j0 < len; j0 += 8) {
      const std::size_t tc = (len - j0 < 8) ? len - j0 : 8;
      V<T> tv[8];
#pragma GCC unroll 8
      for (std::size_t j = 0; j < 8; ++j)
        tv[j] = (j >= tc) ? V<T>{} : rows ? vload(rows + (j0 + j) * P() + q * W) : splat(scalars[j0 + j]);
      const T* low = lin + (low_row + j0) * P() + q * W;
      switch (tc) {
        case 1: fir_chunk<1>(acc, tv, low, s); break;
        case 2: fir_chunk<2>(acc, tv, low, s); break;
        case 3: fir_chunk<3>(acc, tv, low, s); break;
        case 4: fir_chunk<4>(acc, tv, low, s); break;
        case 5: fir_chunk<5>(acc, tv, low, s); break;
        case 6: fir_chunk<6>(acc, tv, low, s); break;
        case 7: fir_chunk<7>(acc, tv, low, s); break;
        default: fir_chunk<8>(acc, tv, low, s); break;
      }
    }
  }
  /// Per-lane-tap filter (ŝ rows) of every frame in [fa, nf) over lin, into out.
  void fir_frames(T* out, const T* lin, std::size_t top, std::size_t fa, std::size_t nf) const noexcept {
    for (std::size_t f = fa; f < nf; f += kFir)
      for (std::size_t q = 0; q < NC(); ++q) {
        V<T> acc[kFir];
        fir_block(acc, lin, top - (f + kFir - 1), 1, c.model, nullptr, c.ls, q);
        for (std::size_t r = 0; r < kFir && f + r < nf; ++r) vstore(out + (f + r) * P() + q * W, acc[r]);
      }
  }
  /// Newest-first source rows: frames [fa, nf) of `in`, then `hist` rows of
  /// history from L (its slot j is frame fa − 1 − j).
  void fill_lin(T* lin, std::size_t top, const T* in, const SoaLine<T>& L, std::size_t hist, std::size_t fa,
                std::size_t nf) const noexcept {
    for (std::size_t f = fa; f < nf; ++f)
      for (std::size_t q = 0; q < NC(); ++q) vstore(lin + (top - f) * P() + q * W, vload(in + f * P() + q * W));
    for (std::size_t j = 0; j < hist; ++j)
      for (std::size_t q = 0; q < NC(); ++q)
        vstore(lin + (top - fa + 1 + j) * P() + q * W, vload(slot(L, j) + q * W));
  }
  /// One frame (blocks of one frame, B = 1: the copies and the blocks of 8
  /// outputs would cost more than the frame). The frame's source rows go into
  /// the lines' next slots ahead of their pushes (the same values; the spare
  /// slot is outside every window), and each output is one accumulator over
  /// the line window, taps ascending: the same sums as fir_block.
  T* next_slot(SoaLine<T>& L, const T* row) const noexcept {
    T* p = L.buf + (L.pos == 0 ? L.cap - 1 : L.pos - 1) * P();
    for (std::size_t q = 0; q < NC(); ++q) {
      const V<T> v = vload(row + q * W);
      vstore(p + q * W, v);
      vstore(p + L.cap * P() + q * W, v);
    }
    return p;
  }
  V<T> fir_one(const T* win, const T* rows, const T* scalars, std::size_t len, std::size_t q) const noexcept {
    V<T> acc{};
    for (std::size_t j = 0; j < len; ++j)
      acc += (rows ? vload(rows + j * P() + q * W) : splat(scalars[j])) * vload(win + j * P() + q * W);
    return acc;
  }
  void prepare_one(std::size_t f) noexcept {
    const bool slow = c.m2 > 0;
    const T* xw = next_slot(c.x, c.xin + f * P());
    if (c.filtered)
      for (std::size_t q = 0; q < NC(); ++q) vstore(c.xfpre + f * P() + q * W, fir_one(xw, c.model, nullptr, c.ls, q));
    if (!slow) return;
    const T* sw = c.s.buf ? next_slot(c.s, c.sin + f * P()) : xw;
    T* ur = c.upre + f * P();
    for (std::size_t q = 0; q < NC(); ++q)
      vstore(ur + q * W, *sc.until_slow == 0 ? fir_one(sw, nullptr, c.dec, c.ld, q) : vload(c.held + q * W));
    if (!c.filtered) return;
    const T* uw = next_slot(c.ub, ur);
    for (std::size_t q = 0; q < NC(); ++q) vstore(c.fpre + f * P() + q * W, fir_one(uw, c.model, nullptr, c.ls, q));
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
    if (c.filtered) fir_frames(c.xfpre, c.xlin, top, fa, nf);
    if (!slow) return;
    // Decimator outputs at the tick frames (the schedule as in sample()), kFir
    // at a time, then ū per frame.
    const std::size_t D = c.factor;
    const T* src = own_s ? c.slin : c.xlin;
    std::size_t first = fa + *sc.until_slow;
    for (std::size_t t = first; t < nf; t += kFir * D)
      for (std::size_t q = 0; q < NC(); ++q) {
        V<T> acc[kFir];
        fir_block(acc, src, top - (t + (kFir - 1) * D), D, nullptr, c.dec, c.ld, q);
        for (std::size_t r = 0; r < kFir && t + r * D < nf; ++r) vstore(c.upre + (t + r * D) * P() + q * W, acc[r]);
      }
    std::size_t next = first;  // the next tick frame
    for (std::size_t f = fa; f < nf; ++f) {
      if (f == next) {
        next += D;
        continue;
      }
      const T* prev = (f == fa) ? c.held : c.upre + (f - 1) * P();
      for (std::size_t q = 0; q < NC(); ++q) vstore(c.upre + f * P() + q * W, vload(prev + q * W));
    }
    if (!c.filtered) return;
    fill_lin(c.ulin, top, c.upre, c.ub, c.ls > 0 ? c.ls - 1 : 0, fa, nf);
    fir_frames(c.fpre, c.ulin, top, fa, nf);
  }

  /// Transposes the inputs of frames [t0, t0 + nf) into SoA rows; returns a
  /// mask of the frames with a non-finite input (those run in reference order;
  /// per frame, so that the result does not depend on the block split).
  std::uint64_t load_inputs(const BlockIo<T>& io, std::size_t t0, std::size_t nf) noexcept {
    std::size_t f0 = 0;  // frames [0, f0) copied by whole transposed groups
    if constexpr (kVectorTranspose) {
      auto group = [&](const T* data, std::size_t stride, T* dst, std::size_t fg) {
        V<T> r[W];
#pragma GCC unroll 16
        for (std::size_t k = 0; k < W; ++k) r[k] = (data && k < c.n) ? vload(data + k * stride + t0 + fg) : V<T>{};
        transpose(r);
#pragma GCC unroll 16
        for (std::size_t f = 0; f < W; ++f) vstore(dst + (fg + f) * W, r[f]);
      };
      for (; f0 + W <= nf; f0 += W) {
        group(io.x.data, io.x.stride, c.xin, f0);
        group(io.d.data, io.d.stride, c.din, f0);
        if (c.separate_slow) {
          const PlanarView<const T>& sv = io.slow.data ? io.slow : io.x;
          group(sv.data, sv.stride, c.sin, f0);
        }
      }
    }
    for (std::size_t k = 0; k < c.n; ++k) {
      const T* xp = io.x.data + k * io.x.stride + t0;
      for (std::size_t f = f0; f < nf; ++f) c.xin[f * P() + k] = xp[f];
      if (io.d.data) {
        const T* dp = io.d.data + k * io.d.stride + t0;
        for (std::size_t f = f0; f < nf; ++f) c.din[f * P() + k] = dp[f];
      } else {
        for (std::size_t f = f0; f < nf; ++f) c.din[f * P() + k] = T{};
      }
      if (c.separate_slow) {  // as the reference: no slow input = x
        const T* sp = io.slow.data ? io.slow.data + k * io.slow.stride + t0 : xp;
        for (std::size_t f = f0; f < nf; ++f) c.sin[f * P() + k] = sp[f];
      }
    }
    // Inf·0 and NaN·0 are NaN: one probe vector per frame, and a quick
    // probe of the whole sub-block first (the common case: all finite).
    // Independent accumulators for x, d and slow (one chain would be 2–3
    // dependent operations per vector per frame, on every sub-block).
    const V<T> zero{};
    V<T> ax{}, ad{}, as{};
    for (std::size_t i = 0; i < nf * NC(); ++i) {
      ax += vload(c.xin + i * W) * zero;
      ad += vload(c.din + i * W) * zero;
    }
    if (c.separate_slow)
      for (std::size_t i = 0; i < nf * NC(); ++i) as += vload(c.sin + i * W) * zero;
    const V<T> all = ax + ad + as;
    if (all_set<T>(all == zero)) return 0;
    std::uint64_t mask = 0;
    for (std::size_t f = 0; f < nf; ++f) {
      V<T> probe{};
      for (std::size_t q = 0; q < NC(); ++q) {
        const std::size_t i = f * NC() + q;
        probe += vload(c.xin + i * W) * zero;
        probe += vload(c.din + i * W) * zero;
        if (c.separate_slow) probe += vload(c.sin + i * W) * zero;
      }
      bool bad = false;
      for (std::size_t i = 0; i < W; ++i) bad |= (probe[i] != T{});
      if (bad) mask |= std::uint64_t{1} << f;
    }
    return mask;
  }

  void store_outputs(const BlockIo<T>& io, std::size_t t0, std::size_t nf) noexcept {
    std::size_t f0 = 0;
    // Transposed back W frames at a time and stored in 16-byte pieces: the
    // planar rows are only 16-byte aligned, and whole-vector stores across
    // cache lines are slower than the scalar copies; the pieces are faster
    // than both (docs/performance.md).
    if constexpr (kVectorTranspose) {
      auto group = [&](const T* src, T* data, std::size_t stride, std::size_t fg) {
        V<T> r[W];
#pragma GCC unroll 16
        for (std::size_t f = 0; f < W; ++f) r[f] = vload(src + (fg + f) * W);
        transpose(r);
#pragma GCC unroll 16
        for (std::size_t k = 0; k < W; ++k)
          if (k < c.n) store16(data + k * stride + t0 + fg, r[k]);
      };
      for (; f0 + W <= nf; f0 += W) {
        if (io.e.data) group(c.eout, io.e.data, io.e.stride, f0);
        if (io.y.data) group(c.yout, io.y.data, io.y.stride, f0);
      }
    }
    for (std::size_t k = 0; k < c.n; ++k) {
      if (io.e.data) {
        T* ep = io.e.data + k * io.e.stride + t0;
        for (std::size_t f = f0; f < nf; ++f) ep[f] = c.eout[f * P() + k];
      }
      if (io.y.data) {
        T* yp = io.y.data + k * io.y.stride + t0;
        for (std::size_t f = f0; f < nf; ++f) yp[f] = c.yout[f * P() + k];
      }
      if (c.telemetry) {
        double ae = 0.0, ad = 0.0;
        for (std::size_t f = 0; f < nf; ++f) {
          const double e = static_cast<double>(c.eout[f * P() + k]);
          const double d = static_cast<double>(c.din[f * P() + k]);
          ae += e * e;
          ad += d * d;
        }
        c.acc_e[k] += ae;
        c.acc_d[k] += ad;
      }
    }
  }

  void sample(std::size_t f, bool careful) noexcept {
    std::size_t& until_slow = *sc.until_slow;
    const bool tick = (until_slow == 0);
    until_slow = tick ? c.factor - 1 : until_slow - 1;
    const bool adapt = !sc.frozen && !sc.bypass && (c.every_sample || tick);
    // CH = 1, fast path: e (and then μ'e) stays in a register from the
    // output to the φ rows, instead of a store and reload at every step of
    // the sample-to-sample chain y → e → step → φ → combine → next y.
    V<T> ev{};
    bool in_reg = false;
    if (careful) {
      careful_sample(f, tick);
    } else {
      in_reg = fast_sample(f, tick, ev);
    }
    if (adapt) {
      if (c.centralized) {
        adapt_centralized();
      } else {
        adapt_diffusion(in_reg ? &ev : nullptr);
      }
    }
  }

  // --- the vector sample ------------------------------------------------------
  /// Returns true with e in `ev` when the lanes are one vector (CH = 1).
  bool fast_sample(std::size_t f, bool tick, V<T>& ev) noexcept {
    const std::size_t save_x = c.x.pos, save_s = c.s.pos, save_u = c.u.pos, save_xf = c.xf.pos,
                      save_ub = c.ub.pos, save_f = c.f.pos;
    const bool slow = c.m2 > 0;
    if (c.centralized && slow)
      for (std::size_t i = 0; i < P(); ++i) c.tmp[i] = c.held[i];  // undo copy

    const T* xr = c.xin + f * P();
    advance(c.x);
    for (std::size_t q = 0; q < NC(); ++q) put(c.x, q, vload(xr + q * W));
    if (c.s.buf) {
      advance(c.s);
      for (std::size_t q = 0; q < NC(); ++q) put(c.s, q, vload(c.sin + f * P() + q * W));
    }
    // The decimator and the x′, f filters of this frame were computed ahead
    // (prepare): upre holds ū after the frame (the new u on a tick).
    const T* ur = c.upre + f * P();
    if (slow && tick) {
      advance(c.u);
      for (std::size_t q = 0; q < NC(); ++q) {
        const V<T> u = vload(ur + q * W);
        put(c.u, q, u);
        vstore(c.held + q * W, u);
      }
    }
    if (c.filtered) {
      advance(c.xf);
      for (std::size_t q = 0; q < NC(); ++q) put(c.xf, q, vload(c.xfpre + f * P() + q * W));
      if (slow) {
        advance(c.ub);
        for (std::size_t q = 0; q < NC(); ++q) put(c.ub, q, vload(ur + q * W));
        advance(c.f);
        for (std::size_t q = 0; q < NC(); ++q) put(c.f, q, vload(c.fpre + f * P() + q * W));
      }
    }

    T* yr = c.yout + f * P();
    V<T> y0{};  // y of chunk 0, kept in a register for CH = 1
    if (sc.bypass) {
      for (std::size_t q = 0; q < NC(); ++q) vstore(yr + q * W, V<T>{});
    } else {
      for (std::size_t q = 0; q < NC(); ++q) {
        const V<T> a0 = dotv(c.w + q * W, slot(c.x, 0) + q * W, c.m1);
        const V<T> a1 = dotv(c.h + q * W, slot(c.u, 0) + q * W, c.m2);
        if (q == 0) y0 = a0 + a1;
        vstore(yr + q * W, a0 + a1);
      }
      // Watchdog on the output (!(|y| <= limit) also catches NaN); padding
      // lanes are zero.
      const T lim = c.out_limit;
      IV<T> ok = IV<T>{} - 1;
      for (std::size_t q = 0; q < NC(); ++q) {
        const V<T> yv = (CH == 1) ? y0 : vload(yr + q * W);
        ok &= (yv <= splat(lim)) & (yv >= splat(-lim));
      }
      const bool bad = !all_set<T>(ok);
      if (bad) {
        if (c.centralized) {
          // A centralized trip resets every node in the middle of the sample:
          // undo the pushes and replay the sample in reference order.
          c.x.pos = save_x, c.s.pos = save_s, c.u.pos = save_u, c.xf.pos = save_xf;
          c.ub.pos = save_ub, c.f.pos = save_f;
          if (slow)
            for (std::size_t i = 0; i < P(); ++i) c.held[i] = c.tmp[i];
          careful_sample(f, tick);
          return false;
        }
        for (std::size_t k = 0; k < c.n; ++k) {
          if (!(yr[k] <= lim && yr[k] >= -lim)) {
            sc.trip(sc.ctx, k);
            yr[k] = T{};
            redo_ = true;
          }
        }
        y0 = vload(yr);
      }
    }

    const T* dr = c.din + f * P();
    T* er = c.eout + f * P();
    if constexpr (CH == 1 && !kExact) {
      // e in registers; the plant's taps 1.. over the y history (older rows)
      // are added to tap 0 times this y, so the plant does not reload the y
      // it has just stored.
      const V<T> yv = y0;
      if (c.mode == static_cast<int>(Mode::anc_offline)) {
        advance(c.pl);
        put(c.pl, 0, yv);
        ev = vload(dr) - (vload(c.plant) * yv + dotv(c.plant + P(), slot(c.pl, 1), c.lp - 1));
      } else if (c.mode == static_cast<int>(Mode::estimation)) {
        ev = vload(dr) - yv;
      } else {
        ev = vload(dr);
      }
      vstore(er, ev);
      if (c.centralized) vstore(c.err, ev);  // adapt_diffusion takes ev itself
      return true;
    }
    if (c.mode == static_cast<int>(Mode::anc_offline)) {
      advance(c.pl);
      for (std::size_t q = 0; q < NC(); ++q) put(c.pl, q, vload(yr + q * W));
      for (std::size_t q = 0; q < NC(); ++q)
        vstore(er + q * W, vload(dr + q * W) - dot_rows(c.plant, c.pl, c.lp, q));
    } else if (c.mode == static_cast<int>(Mode::estimation)) {
      for (std::size_t q = 0; q < NC(); ++q) vstore(er + q * W, vload(dr + q * W) - vload(yr + q * W));
    } else {
      for (std::size_t q = 0; q < NC(); ++q) vstore(er + q * W, vload(dr + q * W));
    }
    for (std::size_t q = 0; q < NC(); ++q) vstore(c.err + q * W, vload(er + q * W));
    return false;
  }

  // --- the reference-order sample (non-finite input, centralized trips) ------
  void careful_sample(std::size_t f, bool tick) noexcept {
    redo_ = true;  // sanitized inputs or reset lanes: the filters ahead are stale
    const bool slow = c.m2 > 0;
    const bool offline = c.mode == static_cast<int>(Mode::anc_offline);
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
    if (offline) advance(c.pl);
    const T lim = c.out_limit;
    for (std::size_t k = 0; k < c.n; ++k) {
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
      if (!(y <= lim && y >= -lim)) {
        sc.trip(sc.ctx, k);
        y = T{};
      }
      T e;
      if (offline) {
        put_lane(c.pl, k, y);
        e = d - lane_dot_rows(c.plant, c.pl, c.lp, k);
      } else if (c.mode == static_cast<int>(Mode::estimation)) {
        e = d - y;
      } else {
        e = d;
      }
      c.err[k] = e;
      c.eout[f * P() + k] = e;
      c.yout[f * P() + k] = y;
    }
  }

  // --- adapt then combine -----------------------------------------------------
  const T* fast_reg(std::size_t i) const noexcept { return slot(c.filtered ? c.xf : c.x, i); }
  const T* slow_reg(std::size_t i) const noexcept {
    return c.filtered ? slot(c.f, i * c.factor) : slot(c.u, i);
  }

  /// Σ_i ū'_i² for chunk q (the slow regressor is strided by Δ in the f line).
  V<T> slow_power(std::size_t q) const noexcept {
    if (c.filtered) {
      const T* r = slot(c.f, 0) + q * W;
      const std::size_t stride = c.factor * P();
      if constexpr (kExact) {
        V<T> acc{};
        for (std::size_t i = 0; i < c.m2; ++i) acc += vload(r + i * stride) * vload(r + i * stride);
        return acc;
      } else {
        V<T> a0{}, a1{};
        std::size_t i = 0;
        for (; i + 2 <= c.m2; i += 2) {
          const V<T> r0 = vload(r + i * stride), r1 = vload(r + (i + 1) * stride);
          a0 += r0 * r0;
          a1 += r1 * r1;
        }
        if (i < c.m2) a0 += vload(r + i * stride) * vload(r + i * stride);
        return a0 + a1;
      }
    }
    return dotv(slot(c.u, 0) + q * W, slot(c.u, 0) + q * W, c.m2);
  }

  /// ein: e of the one lane vector in a register (CH = 1), or nullptr (from c.err).
  void adapt_diffusion(const V<T>* ein) noexcept {
    const T keep1 = T(1) - sc.mu1 * c.leakage;
    const T keep2 = T(1) - sc.mu2 * c.leakage;
    T* step1 = c.steps;
    T* step2 = c.steps + P();
    V<T> s1v{}, s2v{};  // the steps of chunk 0 (registers, for CH = 1)
    for (std::size_t q = 0; q < NC(); ++q) {
      V<T> scale = (ein && q == 0) ? *ein : vload(c.err + q * W);
      if (c.normalized) {
        const V<T> p1 = dotv(fast_reg(0) + q * W, fast_reg(0) + q * W, c.m1);
        const V<T> p2 = slow_power(q);
        scale = (splat(T(1)) / (splat(c.eps) + (p1 + p2))) * scale;
      }
      s1v = splat(sc.mu1) * scale;
      s2v = splat(sc.mu2) * scale;
      if (CH == 1 && ein) continue;  // the steps stay in registers (sr1, sr2)
      vstore(step1 + q * W, s1v);
      vstore(step2 + q * W, s2v);
    }
    const V<T>* sr1 = (CH == 1 && ein) ? &s1v : nullptr;
    const V<T>* sr2 = (CH == 1 && ein) ? &s2v : nullptr;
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
    const bool permute = kPermuteCombine && CH == 1;
    // One vector of lanes: the slot combine where planned (φ in registers,
    // straight into it; the steps from memory after a careful frame), else
    // the mixed one for longer neighbour lists (φ from scratch).
    const bool slots = c.nslots > 0;
#if ANC_SOA_VECTOR_BYTES >= 32 && defined(__GNUC__) && !defined(__clang__)
    if constexpr (CH == 1 && W == kLayoutLanes<T>) {
      if (combine && slots) {
        fused_slots(c.w, c.m1, r1, P(), keep1, sr1 ? *sr1 : vload(step1));
        fused_slots(c.h, c.m2, r2, rs2, keep2, sr2 ? *sr2 : vload(step2));
        return;
      }
    }
#endif
    if (combine && permute &&
        (slots || (kMixedCombine && c.chunk_row[1] - c.chunk_row[0] >= kMixedMinNeighbours))) {
      phi_rows(c.tmp, c.w, c.m1, r1, P(), keep1, step1, sr1);
      phi_rows(c.tmp + c.m1 * P(), c.h, c.m2, r2, rs2, keep2, step2, sr2);
      for (int seg = 0; seg < 2; ++seg) {
        T* const wt = seg ? c.h : c.w;
        const T* const phi = c.tmp + (seg ? c.m1 * P() : 0);
        const std::size_t rows = seg ? c.m2 : c.m1;
        if (slots) {  // planned, but this build has no slot combine
          combine_rows(wt, phi, rows);
        } else {
          combine_rows_mixed(wt, phi, rows);
        }
      }
      return;
    }
    if (combine && !permute) {
      // All φ rows first, then the combine reads them: the narrow reloads of
      // a row then find its store long retired (see kPermuteCombine).
      phi_rows(c.tmp, c.w, c.m1, r1, P(), keep1, step1, sr1);
      phi_rows(c.tmp + c.m1 * P(), c.h, c.m2, r2, rs2, keep2, step2, sr2);
      combine_rows(c.w, c.tmp, c.m1);
      combine_rows(c.h, c.tmp + c.m1 * P(), c.m2);
      return;
    }
    update_rows(c.w, c.m1, r1, P(), keep1, step1, combine, sr1);
    update_rows(c.h, c.m2, r2, rs2, keep2, step2, combine, sr2);
  }

  /// φ rows = keep·w + step·r, then w ← Σ_l c_lk φ_l (or w ← φ), kGroup rows
  /// at a time: each weight row is read and written once, and the combination
  /// column of a neighbour is loaded once per group. Every output element sums
  /// its neighbours l in ascending order (the reference's order), in both
  /// variants; the fast one contracts the products into FMAs.
  /// (keep = 1 needs no branch: 1·w is exact.)
  void update_rows(T* wt, std::size_t rows, const T* rb, std::size_t rs, T keep, const T* step,
                   bool combine, const V<T>* sreg) noexcept {
    const V<T> kv = splat(keep);
    if constexpr (kPermuteCombine && CH == 1) {
      if (combine) {
        update_rows_permute(wt, rows, rb, rs, kv, sreg ? *sreg : vload(step));
        return;
      }
    }
    for (std::size_t i0 = 0; i0 < rows; i0 += kGroup) {
      const std::size_t nr = (rows - i0 < kGroup) ? rows - i0 : kGroup;
      const T* wr = wt + i0 * P();
      const T* rr = rb + i0 * rs;
      T* out = combine ? c.tmp : wt + i0 * P();
      for (std::size_t r = 0; r < nr; ++r, wr += P(), rr += rs, out += P())
        for (std::size_t q = 0; q < NC(); ++q)
          vstore(out + q * W, kv * vload(wr + q * W) + (sreg ? *sreg : vload(step + q * W)) * vload(rr + q * W));
      if (!combine) continue;
      for (std::size_t q = 0; q < NC(); ++q) {
        const std::size_t lq = q * W / kLayoutLanes<T>;
        const std::uint32_t b = c.chunk_row[lq], e = c.chunk_row[lq + 1];
        if (nr == kGroup) {
          V<T> a0{}, a1{}, a2{}, a3{}, a4{}, a5{}, a6{}, a7{};
          for (std::uint32_t j = b; j < e; ++j) {
            const std::size_t l = c.chunk_l[j];
            const V<T> cv = vload(c.comb + l * P() + q * W);
            const T* t = c.tmp + l;
            a0 += splat(t[0]) * cv;
            a1 += splat(t[P()]) * cv;
            a2 += splat(t[2 * P()]) * cv;
            a3 += splat(t[3 * P()]) * cv;
            a4 += splat(t[4 * P()]) * cv;
            a5 += splat(t[5 * P()]) * cv;
            a6 += splat(t[6 * P()]) * cv;
            a7 += splat(t[7 * P()]) * cv;
          }
          T* o = wt + i0 * P() + q * W;
          vstore(o, a0);
          vstore(o + P(), a1);
          vstore(o + 2 * P(), a2);
          vstore(o + 3 * P(), a3);
          vstore(o + 4 * P(), a4);
          vstore(o + 5 * P(), a5);
          vstore(o + 6 * P(), a6);
          vstore(o + 7 * P(), a7);
        } else {
          for (std::size_t r = 0; r < nr; ++r) {
            V<T> a{};
            for (std::uint32_t j = b; j < e; ++j) {
              const std::size_t l = c.chunk_l[j];
              a += splat(c.tmp[r * P() + l]) * vload(c.comb + l * P() + q * W);
            }
            vstore(wt + (i0 + r) * P() + q * W, a);
          }
        }
      }
    }
  }

  /// φ rows out[i] = keep·w[i] + step·r[i] (no combine, or its first phase).
  void phi_rows(T* out, const T* wt, std::size_t rows, const T* rb, std::size_t rs, T keep, const T* step,
                const V<T>* sreg) noexcept {
    const V<T> kv = splat(keep);
    if (sreg) {  // CH = 1, the step in a register
      const V<T> sv = *sreg;
      if (keep == T(1)) {  // no leakage: one FMA (1·w is exact)
        for (std::size_t i = 0; i < rows; ++i, out += P(), wt += P(), rb += rs)
          vstore(out, vload(wt) + sv * vload(rb));
        return;
      }
      for (std::size_t i = 0; i < rows; ++i, out += P(), wt += P(), rb += rs)
        vstore(out, kv * vload(wt) + sv * vload(rb));
      return;
    }
    for (std::size_t i = 0; i < rows; ++i, out += P(), wt += P(), rb += rs)
      for (std::size_t q = 0; q < NC(); ++q)
        vstore(out + q * W, kv * vload(wt + q * W) + vload(step + q * W) * vload(rb + q * W));
  }
  /// w[i] = Σ_l c_lk φ[i]_l, kGroup rows at a time (l ascending per element).
  void combine_rows(T* wt, const T* phi, std::size_t rows) noexcept {
    for (std::size_t q = 0; q < NC(); ++q) {
      const std::size_t lq = q * W / kLayoutLanes<T>;
      const std::uint32_t* lb = c.chunk_l + c.chunk_row[lq];
      const std::uint32_t* le = c.chunk_l + c.chunk_row[lq + 1];
      const T* cb = c.comb + q * W;
      std::size_t i0 = 0;
      for (; i0 + kGroup <= rows; i0 += kGroup) {
        const T* t = phi + i0 * P();
        V<T> a0{}, a1{}, a2{}, a3{}, a4{}, a5{}, a6{}, a7{};
        for (const std::uint32_t* j = lb; j != le; ++j) {
          const std::size_t l = *j;
          const V<T> cv = vload(cb + l * P());
          a0 += splat(t[l]) * cv;
          a1 += splat(t[P() + l]) * cv;
          a2 += splat(t[2 * P() + l]) * cv;
          a3 += splat(t[3 * P() + l]) * cv;
          a4 += splat(t[4 * P() + l]) * cv;
          a5 += splat(t[5 * P() + l]) * cv;
          a6 += splat(t[6 * P() + l]) * cv;
          a7 += splat(t[7 * P() + l]) * cv;
        }
        T* o = wt + i0 * P() + q * W;
        vstore(o, a0);
        vstore(o + P(), a1);
        vstore(o + 2 * P(), a2);
        vstore(o + 3 * P(), a3);
        vstore(o + 4 * P(), a4);
        vstore(o + 5 * P(), a5);
        vstore(o + 6 * P(), a6);
        vstore(o + 7 * P(), a7);
      }
      for (; i0 < rows; ++i0) {
        V<T> a{};
        for (const std::uint32_t* j = lb; j != le; ++j) a += splat(phi[i0 * P() + *j]) * vload(cb + *j * P());
        vstore(wt + i0 * P() + q * W, a);
      }
    }
  }

  /// The combine for one vector of lanes (CH = 1) from φ rows in scratch,
  /// balancing two ports: of each group of 8 rows, the first kPermuteRows
  /// broadcast lane l by a permute of the row (shuffle port), the others by a
  /// broadcast load (load ports); measured, either alone is slower. Same
  /// per-element order (l ascending).
  void combine_rows_mixed(T* wt, const T* phi, std::size_t rows) noexcept {
#if ANC_SOA_VECTOR_BYTES >= 32 && defined(__GNUC__) && !defined(__clang__)
    std::size_t i0 = 0;
    // 16 rows per pass where possible (the per-neighbour overhead, index
    // vector, column load and loop, is shared by twice the rows), then 8.
    for (; i0 + 2 * kGroup <= rows; i0 += 2 * kGroup) combine_group<2 * kGroup, 2 * kPermuteRows>(wt, phi, i0);
    for (; i0 + kGroup <= rows; i0 += kGroup) combine_group<kGroup, kPermuteRows>(wt, phi, i0);
    using E = typename IVecOf<T>::elem;
    const std::uint32_t* lb = c.chunk_l + c.chunk_row[0];
    const std::uint32_t* le = c.chunk_l + c.chunk_row[1];
    for (; i0 < rows; ++i0) {
      const V<T> p = vload(phi + i0 * W);
      V<T> a{};
      for (const std::uint32_t* j = lb; j != le; ++j)
        a += __builtin_shuffle(p, IV<T>{} + static_cast<E>(*j)) * vload(c.comb + *j * W);
      vstore(wt + i0 * W, a);
    }
#else
    combine_rows(wt, phi, rows);
#endif
  }
#if ANC_SOA_VECTOR_BYTES >= 32 && defined(__GNUC__) && !defined(__clang__)
  /// The slot combine for one vector of lanes (SoaCore::nslots, planned in
  /// soa_core.cpp), fused with the φ rows: φ never goes to scratch. Per row,
  /// the node's own term, one permute and FMA per further slot, the extra
  /// neighbours' lanes broadcast by permutes, then the helper lanes folded in
  /// (each slot's index and coefficients loaded once for a group of rows).
  void fused_slots(T* wt, std::size_t rows, const T* rb, std::size_t rs, T keep, V<T> sv) noexcept {
    if (keep == T(1)) {  // no leakage: φ = w + step·r, one FMA (1·w is exact)
      fused_slots<true>(wt, rows, rb, rs, splat(keep), sv);
    } else {
      fused_slots<false>(wt, rows, rb, rs, splat(keep), sv);
    }
  }
  template <bool Unit>
  void fused_slots(T* wt, std::size_t rows, const T* rb, std::size_t rs, V<T> kv, V<T> sv) noexcept {
    std::size_t i0 = 0;
    for (; i0 + 2 * kGroup <= rows; i0 += 2 * kGroup) slots_fused<2 * kGroup, Unit>(wt, rb, rs, kv, sv, i0);
    for (; i0 + kGroup <= rows; i0 += kGroup) slots_fused<kGroup, Unit>(wt, rb, rs, kv, sv, i0);
    for (; i0 < rows; ++i0) slots_fused<1, Unit>(wt, rb, rs, kv, sv, i0);
  }
  template <std::size_t G, bool Unit>
  void slots_fused(T* wt, const T* rb, std::size_t rs, V<T> kv, V<T> sv, std::size_t i0) noexcept {
    using E = typename IVecOf<T>::elem;
    T* o = wt + i0 * W;
    const T* rr = rb + i0 * rs;
    V<T> p[G], a[G];
    const V<T> c0 = vload(c.slot_coef);
#pragma GCC unroll 16
    for (std::size_t r = 0; r < G; ++r) {
      p[r] = (Unit ? vload(o + r * W) : kv * vload(o + r * W)) + sv * vload(rr + r * rs);
      a[r] = c0 * p[r];
    }
    for (std::size_t s = 1; s < c.nslots; ++s) {
      IV<T> ix;
      __builtin_memcpy(&ix, c.slot_idx + s * 64, sizeof ix);
      const V<T> cf = vload(c.slot_coef + s * W);
#pragma GCC unroll 16
      for (std::size_t r = 0; r < G; ++r) a[r] += cf * __builtin_shuffle(p[r], ix);
    }
    for (std::size_t e = 0; e < c.nextra; ++e) {
      const IV<T> ix = IV<T>{} + static_cast<E>(c.extra_l[e]);
      const V<T> cf = vload(c.extra_coef + e * W);
#pragma GCC unroll 16
      for (std::size_t r = 0; r < G; ++r) a[r] += cf * __builtin_shuffle(p[r], ix);
    }
    fold_helpers<G>(a);
#pragma GCC unroll 16
    for (std::size_t r = 0; r < G; ++r) vstore(o + r * W, a[r]);
  }
  /// Each helper lane's sum into its node's lane, the helper lanes cleared
  /// (SoaCore::nhelp).
  template <std::size_t G>
  void fold_helpers(V<T> (&a)[G]) const noexcept {
    if (c.nhelp == 0) return;
    IV<T> fx, keep;
    __builtin_memcpy(&fx, c.fold_idx, sizeof fx);
    __builtin_memcpy(&keep, c.fold_keep, sizeof keep);
#pragma GCC unroll 16
    for (std::size_t r = 0; r < G; ++r) {
      IV<T> bits;
      __builtin_memcpy(&bits, &a[r], sizeof bits);
      bits &= keep;
      V<T> own;
      __builtin_memcpy(&own, &bits, sizeof own);
      a[r] = own + __builtin_shuffle(a[r], V<T>{}, fx);
    }
  }
  /// G rows from i0: the first PR broadcast lane l by a permute of the row,
  /// the others by a broadcast load (l ascending per element).
  template <std::size_t G, std::size_t PR>
  void combine_group(T* wt, const T* phi, std::size_t i0) noexcept {
    using E = typename IVecOf<T>::elem;
    const std::uint32_t* lb = c.chunk_l + c.chunk_row[0];
    const std::uint32_t* le = c.chunk_l + c.chunk_row[1];
    const T* t = phi + i0 * W;
    V<T> p[PR], a[G];
#pragma GCC unroll 16
    for (std::size_t r = 0; r < PR; ++r) p[r] = vload(t + r * W);
#pragma GCC unroll 16
    for (std::size_t r = 0; r < G; ++r) a[r] = V<T>{};
    for (const std::uint32_t* j = lb; j != le; ++j) {
      const std::size_t l = *j;
      const V<T> cv = vload(c.comb + l * W);
      const IV<T> ix = IV<T>{} + static_cast<E>(l);
#pragma GCC unroll 16
      for (std::size_t r = 0; r < PR; ++r) a[r] += __builtin_shuffle(p[r], ix) * cv;
#pragma GCC unroll 16
      for (std::size_t r = PR; r < G; ++r) a[r] += splat(t[r * W + l]) * cv;
    }
    T* o = wt + i0 * W;
#pragma GCC unroll 16
    for (std::size_t r = 0; r < G; ++r) vstore(o + r * W, a[r]);
  }
#endif

  /// update_rows with combine for one vector of lanes (CH = 1): φ rows stay in
  /// registers; lane l is broadcast by a permute. Same per-element order.
  void update_rows_permute(T* wt, std::size_t rows, const T* rb, std::size_t rs, V<T> kv, V<T> sv) noexcept {
#if ANC_SOA_VECTOR_BYTES >= 32 && defined(__GNUC__) && !defined(__clang__)
    using E = typename IVecOf<T>::elem;
    const std::uint32_t* lb = c.chunk_l + c.chunk_row[0];
    const std::uint32_t* le = c.chunk_l + c.chunk_row[1];
    std::size_t i0 = 0;
    for (; i0 + kGroup <= rows; i0 += kGroup) {
      const T* wr = wt + i0 * W;
      const T* rr = rb + i0 * rs;
      const V<T> p0 = kv * vload(wr) + sv * vload(rr);
      const V<T> p1 = kv * vload(wr + W) + sv * vload(rr + rs);
      const V<T> p2 = kv * vload(wr + 2 * W) + sv * vload(rr + 2 * rs);
      const V<T> p3 = kv * vload(wr + 3 * W) + sv * vload(rr + 3 * rs);
      const V<T> p4 = kv * vload(wr + 4 * W) + sv * vload(rr + 4 * rs);
      const V<T> p5 = kv * vload(wr + 5 * W) + sv * vload(rr + 5 * rs);
      const V<T> p6 = kv * vload(wr + 6 * W) + sv * vload(rr + 6 * rs);
      const V<T> p7 = kv * vload(wr + 7 * W) + sv * vload(rr + 7 * rs);
      V<T> a0{}, a1{}, a2{}, a3{}, a4{}, a5{}, a6{}, a7{};
      for (const std::uint32_t* j = lb; j != le; ++j) {
        const V<T> cv = vload(c.comb + *j * W);
        const IV<T> ix = IV<T>{} + static_cast<E>(*j);
        a0 += __builtin_shuffle(p0, ix) * cv;
        a1 += __builtin_shuffle(p1, ix) * cv;
        a2 += __builtin_shuffle(p2, ix) * cv;
        a3 += __builtin_shuffle(p3, ix) * cv;
        a4 += __builtin_shuffle(p4, ix) * cv;
        a5 += __builtin_shuffle(p5, ix) * cv;
        a6 += __builtin_shuffle(p6, ix) * cv;
        a7 += __builtin_shuffle(p7, ix) * cv;
      }
      T* o = wt + i0 * W;
      vstore(o, a0);
      vstore(o + W, a1);
      vstore(o + 2 * W, a2);
      vstore(o + 3 * W, a3);
      vstore(o + 4 * W, a4);
      vstore(o + 5 * W, a5);
      vstore(o + 6 * W, a6);
      vstore(o + 7 * W, a7);
    }
    for (; i0 < rows; ++i0) {
      const V<T> p = kv * vload(wt + i0 * W) + sv * vload(rb + i0 * rs);
      V<T> a{};
      for (const std::uint32_t* j = lb; j != le; ++j)
        a += __builtin_shuffle(p, IV<T>{} + static_cast<E>(*j)) * vload(c.comb + *j * W);
      vstore(wt + i0 * W, a);
    }
#else
    (void)wt, (void)rows, (void)rb, (void)rs, (void)kv, (void)sv;
#endif
  }

  /// Fusion centre (reference order): one shared (w, h) copied to every node.
  void adapt_centralized() noexcept {
    const T keep1 = T(1) - sc.mu1 * c.leakage;
    const T keep2 = T(1) - sc.mu2 * c.leakage;
    const T inv_n = T(1) / static_cast<T>(c.n);
    // φ, ψ accumulate in lane 0 of w, h (the regressors do not depend on them).
    for (std::size_t i = 0; i < c.m1; ++i) c.w[i * P() + 0] = keep1 * c.w[i * P()] + T{} * c.w[i * P()];
    for (std::size_t i = 0; i < c.m2; ++i) c.h[i * P() + 0] = keep2 * c.h[i * P()] + T{} * c.h[i * P()];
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

}  // namespace

template <class T>
void ANC_SOA_KERNEL_NAME(SoaCore<T>& core, const BlockIo<T>& io, BlockSched<T>& sched) noexcept {
  if (core.lanes == kLanes<T>) {
    Kernel<T, 1>(core, sched).block(io);
  } else if (core.lanes == 2 * kLanes<T>) {
    Kernel<T, 2>(core, sched).block(io);
  } else {
    Kernel<T, 0>(core, sched).block(io);
  }
}

template void ANC_SOA_KERNEL_NAME<float>(SoaCore<float>&, const BlockIo<float>&, BlockSched<float>&) noexcept;
template void ANC_SOA_KERNEL_NAME<double>(SoaCore<double>&, const BlockIo<double>&, BlockSched<double>&) noexcept;

}  // namespace anc::detail
