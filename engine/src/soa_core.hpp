// SPDX-License-Identifier: Apache-2.0
// Internal: the structure-of-arrays state of the optimized engine path.
//
// Layout: every per-node quantity is stored with the nodes as the fastest
// index ("lanes"), padded to a multiple of 64 bytes, so one vector operation
// advances 16 (float) or 8 (double) nodes at once: the per-sample recurrence
// of one node is short, but the nodes of one sample are independent. Element
// (row j, node k) of a row-major array is at [j·lanes + k]. Padding lanes stay
// zero, so they compute zeros.
//
// Histories are doubled delay lines shared by all lanes (one write position
// per line) with one spare slot (cap = len + 1), so a push can be undone by
// restoring the position (used when a centralized watchdog trip forces the
// sample to be re-run in reference order).
//
// The kernel (soa_kernel-inl.h) is written once in Highway ops and compiled for
// every Highway target; the core is plain data that every build of it reads.
// Real-time: the kernels never allocate, lock, throw or make system calls.
#pragma once

#include <cstddef>
#include <cstdint>

#include "anc/engine/engine.hpp"
#include "block_sched.hpp"

namespace anc::detail {

template <class T>
struct SoaLine {
  T* buf = nullptr;     // 2·cap·lanes elements
  std::size_t len = 0;  // window length
  std::size_t cap = 0;  // len + 1 (spare slot)
  std::size_t pos = 0;  // newest slot
};

/// Frames per sub-block: inputs are transposed into SoA scratch rows of this
/// many frames, processed, and transposed back.
inline constexpr std::size_t kSoaSubBlock = 64;

/// The options of a network both optimized layouts read (filled from the
/// shape by fill_options, soa_build.hpp).
template <class T>
struct CoreOptions {
  int mode = 0;  // Mode as int
  bool filtered = false, normalized = false, separate_slow = false, every_sample = true, telemetry = false;
  std::size_t combine_every = 1;
  T eps{}, leakage{}, out_limit{};
  double* acc_e = nullptr;  // n values (telemetry)
  double* acc_d = nullptr;
};

template <class T>
struct SoaCore : CoreOptions<T> {
  std::size_t n = 0, lanes = 0;        // nodes, padded lane count (multiple of 64 bytes)
  std::size_t m1 = 0, m2 = 0;          // M1, M2
  std::size_t factor = 1;              // Δ
  std::size_t ld = 0, ls = 0, lp = 0;  // decimator, model ŝ, plant s lengths
  bool centralized = false;

  SoaLine<T> x, s, u, xf, ub, f, pl;  // s.buf == nullptr: the decimator reads x
  T* w = nullptr;                     // m1 rows
  T* h = nullptr;                     // m2 rows
  T* dec = nullptr;                   // ld scalars (shared)
  T* model = nullptr;                 // ls rows (per node)
  T* plant = nullptr;                 // lp rows (per node)
  T* comb = nullptr;                  // n rows: comb[l·lanes + k] = c_lk
  T* err = nullptr;                   // 1 row: e_k used for adaptation
  T* held = nullptr;                  // 1 row: ū_k(n)
  T* tmp = nullptr;                   // max(8, m1 + m2) rows: φ rows of the adapt-combine
  T* steps = nullptr;                 // 2 rows: μ1'·e, μ2'·e of the current adaptation
  T* wenergy = nullptr;               // 1 row: ‖w_k‖² + ‖h_k‖² at the end of the last block
  // Block-sparse combine: for output chunk q (lanes [q·W, (q+1)·W)), the
  // neighbours l with a non-zero c_lk in that chunk are
  // chunk_l[chunk_row[q] .. chunk_row[q+1]), ascending.
  const std::uint32_t* chunk_row = nullptr;
  const std::uint32_t* chunk_l = nullptr;
  // Slot combine (one vector of lanes, fast variant with permutes): row i of w
  // is Σ_s slot_coef[s] ⊙ φ_i[slot_idx[s]] (slot 0 the node itself, no
  // permute) + Σ_e extra_coef[e] ⊙ φ_i[extra_l[e]] (broadcasts, for the
  // neighbours beyond the slots). nslots == 0: not planned (the mixed
  // combine is as cheap or cheaper). Index rows hold lane numbers as
  // integers of sizeof(T) bytes.
  // Helper lanes (padding lanes, nhelp > 0): a node with more neighbours
  // than slots sums the rest in a padding lane through the same slots; one
  // two-source permute per row then adds each helper lane's sum into its
  // node's lane (fold_idx: lane k takes lane fold_idx[k] of the sum, or W +
  // anything = zero) and fold_keep (all ones, or zero in the helper lanes)
  // clears the helper lanes, so padding lanes of w stay zero.
  std::uint32_t nslots = 0, nextra = 0, nhelp = 0;
  const unsigned char* slot_idx = nullptr;   // nslots rows of 64 bytes
  const T* slot_coef = nullptr;              // nslots rows
  const std::uint32_t* extra_l = nullptr;    // nextra lanes
  const T* extra_coef = nullptr;             // nextra rows
  const unsigned char* fold_idx = nullptr;   // 64 bytes (integers of sizeof(T) bytes)
  const unsigned char* fold_keep = nullptr;  // 64 bytes
  T* xin = nullptr;                          // kSoaSubBlock rows each
  T* din = nullptr;
  T* sin = nullptr;
  T* eout = nullptr;
  T* yout = nullptr;
  // The weight-independent filters of a sub-block (decimator u, x′ = ŝ∗x,
  // f = ŝ∗ū), computed ahead of its frames: the sources newest first (frame f
  // of the sub-block in row lin_pad + nf − 1 − f, then the line's history;
  // rows [0, lin_pad) stay zero: the blocked filters' discarded outputs read
  // them), and one output row per frame.
  std::size_t lin_pad = 0;
  T* xlin = nullptr;   // lin_pad + kSoaSubBlock + max(ld, ls) rows
  T* slin = nullptr;   // the same, separate slow input (else nullptr)
  T* ulin = nullptr;   // lin_pad + kSoaSubBlock + ls rows: ū per frame
  T* xfpre = nullptr;  // kSoaSubBlock rows each: x′, ū (held), f
  T* upre = nullptr;
  T* fpre = nullptr;
};

template <class T>
using SoaBlockFn = void (*)(SoaCore<T>&, const BlockIo<T>&, BlockSched<T>&) noexcept;

// Portable helpers (soa_core.cpp): not on the per-sample path except
// soa_reset_lane, which a watchdog trip calls.
template <class T>
void soa_reset_lane(SoaCore<T>& c, std::size_t k) noexcept;
template <class T>
void soa_reset_all(SoaCore<T>& c) noexcept;
/// ‖w_k‖² + ‖h_k‖² in T, summed in the reference order.
template <class T>
T soa_weight_energy(const SoaCore<T>& c, std::size_t k) noexcept;
/// w_k (fast) or h_k (slow) of lane k into out.
template <class T>
void soa_weights(const SoaCore<T>& c, std::size_t k, bool slow, T* out) noexcept;
/// The same for every node at once (out[k], k < n); uses the tmp rows.
template <class T>
void soa_weight_energies(const SoaCore<T>& c, T* out) noexcept;
/// `want` resolved against this CPU: avx512, avx2 or generic (never best).
EngineConfig::Simd resolve_simd(EngineConfig::Simd want) noexcept;
/// The kernel of the Highway target simd_choose picks for `want`
/// (soa_kernel-inl.h), exact (reference summation order) or fast (partial
/// sums and MulAdd), and its name (simd_names: "soa-avx512", "soa-avx2",
/// "soa-sse4", "soa-neon", ...; "-exact" appended for the exact variant).
template <class T>
SoaBlockFn<T> soa_select(EngineConfig::Simd want, bool exact, const char** name) noexcept;

}  // namespace anc::detail
